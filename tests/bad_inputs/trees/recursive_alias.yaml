tree: recursive
root: &r {sequence: {children: [*r]}}
