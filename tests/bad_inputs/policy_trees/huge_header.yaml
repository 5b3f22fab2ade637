# Run from the repository root: policy paths are relative to the working directory.
tree: huge_header
root:
  q_success: {held: peg, policy: tests/bad_inputs/policies/huge_header}
