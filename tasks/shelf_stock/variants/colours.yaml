# yaml-language-server: $schema=../../../schemas/variant.schema.json
# Out of distribution: changed colours. A dark grey mat (1 mm, too unsaturated for the colour
# segmenter) covers the pick region; the salt box is green instead of yellow and the shelf
# purple instead of green (the neighbours stay red and blue, clear of both). Same geometry, so
# the same meshes, waypoints and trees; the prompts name the new colours so that the classical
# adapter segments them.
variant: colours
description: Shelf stocking with a green salt box, a purple shelf and a dark grey mat.
task:
  scene:
    config:
      mat_rgba: [0.3, 0.3, 0.3, 1.0]
      box_rgba: [0.1, 0.6, 0.2, 1.0]  # hue 66 (OpenCV): green
      shelf_rgba: [0.45, 0.15, 0.65, 1.0]  # hue 138: purple
  objects:
    salt_box:
      prompt: green cardboard salt box
      colour: green
    shelf:
      prompt: purple shelf
      colour: purple
