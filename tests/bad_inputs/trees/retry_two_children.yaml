tree: two_children
root:
  retry:
    attempts: 2
    children:
      - release: {}
      - retreat: {height: 0.05}
