variant: ansi_pattern
substitute:
  "\e[31m**/grasp": succeed
