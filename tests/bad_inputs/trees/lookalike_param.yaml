tree: lookalike
root:
  retreat: {hеight: 0.1}
