tree: lookalike_param
params:
  fоrce: {default: 10.0}
root: succeed
