# yaml-language-server: $schema=../../schemas/tree.schema.json
# Pressed through the fingers, a stacked brick pivots about the pads and one end stays on the
# studs (1-7 deg tilt, ~1 mm proud: 17 of the 21 partial successes of the learned Lego tree at
# 6 mm). Pressed from above with the fingers shut there is no grasp to slip: 5 of 5 of those
# trials seated. Starts with the part released and the pads above its top.
tree: press_from_above
description: Shut the fingers, move down onto the released part and press it with the fingertips.
params:
  force: {description: N pressed on the part's top}
  travel: {description: m down to the part's top before giving up}
root:
  sequence:
    name: press
    children:
      # `release` to a smaller width succeeds at once, with the fingers still closing: closing
      # 3 mm above the brick, they caught on the studs' tops under the 3 N threshold while the
      # approach's target ran on, then slipped off into the gap between them and hit the brick
      # at up to 85 N (7 of 50 trials over 50 N). Shut first, then touch slowly: 27-30 N on
      # those seeds (bench/RESULTS.md, "Gentler presses").
      - release: {name: shut, width: 0.002}
      - wait: {name: let_them_shut, seconds: 0.5}  # 70 mm to shut: ~0.47 s
      - approach_until_contact: {name: touch_top, speed: 0.01, force_threshold: 3.0, max_travel: "${params.travel}"}
      - push_down: {name: press_top, force: "${params.force}", duration: 1.0}
      - retreat: {name: away, height: 0.08}
