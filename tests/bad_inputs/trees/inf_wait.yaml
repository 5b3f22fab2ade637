tree: inf_wait
root:
  wait: {seconds: .inf}
