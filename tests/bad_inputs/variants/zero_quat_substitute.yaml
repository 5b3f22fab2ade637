variant: zero_quat
substitute:
  "**/pregrasp":
    approach:
      object: peg
      waypoint: {frame: peg, p: [0.0, 0.0, 0.12], q: [0.0, 0.0, 0.0, 0.0]}
