# Insert a 20 mm square aluminium peg into a square hole with 0.1 mm clearance per side.
task: peg_in_hole
description: Pick the orange square peg and insert it into the blue hole block (MP & PE).
robot:
  description: ../../sim/assets/fr3.xml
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
    mesh: meshes/peg.stl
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
  safe_sphere: {centre: [0.0, 0.0, 0.019], radius: 0.02}  # between pre-insert (34 mm) and inserted (0): both inside
  success_epsilon: 0.001
  seat_travel: null  # slides in without touching: the estimated goal height decides
  force_threshold: 3.0
  max_force: 40.0
  insert_force: 10.0
  max_steps: 150  # 10 s at 15 Hz: the learned insert's timeout, collection's truncation
  action_bounds: {translation: 0.002, rotation: 0.02}
  velocity: 0.01
  # A peg that finds the hole drops 25 mm: pressed at 10 N through the controller's damping it
  # hit the bottom at ~7 cm/s and 60-130 N (12 force stops in 200 trials); sinking at <= 1 cm/s
  # (this and push_down.speed), none of 200 stops and the peak is 35 N
  press_speed: 0.01
spiral: {force: 3.0, pitch: 0.00015, max_radius: 0.0015, speed: 0.002}  # 0.1 mm clearance, no chamfer
push_down:
  force: 10.0
  duration: 1.0
  speed: 0.01  # the Q check fires with the peg up to ~3 mm above the bottom: no hammering home
safety:  # the envelope under every skill (skills/safety.py, docs/safety.md)
  # 30 seeds of peg_insert_mppe (oracle, 0 noise): |F| <= 13.8 N; the insert's 40 N contact
  # guard acts first, the envelope is the backstop
  max_force: 60.0
  max_torque: 10.0  # peak 0.23 Nm
  workspace: {min: [0.2, -0.45, -0.01], max: [0.8, 0.45, 0.7]}  # TCP 0.31-0.52, -0.13-0.08, 0.046-0.49
  joint_margin: 0.05  # closest approach to a joint limit: 0.46 rad
  max_speed: 0.5  # peak 0.21 m/s
  max_angular_speed: 2.0  # peak 1.03 rad/s
  max_accel: 3.0  # peak 0.66 m/s^2 (per period)
  watchdog_periods: 15  # the tree's longest gap between commands: 2 periods
