tree: wrong_type
root:
  retry:
    attempts: three
    child: {release: {}}
