# yaml-language-server: $schema=../../../schemas/variant.schema.json
# Out of distribution: changed colours. A light grey mat (1 mm, too unsaturated for the colour
# segmenter, but a different surface in every image) covers the pick region; the pick brick is
# yellow instead of red and the base brick magenta instead of blue (the plate stays green, clear
# of both). Same geometry, so the same meshes, waypoints and trees; the prompts name the new
# colours so that the classical adapter segments them.
variant: colours
description: Lego stacking with a yellow brick, a magenta base brick and a light grey mat.
task:
  scene:
    config:
      mat_rgba: [0.8, 0.8, 0.78, 1.0]
      brick_rgba: [0.95, 0.8, 0.1, 1.0]  # hue 25 (OpenCV): yellow
      base_rgba: [0.8, 0.1, 0.55, 1.0]  # hue 161: magenta
  objects:
    brick:
      prompt: yellow lego brick
      colour: yellow
    base_brick:
      prompt: magenta lego brick
      colour: magenta
