tree: no_children
root:
  sequence:
    name: nothing
    children: []
