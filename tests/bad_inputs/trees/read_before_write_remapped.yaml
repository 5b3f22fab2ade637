tree: read_before_write_remapped
root:
  sequence:
    - approach: {object: hole, waypoint: "${task.waypoints.preinsert}", ports: {pose: "{hole_pose}"}}
    - detect: {object: hole, ports: {pose: "{hole_pose}"}}
