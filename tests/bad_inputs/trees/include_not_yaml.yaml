tree: include_not_yaml
root:
  subtree: {file: subtrees/pick.txt}
