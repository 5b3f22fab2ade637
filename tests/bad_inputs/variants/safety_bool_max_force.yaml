variant: yes_force
task:
  safety:
    max_force: yes
