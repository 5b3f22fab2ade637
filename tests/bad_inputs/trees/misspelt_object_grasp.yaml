tree: misspelt_object_grasp
root:
  sequence:
    - detect: {object: peg}
    - grasp: {object: pge, force: 40.0}
