variant: stiff
task:
  safety:
    max_stiffness: [.inf, .inf]
