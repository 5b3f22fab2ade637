"""Evaluation: seeded trials in the simulated cell, judged by ground truth, and their reports.

Trials render (the oracle's segmentation, videos): run headless with MUJOCO_GL=egl set
before Python starts (the Makefile does), as mujoco picks its GL backend on import.
"""
