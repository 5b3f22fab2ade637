tree: misspelt_waypoint_subtree_param
root:
  subtree:
    file: subtrees/pick.yaml
    params:
      object: peg
      pregrasp: ${task.waypoints.pregrasp}
      grasp: ${task.waypoints.grap}
