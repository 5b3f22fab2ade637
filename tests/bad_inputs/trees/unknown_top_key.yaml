tree: extra
roots:
  release: {}
