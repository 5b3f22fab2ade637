# A tiny sweep: two cells (p = 0.6 and 0.8), each collect -> train -> eval at toy sizes, in
# about a minute on two cores. Used by tests/crux/sweep/test_sweep_runs.py and docs/results.md; its
# numbers measure the machinery and the per-stage costs, not the method (an eval trial
# stops at 600 ticks, before a slow learned insert could finish).
# Run: MUJOCO_GL=egl crux sweep sweeps/smoke.yaml
sweep: smoke
description: Two cells at toy sizes (2 episodes, 20 training steps at batch 64, 1 trial).
task: lego_stack
collect:
  tree: trees/lego_stack_collect.yaml
  noise_param: estimate_error  # collect under the eval's xy error (a disc of that radius)
  episodes: 2
train:
  steps: 20
  sensing: ft
  config: {batch_size: 64}
eval:
  tree: trees/lego_stack.yaml
  trials: 1
  noise_mm: 2
  max_ticks: 600
grid:
  p: [0.6, 0.8]
