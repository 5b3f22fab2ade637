variant: nan_centre
task:
  objects:
    peg:
      search: {centre: [0.47, .nan, 0.0]}
