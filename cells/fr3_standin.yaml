# yaml-language-server: $schema=../schemas/cell.schema.json
# The FR3 backend's own code (the 1 kHz loop, the torque law, libfranka's rate limit and
# collision thresholds) with the task's simulated scene standing in for the robot (fr3/standin.py).
# crux eval TREE --task T --cell cells/fr3_standin.yaml: the tree through the hardware backend.
cell: fr3_standin
description: the FR3 backend with the task's MuJoCo scene as the plant, in lock-step
backend: fr3_standin
robot:
  collision:
    lower_torque: [20.0, 20.0, 18.0, 18.0, 10.0, 10.0, 10.0]
    upper_torque: [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]
    lower_force: [20.0, 20.0, 20.0, 15.0, 15.0, 15.0]
    upper_force: [100.0, 100.0, 100.0, 20.0, 20.0, 20.0]
  torque_rate: 1000.0
