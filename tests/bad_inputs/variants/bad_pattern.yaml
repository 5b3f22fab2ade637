variant: bad_pattern
substitute:
  "main//seat guarded":
    release: {}
