# The paper's MuJoCo ablation of the exploration rate (its "Data Collection Ablations"):
# trained-policy success vs the probability p of a random action in pi_explore,
# 3 seeds, results on 1000 policy rollouts. The paper finds low success for p <= 0.3 and for
# p = 1, high for 0.6 <= p <= 0.85.
# Run: MUJOCO_GL=egl crux sweep sweeps/exploration_rate.yaml --workers 2   (or --ray ADDRESS)
sweep: exploration_rate
description: >-
  Eval success of the learned insert vs the collection's random-action probability p
  (Lego, 500 collected episodes per cell, 3 seeds, 1000 trials each).
task: lego_stack
collect:
  tree: trees/lego_stack_collect.yaml
  noise_param: estimate_error  # collect under the eval's xy error (a disc of that radius)
  # The paper does not give this ablation's dataset size: its real collections held
  # 300-500 episodes and 400 rollouts reached 90 % at 6 mm in sim (pose_uncertainty.yaml).
  episodes: 500
train:
  # 2400 steps = 12 000 critic updates at batch 512 (the shipped policy's step count,
  # policies/README.md). Wrist crop + full state, as the paper's policy: the project's
  # default encoder is pre-trained on the goal offset and frozen, so a step costs about a
  # state-only one (docs/learning.md); sensing.yaml measures what each modality adds.
  steps: 2400
  sensing: both
eval:
  tree: trees/lego_stack.yaml
  trials: 1000  # the paper: 3 seeds, results on 1000 policy rollouts
  # The paper quotes pose uncertainty in mm only. 6 deg of rotation noise on top makes a
  # third of our picks fail before the insert (17 of 50 Lego trials with either tree at
  # 30a76c7; MP & PE: 39 of 100 in bench/RESULTS.md's 6-D noise table), which would
  # measure the pick, not the policy: 2 deg here.
  noise_mm: 6
  noise_dist: uniform  # per axis within +-noise: a bounded uncertainty, as the collection's disc
  noise_axes: planar  # x, y, yaw: the bench protocol (bench/RESULTS.md)
  noise_deg: 2
grid:
  p: [0.0, 0.3, 0.6, 0.8, 1.0]
  seed: [0, 1, 2]
