# a tree name with spaces and a slash: node paths start with it
tree: my tree/v2
root:
  retreat: {height: 0.05}
