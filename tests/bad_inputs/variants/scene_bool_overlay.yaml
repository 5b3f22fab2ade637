variant: scene_bool
task:
  scene: {config: {peg_side: on}}
