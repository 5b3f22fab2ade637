# The misspelt name is written here; the subtree's leaves only pass it on.
tree: misspelt_object_via_subtree
root:
  subtree:
    file: subtrees/pick.yaml
    params:
      object: pegg
      pregrasp: ${task.waypoints.pregrasp}
      grasp: ${task.waypoints.grasp}
