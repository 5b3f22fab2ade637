variant: whole_tree
substitute:
  "*": succeed  # would make `crux run` print SUCCESS after 1 tick
