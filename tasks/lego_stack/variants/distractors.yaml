# yaml-language-server: $schema=../../../schemas/variant.schema.json
# Out of distribution: clutter near the part. Three boxes (yellow, green, magenta: none in the
# red brick's band, H 172-7, nor the blue base brick's, H 100-128) land 70-90 mm from the brick
# at seeded bearings each reset, as in fan cover's hard variant (where the tallest lands on the
# finger axis, the open fingers, 61 mm out, come down on it). Same parts and colours, so the
# same meshes, waypoints, trees and policy.
variant: distractors
description: Lego stacking with three yellow, green and magenta boxes near the red brick.
task:
  scene:
    config:
      distractors: 3
      distractor_rgba:
        - [0.95, 0.8, 0.1, 1.0]  # hue 25 (OpenCV): yellow
        - [0.1, 0.6, 0.2, 1.0]  # hue 66: green (the plate's colour; nothing segments green)
        - [0.85, 0.1, 0.6, 1.0]  # hue 160: magenta
