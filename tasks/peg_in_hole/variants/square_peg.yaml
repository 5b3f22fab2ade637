# yaml-language-server: $schema=../../../schemas/variant.schema.json
# The task's own 20 mm square peg, stated as a variant so that `crux diff` compares the two
# shapes side by side.
variant: square_peg
description: 20 mm square aluminium peg into the square hole, 0.1 mm clearance per side.
task:
  scene:
    config: {peg_shape: square}
  objects:
    peg: {mesh: ../meshes/peg.stl, yaw_symmetry_deg: 90}
    hole: {mesh: ../meshes/hole.stl, yaw_symmetry_deg: 90}
