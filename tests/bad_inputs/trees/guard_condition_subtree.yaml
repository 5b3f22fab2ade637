tree: guard_condition_subtree
root:
  guard:
    condition:
      subtree: {file: include_missing.yaml}  # an include is a tree, not a condition leaf
    child: release
