# yaml-language-server: $schema=../../../schemas/variant.schema.json
# Out of distribution: changed colours. A dark slate mat (1 mm, too unsaturated for the colour
# segmenter) covers the pick region; the peg is green instead of orange and the hole block
# magenta instead of blue. Same geometry, so the same meshes, waypoints and trees; the prompts
# name the new colours so that the classical adapter segments them.
variant: colours
description: Peg-in-hole with a green peg, a magenta hole block and a dark slate mat.
task:
  scene:
    config:
      mat_rgba: [0.25, 0.27, 0.3, 1.0]
      peg_rgba: [0.1, 0.65, 0.2, 1.0]  # hue 66 (OpenCV): green
      hole_rgba: [0.8, 0.1, 0.55, 1.0]  # hue 161: magenta
  objects:
    peg:
      prompt: green peg
      colour: green
    hole:
      prompt: magenta hole block
      colour: magenta
