variant: light_peg
task:
  scene:
    config: {peg_density: -10.0}
