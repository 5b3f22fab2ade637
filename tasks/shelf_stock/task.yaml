# Stock a yellow salt box into the 43 mm gap between two free boxes on a green shelf.
task: shelf_stock
description: Pick the yellow salt box, lower it into the gap between the two boxes on the shelf and push it down (MP & PE).
robot:
  description: ../../sim/assets/fr3.xml
  tcp_site: tcp
scene:  # sim runner only; skills never read it
  name: shelf_stock
  config: {}
  fixture: false
objects:
  salt_box:
    prompt: yellow cardboard salt box
    mesh: meshes/salt_box.stl
    colour: yellow
    search: {centre: [0.47, -0.13, 0.0], radius: 0.08}
    yaw_symmetry_deg: 180
  shelf:
    prompt: green shelf
    mesh: meshes/shelf.stl
    colour: green
    search: {centre: [0.5, 0.08, 0.0], radius: 0.06}
    yaw_symmetry_deg: 180
perception:
  adapter: classical
  noise: {distribution: gaussian, trans_mm: 0.0, rot_deg: 0.0, bias_mm: 0.0, bias_deg: 0.0}
demonstration:  # `crux demo record shelf_stock` writes demo/ (waypoints.yaml among it)
  dir: demo
  pick_object: salt_box
  target_object: shelf
critical_segment:
  safe_sphere: {centre: [0.0, 0.0, 0.04], radius: 0.03}  # shelf frame: the gap, 30 mm deep
  success_epsilon: 0.002
  seat_travel: null  # slides down the gap: the estimated board height decides
  force_threshold: 3.0
  max_force: 40.0
  insert_force: 10.0
  max_steps: 150  # 10 s at 15 Hz: the learned insert's timeout, collection's truncation
  action_bounds: {translation: 0.002, rotation: 0.02}
  velocity: 0.015
  press_speed: null  # the controller's damping (the peg's task damps its drop into the hole)
spiral: {force: 5.0, pitch: 0.001, max_radius: 0.005, speed: 0.005}  # 1.5 mm clearance per side
push_down:
  force: 10.0
  duration: 1.0
  # The Q check fires with the box up to ~23 mm above the board: at the controller's damping it
  # dropped the rest and hit at up to 146 N (the envelope's 150 N); at 2 cm/s none of 200 trials
  # over 100 N (27 before), the same successes, +0.6 s (bench/RESULTS.md, "The peg's yaw search,
  # the Lego on today's trees, the shelf's visual recipe").
  speed: 0.02
