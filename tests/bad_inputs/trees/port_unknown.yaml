tree: port_unknown
root:
  sequence:
    - detect: {object: hole, ports: {pose: "{hole_pose}"}}
    - approach:
        object: hole
        waypoint: ${task.waypoints.preinsert}
        ports: {pos: "{hole_pose}"}
