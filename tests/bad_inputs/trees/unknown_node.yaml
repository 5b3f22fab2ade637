tree: typo
root:
  sequence:
    children:
      - relase: {name: open}
