# yaml-language-server: $schema=../schemas/tree.schema.json
tree: lego_stack_mppe
description: MP & PE on lego_stack - pose estimation and planned motion, no learning.
root:
  sequence:
    name: mppe
    children:
      - release: {name: open}
      - detect: {name: find_target, object: base_brick}
      - retry:
          name: pick
          attempts: 3
          child:
            subtree:
              name: try
              file: subtrees/mppe_pick.yaml
              params:
                object: brick
                pregrasp: ${task.waypoints.pregrasp}
                grasp: ${task.waypoints.grasp}
      - subtree:
          name: place
          file: subtrees/mppe_insert.yaml
          params:
            target: base_brick
            held: brick
            preinsert: ${task.waypoints.preinsert}
            insert: ${task.waypoints.insert}
      # as in trees/lego_stack.yaml: the place ends released, 80 mm above the brick
      - subtree: {name: from_above, file: subtrees/press_from_above.yaml, params: {force: 25.0, travel: 0.1}}
      # The seat confirmed by a touch on the released brick's top at its seated height (28.41-28.47
      # mm above base_brick's frame on 30 seated seeds; on the stud tops +1.7): denied, the
      # fingers still on its top press it at 40 N, lift and touch again (subtrees/seat_probe.yaml).
      # +- 0.2 mm: a brick 0.39 mm proud read +0.24 (12 mm, seed 65); seated ones read -0.05 to
      # +0.13, and -0.13 to +0.02 once re-pressed (the first touch up to +0.27, or +0.38 at 6 mm).
      - fallback:
          name: confirm
          children:
            - subtree: {name: probe, file: subtrees/seat_probe.yaml, params: &probe {target: base_brick, height: 0.02844, tolerance: 0.0002}}
            - sequence:
                name: repress
                children:
                  - push_down: {name: press_again, force: 40.0, duration: 1.0, speed: "${task.push_down.speed}"}
                  - retreat: {name: lift, height: 0.01}
                  - subtree: {name: reprobe, file: subtrees/seat_probe.yaml, params: *probe}
      # A brick a stud pitch over or turned a quarter lies at the seated height too (25 of the
      # 34 silent failures at 6 mm): seen from 10 cm straight above, a seated one leaves none of
      # the base's top (9.6 mm, its studs' tops 11.3 mm above base_brick's frame) in view.
      # A dropped frame shows nothing, which `covered` refuses to read as cover: one more look.
      - retry:
          name: look
          attempts: 2
          child:
            covered: {name: covers_base, target: base_brick, low: 0.0086, high: 0.0123}
