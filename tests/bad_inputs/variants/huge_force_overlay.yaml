variant: absurd
task:
  push_down: {force: 1.0e+9}
