tree: misspelt_object_detect
root:
  detect: {object: hoel}
