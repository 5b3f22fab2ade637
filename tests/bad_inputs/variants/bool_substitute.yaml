variant: bool_sub
substitute:
  "**/seat/guarded":
    spiral_search: {target: hole, held: peg, force: yes}
