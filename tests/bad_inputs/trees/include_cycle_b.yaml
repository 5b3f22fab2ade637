tree: cycle_b
root:
  subtree: {file: include_cycle_a.yaml}
