tree: tag_int_empty
root:
  running: {ticks: !!int ""}
