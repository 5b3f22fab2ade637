tree: zero_quat
root:
  approach:
    object: peg
    waypoint: {frame: peg, p: [0.0, 0.0, 0.1], q: [0, 0, 0, 0]}
