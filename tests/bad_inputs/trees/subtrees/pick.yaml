# A pick subtree for the corpus: its leaves take the object from the includer.
tree: pick
params:
  object: {description: the part to pick}
  pregrasp: {description: TCP waypoint above the part}
  grasp: {description: TCP waypoint at the grasp}
root:
  sequence:
    - detect: {object: "${params.object}"}
    - approach: {object: "${params.object}", waypoint: "${params.pregrasp}"}
    - approach: {object: "${params.object}", waypoint: "${params.grasp}", speed: 0.03}
    - grasp: {object: "${params.object}"}
