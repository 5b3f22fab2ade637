# A tree written before the critical segment was passed whole: the old name says the new one.
tree: old_segment_param
root:
  explore_insert:
    target: hole
    held: peg
    waypoint: ${task.waypoints.insert}
    segment: ${task.critical_segment}
    epsilon: ${task.critical_segment.success_epsilon}
