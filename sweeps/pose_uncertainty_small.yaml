# The reduced run of sweeps/pose_uncertainty.yaml that docs/results.md reports: one seed,
# datasets of 100, 200 and 400 episodes (the paper's 90 % points are 400 at 6 mm and 700 at
# 12 mm), 100 trials per cell.
# Run: MUJOCO_GL=egl crux sweep sweeps/pose_uncertainty_small.yaml --workers 2
sweep: pose_uncertainty_small
description: >-
  Eval success vs collected rollouts at 6 and 12 mm of oracle pose noise (Lego, p = 0.8,
  1 seed, 100 trials each); results.md lists the rollouts needed for 90 %.
task: lego_stack
collect:
  tree: trees/lego_stack_collect.yaml
  noise_param: estimate_error
  episodes: 400
  p: 0.8
train:
  steps: 2400
  sensing: both
eval:
  tree: trees/lego_stack.yaml
  trials: 100
  noise_dist: uniform
  noise_axes: planar
  noise_deg: 2
grid:
  noise_mm: [6, 12]
  episodes: [100, 200, 400]
