tree: include_nul
root:
  subtree: {file: "subtrees/pick\0.yaml"}
