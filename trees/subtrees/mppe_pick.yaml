# yaml-language-server: $schema=../../schemas/tree.schema.json
tree: mppe_pick
description: Detect the part, approach from above, grasp, lift; retried by the includer.
params:
  object: {description: the part to pick (a task object)}
  pregrasp: {description: TCP waypoint above the part (its frame)}
  grasp: {description: TCP waypoint at the grasp (part frame)}
  force: {default: 70.0, description: grasp force in N}
root:
  sequence:
    name: pick
    children:
      - release: {name: open}
      - detect: {name: find, object: "${params.object}"}
      - approach: {name: pregrasp, object: "${params.object}", waypoint: "${params.pregrasp}"}
      - approach:
          name: descend
          object: "${params.object}"
          waypoint: "${params.grasp}"
          speed: 0.03
      - grasp: {name: close, object: "${params.object}", force: "${params.force}"}
      - retreat: {name: lift, height: 0.08}
