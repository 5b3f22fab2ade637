tree: tag_bool
root:
  set: {key: holding, value: !!bool "maybe"}
