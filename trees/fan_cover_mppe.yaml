# yaml-language-server: $schema=../schemas/tree.schema.json
tree: fan_cover_mppe
description: MP & PE on fan_cover - pose estimation and planned motion, no learning.
root:
  sequence:
    name: mppe
    children:
      - release: {name: open}
      - detect: {name: find_target, object: base}
      - retry:
          name: pick
          attempts: 3
          child:
            subtree:
              name: try
              file: subtrees/mppe_pick.yaml
              params:
                object: cover
                pregrasp: ${task.waypoints.pregrasp}
                grasp: ${task.waypoints.grasp}
      - subtree:
          name: place
          file: subtrees/mppe_insert.yaml
          params:
            target: base
            held: cover
            preinsert: ${task.waypoints.preinsert}
            insert: ${task.waypoints.insert}
      # The seat confirmed by a touch on the released cover's top at its seated height: 54.45 mm
      # above the base's frame with the plate on the base (placed there in the cell), +- the
      # evaluator's 0.5 mm; a cover on the stud tops or held up by unsnapped hooks reads higher.
      # Denied: the fingers, still on its top, press it at the push-down's force, lift and
      # touch again (subtrees/seat_probe.yaml).
      - fallback:
          name: confirm
          children:
            - subtree: {name: probe, file: subtrees/seat_probe.yaml, params: &probe {target: base, height: 0.05445, tolerance: 0.0005}}
            - sequence:
                name: repress
                children:
                  - push_down: {name: press_again, force: "${task.push_down.force}", duration: "${task.push_down.duration}", speed: "${task.push_down.speed}"}
                  - retreat: {name: lift, height: 0.01}
                  - subtree: {name: reprobe, file: subtrees/seat_probe.yaml, params: *probe}
