tree: include_self
root:
  sequence:
    children:
      - release: {}
      - subtree: {file: include_self.yaml}
