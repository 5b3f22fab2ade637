"""`crux sweep`: grids of collect -> train -> eval jobs, resumable, on local workers or Ray.

spec.py reads the YAML spec, grid.py turns it into cells and content-addressed stage jobs,
stages.py runs one job (atomic output, `done.json`), runners.py schedules jobs on this
process, worker processes or a Ray cluster, report.py writes the table and the plots, and
run.py ties them together for the command.
"""
