# Written by `crux demo record fan_cover` from demo/trajectory.npz; do not edit.
# pregrasp/grasp: TCP in the pick object's frame; preinsert/insert: the held object
# in the target object's frame (m, quaternion w x y z).
pregrasp:
  frame: cover
  p: [8.9e-05, 8.0e-06, 0.09911]
  q: [0.000643, 1.0, -7.1e-05, -0.000252]
grasp:
  frame: cover
  p: [8.9e-05, 8.0e-06, 0.01911]
  q: [0.000643, 1.0, -7.1e-05, -0.000252]
preinsert:
  frame: base
  p: [0.000104, 7.0e-06, 0.03223]
  q: [1.0, 0.000248, 0.000197, 1.6e-05]
insert:
  frame: base
  p: [-0.000299, -9.1e-05, 0.02]
  q: [1.0, 0.000248, 0.000197, 1.6e-05]
