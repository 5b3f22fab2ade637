tree: include_missing
root:
  subtree: {file: subtrees/no_such_file.yaml}
