# Run from the repository root. The damaged policy is named by this tree's param default;
# the subtree passes it to two leaves: the problem is reported at the default.
tree: damaged_via_param
params:
  policy: {default: tests/bad_inputs/policies/no_state_dim}
root:
  subtree: {file: subtrees/insert_until_q.yaml, params: {policy: "${params.policy}"}}
