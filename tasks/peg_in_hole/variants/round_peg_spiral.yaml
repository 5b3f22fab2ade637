# yaml-language-server: $schema=../../../schemas/variant.schema.json
# The round peg for a cell with no tuned planned insert for it yet: the guarded planned
# insert is swapped for a spiral search from the insert pose (the tree's own fallback stays).
variant: round_peg_spiral
description: Round peg, planned insert replaced by a spiral search (skill swap by path).
task:
  scene:
    config: {peg_shape: round, hole_segments: 24}
  objects:
    peg: {mesh: ../meshes/peg_round.stl, yaw_symmetry_deg: 15}
    hole: {prompt: blue round hole block, mesh: ../meshes/hole_round.stl, yaw_symmetry_deg: 90}
substitute:
  "**/seat/guarded":
    spiral_search:
      target: ${params.target}
      held: ${params.held}
      waypoint: ${params.insert}
      force: ${task.spiral.force}
      pitch: ${task.spiral.pitch}
      max_radius: ${task.spiral.max_radius}
      speed: ${task.spiral.speed}
