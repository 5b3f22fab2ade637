tree: tag_str_force
root:
  grasp: {object: peg, force: !!str 20}
