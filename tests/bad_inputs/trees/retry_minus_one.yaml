tree: endless
root:
  retry:
    attempts: -1
    child: {release: {}}
