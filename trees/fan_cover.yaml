# yaml-language-server: $schema=../schemas/tree.schema.json
# The paper's pipeline on fan_cover: detect -> approach -> grasp -> transport ->
# approach_until_contact -> learned_insert until q_success -> push_down -> release.
# Insert timeout (150 steps): spiral search where the part is; failing that, back off and
# try the learned insert once more (no re-detect: the 56 mm cover in hand hides the base from
# the view pose); not seated after the push-down (travel since contact): the whole insert once more.
tree: fan_cover
description: Perception and planned motion in free space, the learned insert at the critical segment.
params:
  policy: {default: policies/fan_cover, description: the trained insert policy (crux train)}
root:
  sequence:
    name: ours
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
      # A premature Q success leaves the cover on the stud tops, where the push-down cannot
      # snap it. `seated` checks the travel since contact and, failing, the whole insert runs
      # once more from pre-insert.
      - retry:
          name: insert
          attempts: 2
          child:
            sequence:
              name: attempt
              children:
                - fallback:
                    name: seat
                    children:
                      - subtree:
                          name: first
                          file: subtrees/learned_insert.yaml
                          params: &insert
                            target: base
                            held: cover
                            preinsert: ${task.waypoints.preinsert}
                            insert: ${task.waypoints.insert}
                            policy: ${params.policy}
                      - spiral_search:
                          target: base
                          held: cover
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
                            - retreat: {name: back_off, height: 0.03}
                            - subtree: {name: second, file: subtrees/learned_insert.yaml, params: *insert}
                - push_down: {force: "${task.push_down.force}", duration: "${task.push_down.duration}", speed: "${task.push_down.speed}"}
                - seated: {name: check_seated, travel: "${task.critical_segment.seat_travel}"}
      - release: {name: let_go}
      - retreat: {name: away, height: 0.08}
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
