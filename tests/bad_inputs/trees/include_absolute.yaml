tree: include_absolute
root:
  subtree: {file: /etc/passwd}
