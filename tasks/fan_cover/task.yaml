# Press a cyan fan cover over the two studs of the fixed purple base until its two hooks snap.
task: fan_cover
description: Pick the cyan fan cover by its hub, align its holes over the base's studs and press until the hooks snap (MP & PE).
robot:
  description: ../../sim/assets/fr3.xml
  tcp_site: tcp
scene:  # sim runner only; skills never read it
  name: fan_cover
  config: {}
  fixture: false
objects:
  cover:
    prompt: cyan plastic fan cover
    mesh: meshes/cover.stl
    colour: cyan
    search: {centre: [0.47, -0.13, 0.0], radius: 0.08}
    yaw_symmetry_deg: 180
  base:
    prompt: purple fan base
    mesh: meshes/base.stl
    colour: purple
    search: {centre: [0.5, 0.08, 0.0], radius: 0.04}
    yaw_symmetry_deg: 180
perception:
  adapter: classical
  noise: {distribution: gaussian, trans_mm: 0.0, rot_deg: 0.0, bias_mm: 0.0, bias_deg: 0.0}
demonstration:  # `crux demo record fan_cover` writes demo/ (waypoints.yaml among it)
  dir: demo
  pick_object: cover
  target_object: base
critical_segment:
  safe_sphere: {centre: [0.0, 0.0, 0.03], radius: 0.02}  # base frame: 20 mm base, 8 mm studs
  success_epsilon: 0.0005
  seat_travel: 0.002  # down since contact: stud tops to the hook ramps (2 mm) or the snap (6 mm)
  force_threshold: 3.0
  max_force: 60.0  # the hooks snap at ~16 N
  insert_force: 20.0  # 30 N slid the cover up the hub in the fingers
  max_steps: 150  # 10 s at 15 Hz: the learned insert's timeout, collection's truncation
  action_bounds: {translation: 0.002, rotation: 0.02}
  velocity: 0.01
  press_speed: null  # the controller's damping (the peg's task damps its drop into the hole)
spiral: {force: 5.0, pitch: 0.0004, max_radius: 0.003, speed: 0.003}  # 0.3 mm stud clearance
push_down:
  force: 20.0  # above the ~16 N the hooks need
  duration: 1.0
  # Both presses start above the seat: the push-down where the Q check fired, up to ~5 mm
  # above it, the repress (press_again) where the seat probe lifted, ~4 mm. At the
  # controller's damping the cover hit the base at up to 149 N (the envelope's 150 N); damped
  # to 2 cm/s, as the shelf's (bench/RESULTS.md, "Gentler presses")
  speed: 0.02
