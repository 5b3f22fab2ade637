tree: int_key
root:
  retreat: {1: 0.05}
