# yaml-language-server: $schema=../../../schemas/variant.schema.json
# A 20 mm round peg into a round hole (a ring of 24 boxes tangent to the bore, 0.1 mm
# clearance). Meshes from the scene: `make_scene("peg_in_hole", peg_shape="round")
# .object_mesh("peg" | "hole").export(...)`. The peg looks alike at any turn (15 degrees keeps
# the estimator's yaw search short); the hole block only every 90: its floor plate is square.
variant: round_peg
description: 20 mm round aluminium peg into a round hole, 0.1 mm clearance.
task:
  scene:
    config: {peg_shape: round, hole_segments: 24}
  objects:
    peg:
      mesh: ../meshes/peg_round.stl
      yaw_symmetry_deg: 15
    hole:
      prompt: blue round hole block
      mesh: ../meshes/hole_round.stl
      yaw_symmetry_deg: 90  # the ring is 15 degree symmetric, its square floor plate 90
