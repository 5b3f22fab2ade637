# Run from the repository root: policy paths are relative to the working directory.
tree: truncated
root:
  q_success: {held: peg, policy: tests/bad_inputs/policies/truncated}
