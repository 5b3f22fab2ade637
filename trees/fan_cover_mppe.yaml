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
