variant: list_rules
substitute:
  - "**/seat/guarded"
