tree: unknown_param
root:
  retreat: {height: 0.05, hieght: 0.05}
