# yaml-language-server: $schema=../../../schemas/variant.schema.json
# A magenta 2x2 brick onto the blue 2x4, centred: its four holes take the base's middle studs.
# The mesh is the scene's own outer shape: `make_scene("lego_stack", brick_size="2x2")
# .object_mesh("brick").export(...)` (the same export `crux demo record` does for the 2x4).
variant: brick_2x2
description: Magenta 2x2 LEGO brick pressed onto the middle of the blue 2x4.
task:
  scene:
    config:
      brick_size: 2x2
      brick_mass: 0.0011  # kg, a real 2x2 brick
      brick_rgba: [0.85, 0.1, 0.6, 1.0]  # hue 160 (OpenCV): magenta, clear of red's 172-7
  objects:
    brick:
      prompt: magenta lego brick
      mesh: ../meshes/brick_2x2.stl
      colour: magenta
      yaw_symmetry_deg: 90
