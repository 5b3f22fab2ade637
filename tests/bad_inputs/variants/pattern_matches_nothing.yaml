variant: no_match
substitute:
  "**/seat/guarded_typo":
    release: {}
