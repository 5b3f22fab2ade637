variant: abs_include
substitute:
  "**/pregrasp":
    subtree: {file: /etc/passwd}
