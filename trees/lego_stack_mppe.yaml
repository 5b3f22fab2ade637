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
