variant: dotdot_include
substitute:
  "**/pregrasp":
    subtree: {file: ../../../../../../../../etc/hostname}
