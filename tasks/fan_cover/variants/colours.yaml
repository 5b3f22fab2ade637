# yaml-language-server: $schema=../../../schemas/variant.schema.json
# Out of distribution: changed colours, the other half of the paper's hard variant (`hard.yaml`
# has a grey-blue mat and a magenta base, with distractors). A light grey mat (1 mm, too
# unsaturated for the colour segmenter) covers the pick region; the cover is yellow instead of
# cyan and the base blue instead of purple. Same geometry, so the same meshes, waypoints and
# trees; the prompts name the new colours so that the classical adapter segments them.
variant: colours
description: Fan cover with a yellow cover, a blue base and a light grey mat.
task:
  scene:
    config:
      mat_rgba: [0.8, 0.8, 0.78, 1.0]
      cover_rgba: [0.95, 0.8, 0.1, 1.0]  # hue 25 (OpenCV): yellow
      base_rgba: [0.1, 0.25, 0.85, 1.0]  # hue 114: blue
  objects:
    cover:
      prompt: yellow plastic fan cover
      colour: yellow
    base:
      prompt: blue fan base
      colour: blue
