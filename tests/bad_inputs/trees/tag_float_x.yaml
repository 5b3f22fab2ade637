tree: tag_float
root:
  wait: {seconds: !!float "x"}
