# yaml-language-server: $schema=../../../schemas/variant.schema.json
# Fan cover (difficult), after the paper: distractor objects near the part and changed surface
# colours. Three boxes (red, yellow, green: none in the cover's cyan band) land 70-90 mm from
# the cover at seeded bearings each reset; a grey-blue mat (too unsaturated for the colour
# segmenter) covers the pick region; the base is magenta instead of purple. Same geometry, so
# the same meshes, waypoints and trees; a policy trained on the plain task is evaluated here.
variant: hard
description: Fan cover with three distractors near the cover, a grey-blue mat and a magenta base.
task:
  scene:
    config:
      distractors: 3
      mat_rgba: [0.55, 0.6, 0.7, 1.0]
      base_rgba: [0.75, 0.15, 0.55, 1.0]  # hue 160 (OpenCV): magenta
  objects:
    base:
      prompt: magenta fan base
      colour: magenta
