tree: zero_width_name
root:
  release: {name: "release​"}
