# yaml-language-server: $schema=../schemas/tree.schema.json
# The paper's pipeline on lego_stack: detect -> approach -> grasp -> transport ->
# approach_until_contact -> learned_insert until q_success -> push_down -> release.
# Insert timeout (150 steps): spiral search where the part is; failing that, back off,
# re-detect the target and try the learned insert once more; not seated after the push-down
# (travel since contact): a spiral where the brick is, then the whole insert once more.
# Released, the brick is pressed once more from above with the fingers shut
# (subtrees/press_from_above.yaml).
tree: lego_stack
description: Perception and planned motion in free space, the learned insert at the critical segment.
params:
  policy: {default: policies/lego_stack, description: the trained insert policy (crux train)}
root:
  sequence:
    name: ours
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
      # A premature Q success leaves the brick on the stud tops; push-down does not always
      # seat it from there. `seated` checks the travel since contact; failing, a spiral where the
      # brick is, and failing that the whole insert once more from pre-insert.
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
                            target: base_brick
                            held: brick
                            preinsert: ${task.waypoints.preinsert}
                            insert: ${task.waypoints.insert}
                            policy: ${params.policy}
                      - spiral_search: &spiral
                          target: base_brick
                          held: brick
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
                            - detect: {name: redetect, object: base_brick}
                            - subtree: {name: second, file: subtrees/learned_insert.yaml, params: *insert}
                - push_down: {force: "${task.push_down.force}", duration: "${task.push_down.duration}"}
                # left on the stud tops a millimetre or two off: the same spiral, still held
                - fallback:
                    name: settle
                    children:
                      - seated: {name: check_seated, travel: "${task.critical_segment.seat_travel}"}
                      - spiral_search: *spiral
      - release: {name: let_go}
      - retreat: {name: clear, height: 0.012}  # the pads' ends above the studs
      - subtree: {name: from_above, file: subtrees/press_from_above.yaml, params: {force: 25.0, travel: 0.02}}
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
