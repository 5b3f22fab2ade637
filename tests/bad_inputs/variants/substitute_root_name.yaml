variant: whole_tree_by_name
substitute:
  "mppe": succeed
