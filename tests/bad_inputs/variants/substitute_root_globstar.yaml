variant: whole_tree_deep
substitute:
  "**":
    sequence: [succeed]
