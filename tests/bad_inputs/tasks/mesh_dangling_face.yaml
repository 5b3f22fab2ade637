# An OBJ face that names a vertex the file does not have.
# Insert a 20 mm square aluminium peg into a square hole with 0.1 mm clearance per side.
task: peg_in_hole
description: Pick the orange square peg and insert it into the blue hole block (MP & PE).
robot:
  description: ../../../sim/assets/fr3.xml
  tcp_site: tcp
scene:
  name: peg_in_hole
  config: {}
  fixture: false
objects:
  peg:
    # The lit top face renders yellow (H 23) and the table is H 17 / S 94: "orange" (H 8-19,
    # S >= 90) caught only the peg's shaded side. An explicit HSV box takes both faces.
    prompt: hsv(8-30, 150-255, 60-255)
    mesh: meshes/dangling_face.obj
    colour: orange
    search: {centre: [0.47, -0.13, 0.0], radius: 0.08}
    yaw_symmetry_deg: 90
  hole:
    prompt: blue hole block
    mesh: meshes/hole.stl
    colour: blue
    search: {centre: [0.5, 0.08, 0.0], radius: 0.04}
    yaw_symmetry_deg: 90
perception:
  adapter: classical
  noise: {distribution: gaussian, trans_mm: 0.0, rot_deg: 0.0, bias_mm: 0.0, bias_deg: 0.0}
demonstration:
  dir: demo
  pick_object: peg
  target_object: hole
critical_segment:
  safe_sphere: {centre: [0.0, 0.0, 0.034], radius: 0.02}
  success_epsilon: 0.001
  seat_travel: null  # slides in without touching: the estimated goal height decides
  force_threshold: 3.0
  max_force: 40.0
  insert_force: 10.0
  max_steps: 60
  action_bounds: {translation: 0.002, rotation: 0.02}
  velocity: 0.01
spiral: {force: 3.0, pitch: 0.00015, max_radius: 0.0015, speed: 0.002}  # 0.1 mm clearance, no chamfer
push_down:
  force: 10.0
  duration: 1.0
