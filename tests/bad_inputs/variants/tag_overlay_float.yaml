variant: tag_float
task:
  spiral: {force: !!float "x"}
