# yaml-language-server: $schema=../schemas/cell.schema.json
# The FR3 backend against the franka-sim protocol server on this machine (`make franka-sim`
# serves it on 127.0.0.1): libfranka's network protocol, the arm and the hand, no sensors.
cell: franka_sim
description: the franka-sim protocol server on loopback (the Franka network protocol over MuJoCo)
backend: fr3
robot:
  host: 127.0.0.1
  arm: franka_sim            # the protocol server: nothing answering means `make franka-sim`
  realtime: ignore           # the server runs on a kernel without real-time scheduling
