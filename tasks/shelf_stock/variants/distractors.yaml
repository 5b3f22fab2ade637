# yaml-language-server: $schema=../../../schemas/variant.schema.json
# Out of distribution: clutter near the part. Three boxes (blue, purple, magenta: none in the
# yellow salt box's band, H 20-34, nor the green shelf's, H 35-85) land 70-90 mm from the salt
# box at seeded bearings each reset. Same parts and colours, so the same meshes, waypoints,
# trees and policy.
variant: distractors
description: Shelf stocking with three blue, purple and magenta boxes near the salt box.
task:
  scene:
    config:
      distractors: 3
      distractor_rgba:
        - [0.1, 0.25, 0.85, 1.0]  # hue 114 (OpenCV): blue, as the right neighbour
        - [0.45, 0.15, 0.65, 1.0]  # hue 138: purple
        - [0.85, 0.1, 0.6, 1.0]  # hue 160: magenta
