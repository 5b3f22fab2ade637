tree: four_branches
root:
  if_then_else:
    - check: {key: holding}
    - release: {}
    - retreat: {height: 0.05}
    - release: {}
