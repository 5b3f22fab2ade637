tree: bare_key
root:
  sequence:
    - script_condition: {code: "attempts < 3"}
    - release: {}
