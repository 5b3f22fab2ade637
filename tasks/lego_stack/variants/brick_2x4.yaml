# yaml-language-server: $schema=../../../schemas/variant.schema.json
# A purple 2x4 brick onto the blue 2x4: the task's own geometry in another colour.
variant: brick_2x4
description: Purple 2x4 LEGO brick pressed onto the blue 2x4 (same geometry, other colour).
task:
  scene:
    config: {brick_size: 2x4, brick_rgba: [0.45, 0.1, 0.75, 1.0]}  # hue 136 (OpenCV): purple
  objects:
    brick:
      prompt: purple lego brick
      colour: purple
