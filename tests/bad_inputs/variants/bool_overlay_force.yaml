variant: bool_force
task:
  push_down: {force: on}
