# yaml-language-server: $schema=../../../schemas/variant.schema.json
# Out of distribution: clutter near the part, the first half of the paper's hard variant
# (`hard.yaml` adds the colour changes too). Three boxes (red, yellow, green: the scenes'
# default distractor colours, none in the cyan cover's band, H 86-99, nor the purple base's,
# H 129-150) land 70-90 mm from the cover at seeded bearings each reset. Same parts and
# colours, so the same meshes, waypoints, trees and policy.
variant: distractors
description: Fan cover with three red, yellow and green boxes near the cover.
task:
  scene:
    config:
      distractors: 3
