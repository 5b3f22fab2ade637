tree: bool_param_default
params:
  force: {default: true}
root:
  push_down: {force: "${params.force}"}
