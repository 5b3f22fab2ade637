# yaml-language-server: $schema=../schemas/tree.schema.json
tree: peg_insert_mppe
description: MP & PE on peg_in_hole - pose estimation and planned motion, no learning.
root:
  sequence:
    name: mppe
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
      - subtree:
          name: place
          file: subtrees/mppe_insert.yaml
          params:
            target: hole
            held: peg
            preinsert: ${task.waypoints.preinsert}
            insert: ${task.waypoints.insert}
            spiral_xy_stiffness: 5000.0  # at the controller's 600 N/m the press's friction holds the peg still
