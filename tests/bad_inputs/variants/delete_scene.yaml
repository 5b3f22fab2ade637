variant: no_scene
task:
  scene: ~
