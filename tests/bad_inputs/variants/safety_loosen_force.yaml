variant: stronger_press
task:
  safety:
    max_force: 100.0  # the peg task allows 60 N: a variant may only tighten
