tree: switch_default_missing
root:
  switch:
    variable: part
    cases: [brick, peg, fan]
    children:
      - release: {}
      - retreat: {height: 0.05}
      - release: {}
