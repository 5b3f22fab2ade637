# Written by `crux demo record peg_in_hole` from demo/trajectory.npz; do not edit.
# pregrasp/grasp: TCP in the pick object's frame; preinsert/insert: the held object
# in the target object's frame (m, quaternion w x y z).
pregrasp:
  frame: peg
  p: [0.000103, 6.0e-06, 0.125555]
  q: [0.000641, 1.0, -8.5e-05, -0.000314]
grasp:
  frame: peg
  p: [0.000103, 6.0e-06, 0.045555]
  q: [0.000641, 1.0, -8.5e-05, -0.000314]
preinsert:
  frame: hole
  p: [0.000108, 2.2e-05, 0.033603]
  q: [1.0, 0.000226, 0.000252, 5.3e-05]
insert:
  frame: hole
  p: [4.0e-05, 5.0e-06, 0.004999]
  q: [1.0, 0.000226, 0.000252, 5.3e-05]
