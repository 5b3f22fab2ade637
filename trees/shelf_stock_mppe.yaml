# yaml-language-server: $schema=../schemas/tree.schema.json
tree: shelf_stock_mppe
description: MP & PE on shelf_stock - pose estimation and planned motion, no learning.
root:
  sequence:
    name: mppe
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
      - subtree:
          name: place
          file: subtrees/mppe_insert.yaml
          params:
            target: shelf
            held: salt_box
            preinsert: ${task.waypoints.preinsert}
            insert: ${task.waypoints.insert}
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
