# The paper's MuJoCo sensing ablation: wrist F/T only, wrist camera only, both
# (the paper: both reach 100 % in simulation). 3 seeds, results on 1000 policy rollouts.
# ft: the state alone (F/T, controller error, TCP twist, previous action); camera: the wrist
# crop through the CNN plus the state without F/T (the controller error and twist stay: they
# are proprioception, not force sensing, though under impedance control the error carries
# contact information too); both: crop and full state. One dataset per seed serves all three.
# Run: MUJOCO_GL=egl crux sweep sweeps/sensing.yaml --workers 2   (or --ray ADDRESS)
sweep: sensing
description: >-
  Eval success of the learned insert by what it senses: F/T, camera, both (Lego, p = 0.8,
  500 collected episodes, 3 seeds, 1000 trials each).
task: lego_stack
collect:
  tree: trees/lego_stack_collect.yaml
  noise_param: estimate_error  # collect under the eval's xy error (a disc of that radius)
  # The paper does not give this ablation's dataset size: its real collections held
  # 300-500 episodes and 400 rollouts reached 90 % at 6 mm in sim (pose_uncertainty.yaml).
  episodes: 500
  p: 0.8
train:
  steps: 2400
eval:
  tree: trees/lego_stack.yaml
  trials: 1000  # the paper: 3 seeds, results on 1000 policy rollouts
  noise_mm: 6
  noise_dist: uniform  # per axis within +-noise: a bounded uncertainty, as the collection's disc
  noise_axes: planar  # x, y, yaw: the bench protocol (bench/RESULTS.md)
  noise_deg: 2  # see exploration_rate.yaml
grid:
  sensing: [ft, camera, both]
  seed: [0, 1, 2]
