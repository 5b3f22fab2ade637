tree: evil
root:
  log: {message: !!python/object/apply:os.system ["touch /tmp/crux_pwned"]}
