variant: bell_pattern
substitute:
  "**/gr\aasp": succeed
