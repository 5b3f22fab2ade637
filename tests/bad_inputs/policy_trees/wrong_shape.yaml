# Run from the repository root: policy paths are relative to the working directory.
tree: wrong_shape
root:
  q_success: {held: peg, policy: tests/bad_inputs/policies/wrong_shape}
