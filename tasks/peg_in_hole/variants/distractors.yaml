# yaml-language-server: $schema=../../../schemas/variant.schema.json
# Out of distribution: clutter near the part. Three boxes (green, purple, magenta: none in the
# peg's explicit band, H 8-30, nor the blue hole block's, H 100-128; red is left out, its hue
# 0 is 8 units from the peg's band) land 70-90 mm from the peg at seeded bearings each reset.
# Same parts and colours, so the same meshes, waypoints, trees and policy.
variant: distractors
description: Peg-in-hole with three green, purple and magenta boxes near the peg.
task:
  scene:
    config:
      distractors: 3
      distractor_rgba:
        - [0.1, 0.6, 0.2, 1.0]  # hue 66 (OpenCV): green
        - [0.45, 0.15, 0.65, 1.0]  # hue 138: purple
        - [0.85, 0.1, 0.6, 1.0]  # hue 160: magenta
