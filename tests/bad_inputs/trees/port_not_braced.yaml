tree: port_not_braced
root:
  sequence:
    - detect: {object: hole, ports: {pose: hole_pose}}
    - approach: {object: hole, waypoint: "${task.waypoints.preinsert}", ports: {pose: "{hole_pose}"}}
