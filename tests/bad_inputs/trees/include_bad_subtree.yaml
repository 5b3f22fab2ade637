tree: include_bad
root:
  subtree: {file: duplicate_key.yaml}
