# yaml-language-server: $schema=../../schemas/tree.schema.json
# A seat check that trusts neither the grasp nor the travel since the first contact: the part
# released, the F/T tared and checked for drift in free space, the shut fingers touch its top
# and lift clear (the reading must be back near zero), and `seat_height` compares that height
# with the seated one in the target's estimated frame.
tree: seat_probe
description: Touch the released part's top with the fingers shut and check it lies at the seated height.
params:
  target: {description: the object the part was inserted into}
  height: {description: "m: the TCP's z in the target's frame when touching a seated part's top"}
  tolerance: {default: 0.0008, description: m either side of height}
  travel: {default: 0.1, description: m down to the part's top before giving up}
root:
  sequence:
    name: probe
    children:
      - release: {name: shut, width: 0.002}
      - tare: {name: tare_free}
      - approach_until_contact: {name: touch, force_threshold: 3.0, max_travel: "${params.travel}"}
      # A bias that starts to move after the tare can stop the touch in free space: lifted
      # clear, the reading must be back near zero before the touch's height counts.
      - retreat: {name: clear, height: 0.005, speed: 0.02}
      - unloaded: {name: no_load}
      - seat_height: {name: check_height, target: "${params.target}", height: "${params.height}", tolerance: "${params.tolerance}"}
      - retreat: {name: away, height: 0.08}
