# yaml-language-server: $schema=../schemas/tree.schema.json
# The paper's pipeline on shelf_stock: detect -> approach -> grasp -> transport ->
# approach_until_contact -> learned_insert until q_success -> push_down -> release.
# Insert timeout (150 steps): spiral search where the part is; failing that, back off
# and try the learned insert once more.
tree: shelf_stock
description: Perception and planned motion in free space, the learned insert at the critical segment.
params:
  policy: {default: policies/shelf_stock, description: the trained insert policy (crux train)}
root:
  sequence:
    name: ours
    children:
      - release: {name: open}
      - detect: {name: find_target, object: shelf}
      - retry:
          name: pick
          attempts: 3
          child:
            subtree:
              name: try
              file: subtrees/mppe_pick.yaml
              params:
                object: salt_box
                pregrasp: ${task.waypoints.pregrasp}
                grasp: ${task.waypoints.grasp}
      - fallback:
          name: seat
          children:
            - subtree:
                name: first
                file: subtrees/learned_insert.yaml
                params: &insert
                  target: shelf
                  held: salt_box
                  preinsert: ${task.waypoints.preinsert}
                  insert: ${task.waypoints.insert}
                  policy: ${params.policy}
                  # preinsert is 34 mm above the seat and the gap is open across the row: a box
                  # already over the gap drops in untouched, so touch down to the shelf floor
                  touch_travel: 0.045
            - spiral_search:
                target: shelf
                held: salt_box
                waypoint: ${task.waypoints.insert}
                force: ${task.spiral.force}
                pitch: ${task.spiral.pitch}
                max_radius: ${task.spiral.max_radius}
                speed: ${task.spiral.speed}
                seat_travel: ${task.critical_segment.seat_travel}
                centre: here  # where the learned insert left the part
            - sequence:
                name: again
                children:
                  # no re-detect here, as on the peg: the box in hand hides the gap from the
                  # view pose; the policy corrects the estimate from the wrist crop and F/T
                  - retreat: {name: back_off, height: 0.04}
                  - subtree: {name: second, file: subtrees/learned_insert.yaml, params: *insert}
      - push_down: {force: "${task.push_down.force}", duration: "${task.push_down.duration}", speed: "${task.push_down.speed}"}
      - release: {name: let_go}
      - retreat: {name: away, height: 0.08}
      # The seat confirmed by a touch on the released box's top at the shelf's height plus the
      # box's: 99.52 mm above the shelf's frame with the box on the board (placed there in the
      # cell), +- 1 mm; a box left on a neighbour reads 30 mm higher. Not the evaluator's 2 mm:
      # seated boxes touch within -0.08 / +0.14 mm (899 trials), and a box tilted ~55 deg
      # across the gap gave its edge at -1.7 and +1.6 mm (bench/RESULTS.md, "The peg's yaw
      # search, the Lego on today's trees, the shelf's visual recipe").
      # Denied: the fingers, still on its top, press it at the push-down's force, lift and
      # touch again (subtrees/seat_probe.yaml).
      - fallback:
          name: confirm
          children:
            - subtree: {name: probe, file: subtrees/seat_probe.yaml, params: &probe {target: shelf, height: 0.09952, tolerance: 0.001}}
            - sequence:
                name: repress
                children:
                  - push_down: {name: press_again, force: "${task.push_down.force}", duration: "${task.push_down.duration}", speed: "${task.push_down.speed}"}
                  - retreat: {name: lift, height: 0.01}
                  - subtree: {name: reprobe, file: subtrees/seat_probe.yaml, params: *probe}
