tree: include_dotdot
root:
  sequence:
    - subtree: {file: ../../../../../../../../../../etc/passwd}
