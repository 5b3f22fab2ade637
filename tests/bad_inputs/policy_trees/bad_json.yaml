# Run from the repository root: policy paths are relative to the working directory.
tree: bad_json
root:
  q_success: {held: peg, policy: tests/bad_inputs/policies/bad_json}
