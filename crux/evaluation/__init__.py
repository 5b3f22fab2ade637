"""Evaluation: seeded trials in the simulated cell, judged by ground truth, and their reports.

Trials render (the oracle's segmentation, videos) in headless worker processes: EGL is set
here, before anything imports mujoco, unless the caller chose a backend.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
