# The paper's MuJoCo ablation of pose uncertainty: how many collected rollouts the
# learned insert needs to reach 90 % success at 6 mm and at 12 mm of pose-estimation error
# (the paper: 400 and 700; our goal is fewer). 3 seeds, 1000 policy rollouts per cell.
# Datasets along the episodes axis grow from the next smaller one (crux/sweep/grid.py), so
# a seed collects 1000 episodes per noise level in all. The collection perturbs the target
# estimate by the same uncertainty (noise_param), as the paper's critical segment grows with it.
# Run: MUJOCO_GL=egl crux sweep sweeps/pose_uncertainty.yaml --workers 2   (or --ray ADDRESS)
sweep: pose_uncertainty
description: >-
  Eval success vs collected rollouts at 6 and 12 mm of oracle pose noise (Lego, p = 0.8,
  3 seeds); results.md lists the rollouts needed for 90 %.
task: lego_stack
collect:
  tree: trees/lego_stack_collect.yaml
  noise_param: estimate_error  # collect under the eval's xy error (a disc of that radius)
  episodes: 1000  # overridden by the episodes axis
  p: 0.8
train:
  steps: 2400  # as exploration_rate.yaml (same recipe at every dataset size)
  sensing: both
eval:
  tree: trees/lego_stack.yaml
  trials: 1000  # the paper: 3 seeds, results on 1000 policy rollouts
  noise_dist: uniform  # per axis within +-noise: a bounded uncertainty, as the collection's disc
  noise_axes: planar  # x, y, yaw: the bench protocol (bench/RESULTS.md)
  noise_deg: 2  # see exploration_rate.yaml
grid:
  noise_mm: [6, 12]
  episodes: [100, 200, 300, 400, 500, 600, 700, 800, 1000]
  seed: [0, 1, 2]
