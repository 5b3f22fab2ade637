tree: unclosed
root:
  sequence:
    children:
      - release: {name: open
      - retreat: {height: 0.05}
