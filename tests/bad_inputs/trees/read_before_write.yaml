tree: read_before_write
root:
  sequence:
    - fallback:
        - check: {key: hole_known}  # set already? (asks, so it may be unset)
        - detect: {object: hole}
    - approach: {object: hole, waypoint: "${task.waypoints.preinsert}"}
