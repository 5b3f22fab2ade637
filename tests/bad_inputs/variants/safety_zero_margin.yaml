variant: no_margin
task:
  safety:
    joint_margin: 0
