tree: bool_threshold
root:
  parallel:
    success: no
    children: [succeed, succeed]
