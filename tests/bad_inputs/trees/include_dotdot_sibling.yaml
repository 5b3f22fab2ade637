tree: include_sibling
root:
  subtree: {file: ../tasks/empty.yaml}
