tree: misspelt_object_param_default
params:
  target: {default: hloe}
root:
  spiral_search:
    target: ${params.target}
    held: peg
    waypoint: ${task.waypoints.insert}
