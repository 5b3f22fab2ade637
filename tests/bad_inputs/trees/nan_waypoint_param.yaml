tree: nan_waypoint
root:
  approach:
    object: peg
    waypoint: {frame: peg, p: [0.0, .nan, 0.1]}
