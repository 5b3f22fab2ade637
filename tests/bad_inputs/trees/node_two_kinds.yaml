tree: two_kinds
root:
  release: {}
  retreat: {height: 0.05}
