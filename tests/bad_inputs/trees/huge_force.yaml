tree: absurd_force
root:
  push_down: {force: 1.0e+9}
