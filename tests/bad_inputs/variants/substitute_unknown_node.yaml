variant: bad_node
substitute:
  "**/seat/guarded":
    spiral_serch: {target: hole}
