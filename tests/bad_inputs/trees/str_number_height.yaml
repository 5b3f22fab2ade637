tree: str_height
root:
  retreat: {height: "0.05"}
