tree: dup
root:
  retreat:
    height: 0.05
    height: 0.08
