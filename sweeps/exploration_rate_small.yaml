# The reduced run of sweeps/exploration_rate.yaml that docs/results.md reports: one seed and
# 100 evaluation trials per cell instead of 3 seeds x 1000, because the full sweep needs ~1 day
# of this 2-core machine (docs/results.md, "Cost"). Collection, training and evaluation are
# otherwise the full spec's, but 400 episodes per cell (the size at which the paper's sim
# policy reached 90 % at 6 mm, and our shipped Lego policy's).
# Run: MUJOCO_GL=egl crux sweep sweeps/exploration_rate_small.yaml --workers 2
sweep: exploration_rate_small
description: >-
  Eval success of the learned insert vs the collection's random-action probability p
  (Lego, 400 collected episodes per cell, 1 seed, 100 trials each).
task: lego_stack
collect:
  tree: trees/lego_stack_collect.yaml
  noise_param: estimate_error
  episodes: 400
train:
  steps: 2400
  sensing: both
eval:
  tree: trees/lego_stack.yaml
  trials: 100
  noise_mm: 6
  noise_dist: uniform
  noise_axes: planar
  noise_deg: 2
grid:
  p: [0.0, 0.3, 0.6, 0.8, 1.0]
