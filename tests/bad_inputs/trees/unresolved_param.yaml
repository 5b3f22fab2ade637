tree: unresolved
root:
  retreat: {height: "${params.lift}"}
