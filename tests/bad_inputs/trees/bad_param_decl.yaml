tree: bad_decl
params:
  height: 0.05
root:
  retreat: {height: "${params.height}"}
