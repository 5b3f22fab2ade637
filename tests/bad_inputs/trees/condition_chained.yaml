tree: chained
root:
  precondition:
    when: "0 < {force} < 20"
    child: {release: {}}
