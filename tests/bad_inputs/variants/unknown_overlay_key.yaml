variant: overlay_typo
task:
  objects:
    peg: {yaw_symetry_deg: 15}
