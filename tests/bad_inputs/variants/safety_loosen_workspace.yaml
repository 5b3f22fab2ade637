variant: wider_box
task:
  safety:
    workspace: {min: [0.2, -0.45, -0.01], max: [0.8, 0.45, 0.9]}  # z max 0.9 > the task's 0.7
