# Independent problems: every one must be reported in the same run.
tree: several_problems
root:
  sequence:
    - detect: {object: hoel, camera: wirst}
    - grasp: {object: peg, force: 700.0}
    - transport: {target: hole, held: pge, waypoint: "${task.waypoints.preinsrt}"}
    - retreat: {hieght: 0.05}
