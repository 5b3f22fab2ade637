tree: tiny_quat
root:
  transport:
    target: hole
    held: peg
    waypoint: {frame: hole, p: [0.0, 0.0, 0.03], q: [1.0e-9, 0.0, 0.0, 1.0e-9]}
