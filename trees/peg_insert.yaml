# yaml-language-server: $schema=../schemas/tree.schema.json
# The paper's pipeline on peg_in_hole: detect -> approach -> grasp -> transport ->
# approach_until_contact -> learned_insert until q_success -> push_down -> release.
# Insert timeout (150 steps): spiral search where the part is; failing that, back off
# and try the learned insert once more; failing that, the yaw search (spirals at five yaws).
# A learned insert counts only with the peg in the hole (`seated`: 5 mm below the touch).
tree: peg_insert
description: Perception and planned motion in free space, the learned insert at the critical segment.
params:
  policy: {default: policies/peg_insert, description: the trained insert policy (crux train)}
root:
  sequence:
    name: ours
    children:
      - release: {name: open}
      - detect: {name: find_target, object: hole}
      - retry:
          name: pick
          attempts: 3
          child:
            subtree:
              name: try
              file: subtrees/mppe_pick.yaml
              params:
                object: peg
                pregrasp: ${task.waypoints.pregrasp}
                grasp: ${task.waypoints.grasp}
      - fallback:
          name: seat
          children:
            # a Q success with the peg still on the block's top (4 of 200 trials at 6 mm) is not
            # an insert: in the hole, the peg is at least 5 mm below where it touched the top
            # (the push-down at the end takes it home from there)
            - sequence:
                name: first
                children:
                  - subtree:
                      name: insert
                      file: subtrees/learned_insert.yaml
                      params: &insert
                        target: hole
                        held: peg
                        preinsert: ${task.waypoints.preinsert}
                        insert: ${task.waypoints.insert}
                        policy: ${params.policy}
                  - seated: {name: in_hole, travel: 0.005}
            - spiral_search:
                target: hole
                held: peg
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
                  # no re-detect here: with the peg in hand the hole's view pose is blocked
                  # (21 of 50 trials at 6 mm stopped there); the policy corrects the estimate
                  - retreat: {name: back_off, height: 0.04}
                  - subtree: {name: second, file: subtrees/learned_insert.yaml, params: *insert}
                  - seated: {name: in_hole, travel: 0.005}
            # Last: the yaw search. A 20 mm square peg with 0.1 mm clearance enters only within
            # ~0.6 deg of the hole's yaw (the estimate is off by up to 2 deg); it spirals at
            # five yaws about the estimate, stiff enough in x, y to beat the press's friction.
            # 1.4 mm about where the second insert left the peg (at 1 mm, 8 of the 16 misses in
            # 1000 trials had the hole just past the edge), on rings 0.2 mm apart so that the
            # five spirals end inside the 1800-tick budget (bench/RESULTS.md, "The peg's yaw
            # search").
            - spiral_search:
                name: yaw_search
                target: hole
                held: peg
                waypoint: ${task.waypoints.insert}
                force: 2.0
                pitch: 0.0002
                max_radius: 0.0014
                speed: 0.003
                seat_travel: ${task.critical_segment.seat_travel}
                centre: here
                yaw_offsets: [0, 1, -1, 2, -2]
                xy_stiffness: 5000.0
      - push_down:
          force: "${task.push_down.force}"
          duration: "${task.push_down.duration}"
          speed: "${task.push_down.speed}"
      - release: {name: let_go}
      - retreat: {name: away, height: 0.08}
      # The seat confirmed by a touch on the released peg's top at its seated depth: 74.51 mm
      # above the hole's frame with the peg on the hole's floor (placed there in the cell), +- the
      # evaluator's 1 mm depth tolerance; a peg on the block's top or stopped short reads higher.
      # Denied: the fingers, still on its top, press it at the push-down's force, lift and
      # touch again (subtrees/seat_probe.yaml).
      - fallback:
          name: confirm
          children:
            - subtree: {name: probe, file: subtrees/seat_probe.yaml, params: &probe {target: hole, height: 0.07451, tolerance: 0.001}}
            - sequence:
                name: repress
                children:
                  - push_down: {name: press_again, force: "${task.push_down.force}", duration: "${task.push_down.duration}", speed: "${task.push_down.speed}"}
                  - retreat: {name: lift, height: 0.01}
                  - subtree: {name: reprobe, file: subtrees/seat_probe.yaml, params: *probe}
