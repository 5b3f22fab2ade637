# yaml-language-server: $schema=../schemas/cell.schema.json
# A template for a real cell: the FR3 with the paper's sensors (docs/hardware.md). Copy it,
# set the host and serials, calibrate the camera (crux calibrate hand-eye --cell FILE), then
# check every device once: crux robot check --cell FILE.
cell: fr3_example
description: Franka Research 3, BOTA-DENS-IND2-B4 wrist F/T sensor, RealSense D405 wrist camera
backend: fr3
robot:
  # The FCI address of the arm (Franka's default is 172.16.0.2). 127.0.0.2 is a placeholder
  # that nothing answers: `crux robot check` says so until you set yours.
  host: 127.0.0.2
  realtime: enforce          # a PREEMPT_RT kernel; libfranka refuses to run without one
  collision:                 # Nm per joint, then N, N, N, Nm, Nm, Nm at the TCP
    lower_torque: [20.0, 20.0, 18.0, 18.0, 10.0, 10.0, 10.0]
    upper_torque: [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]
    lower_force: [20.0, 20.0, 20.0, 15.0, 15.0, 15.0]
    upper_force: [100.0, 100.0, 100.0, 20.0, 20.0, 20.0]
  torque_rate: 1000.0        # Nm/s per joint (libfranka's limit; lower is gentler)
  tcp:                       # the Franka Hand's TCP: the only one the backend's model has
    position: [0.0, 0.0, 0.1034]
    quaternion: [1.0, 0.0, 0.0, 0.0]
  payload:                   # the F/T sensor and the camera mount, beyond the hand
    mass: 0.35
    com: [0.0, 0.0, 0.03]
ft_sensor:
  kind: bota
  serial: BFT-DENS-IND2-B4-0000   # on the sensor's label
  port: /dev/ttyUSB0              # its USB serial device; or its IPv4 address (Ethernet)
camera:
  kind: realsense_d405
  serial: "000000000000"          # rs-enumerate-devices lists it
  hand_eye:                       # the camera's optical frame in the flange frame (calibrate)
    position: [0.05, 0.0, 0.04]
    quaternion: [0.0, 0.7071068, -0.7071068, 0.0]
# Where the operator's reset puts each of the task's objects, in the base frame (the object's
# frame is its mesh's): crux collect --cell and crux demo record --cell read it, a robot having
# no ground truth (docs/hardware.md, "Collecting and evaluating on hardware"). Measure yours.
# fixture:
#   brick: {position: [0.47, -0.13, 0.0], quaternion: [1.0, 0.0, 0.0, 0.0]}
#   base_brick: {position: [0.5, 0.08, 0.0032], quaternion: [1.0, 0.0, 0.0, 0.0]}
