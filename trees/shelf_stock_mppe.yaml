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
