tree: include_shipped
root:
  subtree: {file: ../../../trees/subtrees/mppe_pick.yaml}
