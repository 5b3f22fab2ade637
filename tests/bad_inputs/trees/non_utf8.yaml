tree: latin1
description: "café"
root:
  release: {}
