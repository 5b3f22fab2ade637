# Written by `crux demo record shelf_stock` from demo/trajectory.npz; do not edit.
# pregrasp/grasp: TCP in the pick object's frame; preinsert/insert: the held object
# in the target object's frame (m, quaternion w x y z).
pregrasp:
  frame: salt_box
  p: [0.000113, 1.0e-06, 0.138619]
  q: [0.000623, 1.0, -8.4e-05, -0.000349]
grasp:
  frame: salt_box
  p: [0.000113, 1.0e-06, 0.058619]
  q: [0.000623, 1.0, -8.4e-05, -0.000349]
preinsert:
  frame: shelf
  p: [0.000113, 2.6e-05, 0.05394]
  q: [1.0, 0.000159, 0.000305, 4.0e-05]
insert:
  frame: shelf
  p: [0.000124, -4.0e-06, 0.019999]
  q: [1.0, 0.000159, 0.000305, 4.0e-05]
