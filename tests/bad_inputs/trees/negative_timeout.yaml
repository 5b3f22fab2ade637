tree: negative_timeout
root:
  timeout:
    seconds: -1
    child: {release: {}}
