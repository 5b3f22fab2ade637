tree: negative
root:
  retreat: {height: -0.05}
