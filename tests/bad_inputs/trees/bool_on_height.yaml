tree: bool_on_height
root:
  retreat: {height: on}
