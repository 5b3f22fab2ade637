# Written by `crux demo record lego_stack` from demo/trajectory.npz; do not edit.
# pregrasp/grasp: TCP in the pick object's frame; preinsert/insert: the held object
# in the target object's frame (m, quaternion w x y z).
pregrasp:
  frame: brick
  p: [8.2e-05, 7.0e-06, 0.091617]
  q: [0.000617, 1.0, -6.5e-05, -0.000223]
grasp:
  frame: brick
  p: [8.2e-05, 7.0e-06, 0.011617]
  q: [0.000617, 1.0, -6.5e-05, -0.000223]
preinsert:
  frame: base_brick
  p: [9.4e-05, 1.2e-05, 0.016007]
  q: [0.999999, 0.001104, 0.000149, 3.4e-05]
insert:
  frame: base_brick
  p: [-3.0e-06, -1.1e-05, 0.009808]
  q: [0.999999, 0.001104, 0.000149, 3.4e-05]
