# Run from the repository root: policy paths are relative to the working directory.
tree: no_state_dim
root:
  q_success: {held: peg, policy: tests/bad_inputs/policies/no_state_dim}
