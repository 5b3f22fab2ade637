tree: misspelt_waypoint
root:
  approach: {object: peg, waypoint: "${task.waypoints.pregarsp}"}
