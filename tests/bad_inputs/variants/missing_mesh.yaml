variant: no_mesh
task:
  objects:
    peg: {mesh: ../meshes/peg_hexagonal.stl}
