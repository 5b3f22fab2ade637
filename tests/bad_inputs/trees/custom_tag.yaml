tree: env_tag
root:
  retreat: {height: !env CRUX_HEIGHT}
