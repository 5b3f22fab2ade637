variant: broken
task:
  objects: {peg: {mesh: ../meshes/peg_round.stl}
