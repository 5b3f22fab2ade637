tree: wrong_type_list
root:
  retreat: {height: [0.05, 0.08]}
