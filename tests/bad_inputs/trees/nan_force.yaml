tree: nan_force
root:
  push_down: {force: .nan}
