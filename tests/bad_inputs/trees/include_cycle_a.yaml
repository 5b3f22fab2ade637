tree: cycle_a
root:
  subtree: {file: include_cycle_b.yaml}
