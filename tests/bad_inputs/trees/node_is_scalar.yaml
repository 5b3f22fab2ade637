tree: scalar_node
root:
  sequence:
    children:
      - 42
