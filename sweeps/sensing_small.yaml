# The reduced run of sweeps/sensing.yaml that docs/results.md reports: one seed, 100 trials
# per cell. Its dataset is exploration_rate_small's p = 0.8 dataset (same stage inputs, so the
# same key: copy `collect/KEY` over and it is skipped), and its `both` cell is that sweep's
# p = 0.8 cell.
# Run: MUJOCO_GL=egl crux sweep sweeps/sensing_small.yaml --workers 2
sweep: sensing_small
description: >-
  Eval success of the learned insert by what it senses: F/T, camera, both (Lego, p = 0.8,
  400 collected episodes, 1 seed, 100 trials each).
task: lego_stack
collect:
  tree: trees/lego_stack_collect.yaml
  noise_param: estimate_error
  episodes: 400
  p: 0.8
train:
  steps: 2400
eval:
  tree: trees/lego_stack.yaml
  trials: 100
  noise_mm: 6
  noise_dist: uniform
  noise_axes: planar
  noise_deg: 2
grid:
  sensing: [ft, camera, both]
