# Stack a red 2x4 LEGO brick onto the blue brick fixed on the green base plate.
task: lego_stack
description: Pick the red 2x4 brick, carry it over the blue brick and press it on (MP & PE).
robot:
  description: ../../sim/assets/fr3.xml  # MJCF of the arm, for IK reachability checks
  tcp_site: tcp
scene:  # sim runner only; skills never read it
  name: lego_stack
  config: {}
  fixture: false
objects:
  brick:
    prompt: red lego brick
    mesh: meshes/brick.stl
    colour: red
    search: {centre: [0.47, -0.13, 0.0], radius: 0.08}
    yaw_symmetry_deg: 180
  base_brick:
    prompt: blue lego brick
    mesh: meshes/base_brick.stl
    colour: blue
    search: {centre: [0.5, 0.08, 0.0032], radius: 0.03}
    yaw_symmetry_deg: 180
perception:
  adapter: classical
  noise: {distribution: gaussian, trans_mm: 0.0, rot_deg: 0.0, bias_mm: 0.0, bias_deg: 0.0}
demonstration:  # `crux demo record lego_stack` writes demo/ (waypoints.yaml among it)
  dir: demo
  pick_object: brick
  target_object: base_brick
critical_segment:
  safe_sphere: {centre: [0.0, 0.0, 0.0146], radius: 0.02}  # target frame, m
  success_epsilon: 0.0005
  seat_travel: 0.001  # clicks: 1.7 mm studs; resting on the stud tops moves 0 after contact
  force_threshold: 3.0
  max_force: 60.0  # the demonstration peaked at 50 N when the brick snapped on
  insert_force: 10.0  # 15 N let the brick slip up 1-2 mm in the fingers (reads as travel)
  max_steps: 150  # 10 s at 15 Hz: the learned insert's timeout, collection's truncation
  action_bounds: {translation: 0.002, rotation: 0.02}
  velocity: 0.01
  press_speed: null  # the controller's damping (the peg's task damps its drop into the hole)
spiral: {force: 8.0, pitch: 0.0005, max_radius: 0.003, speed: 0.005}  # studs have lead-in domes
push_down:
  force: 15.0  # the demonstration's press force (demo/summary.json: press_force); 25 N made
  # the brick slip in the fingers (the press never held 80 % for 1 s); a brick left on the
  # stud tops is caught by the learned tree's `seated` check instead
  duration: 1.0
  # the repress (press_again) starts where the seat probe lifted, ~5 mm above the brick: at the
  # controller's damping the fingers fell onto it at up to 104 N; damped to 2 cm/s
  speed: 0.02
safety:  # the envelope under every skill (skills/safety.py, docs/safety.md)
  # 100 seeds of lego_stack_mppe (oracle, 0 noise): |F| <= 27 N in 96, but the snap's
  # one-period transient read 81-147 N in 4 (all seated): 200 N lets them through
  max_force: 200.0
  max_torque: 10.0  # peak 0.57 Nm
  workspace: {min: [0.2, -0.45, -0.01], max: [0.8, 0.45, 0.7]}  # TCP 0.31-0.52, -0.16-0.08, 0.012-0.49
  joint_margin: 0.05  # closest approach to a joint limit: 0.41 rad
  max_speed: 0.5  # peak 0.20 m/s
  max_angular_speed: 2.0  # peak 1.03 rad/s
  max_accel: 3.0  # peak 0.54 m/s^2 (per period)
  watchdog_periods: 15  # the tree's longest gap between commands: 2 periods
