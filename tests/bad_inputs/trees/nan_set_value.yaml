tree: nan_set
root:
  set: {key: limit, value: [1.0, .NaN]}
