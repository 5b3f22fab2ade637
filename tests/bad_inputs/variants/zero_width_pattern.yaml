variant: zero_width
substitute:
  "**/pre​grasp":
    release: {}
