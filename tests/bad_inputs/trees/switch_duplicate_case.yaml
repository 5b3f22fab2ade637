tree: switch_twice
root:
  switch:
    variable: part
    cases: [1, 2, 1.0]
    children: [release: {}, release: {}, release: {}, retreat: {height: 0.05}]
