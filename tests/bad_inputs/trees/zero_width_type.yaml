tree: zero_width
root:
  sequence:
    - release​: {}
