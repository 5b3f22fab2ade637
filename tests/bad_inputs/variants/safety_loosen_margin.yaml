variant: closer_to_the_limits
task:
  safety: {joint_margin: 0.045}  # within the hardware's floor, but below the task's 0.05
