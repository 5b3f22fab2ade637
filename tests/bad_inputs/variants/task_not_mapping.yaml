variant: scalar_task
task: peg_in_hole
