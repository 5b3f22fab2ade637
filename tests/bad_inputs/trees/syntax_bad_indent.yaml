tree: bad_indent
root:
  sequence:
    children:
      - release: {name: open}
     - retreat: {height: 0.05}
