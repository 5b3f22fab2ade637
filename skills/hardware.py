"""The Franka Research 3's published limits, and the safety envelope's bounds derived from them.

This is the one place the hardware's numbers live: `skills.safety.SafetyLimits` takes every
bound of every field from here, so no task spec or variant can switch a check off or set it
beyond what the arm itself can do (docs/safety.md, "Hardware bounds").

Sources (Franka Robotics):
- "Control interface specification and robot limits", section "Limits for Franka Research 3"
  (https://frankarobotics.github.io/docs/robot_specifications.html, formerly
  frankaemika.github.io/docs/control_parameters.html): joint position, velocity, acceleration
  and torque limits; Cartesian translational and rotational velocity and acceleration limits.
- The FR3 datasheet: 855 mm maximum reach.
- libfranka `franka::Robot::setCartesianImpedance`: the arm's own Cartesian impedance takes
  10-3000 N/m and 1-300 Nm/rad.
`sim/assets/fr3.xml` carries the same joint ranges and torque limits
(tests/skills/test_safety_hardware.py checks that they agree, and re-derives the force and torque
bounds from the model).
"""

from __future__ import annotations

import math

# -- published -------------------------------------------------------------------------------
Q_MIN = (-2.7437, -1.7837, -2.9007, -3.0421, -2.8065, 0.5445, -3.0159)  # rad
Q_MAX = (2.7437, 1.7837, 2.9007, -0.1518, 2.8065, 4.5169, 3.0159)  # rad
DDQ_MAX = (10.0,) * 7  # rad/s^2
TAU_MAX = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)  # Nm
CARTESIAN_SPEED = 3.0  # m/s, translation
CARTESIAN_ACCEL = 9.0  # m/s^2, translation
CARTESIAN_ANGULAR_SPEED = 2.5  # rad/s
REACH = 0.855  # m, measured from the shoulder (joint 2's axis)
SHOULDER_HEIGHT = 0.333  # m, joint 2's axis above the base (the FR3's first DH offset)
IMPEDANCE_ROTATIONAL = 300.0  # Nm/rad, the top of libfranka's Cartesian impedance range

# -- the envelope's check period ------------------------------------------------------------------
CHECK_PERIOD = 1.0 / 15.0  # s: the envelope sees the state once per control period (15 Hz)


def _round_up(value: float, step: float) -> float:
    return math.ceil(value / step - 1e-9) * step


# -- derived bounds of the envelope (SafetyLimits) ------------------------------------------------
# Force: the largest force the FR3's joint torques (TAU_MAX through the TCP Jacobian) can exert
# at the TCP in the home pose is 262 N, in its strongest direction: a limit above it checks
# nothing, the joints saturate first.
MAX_FORCE = 260.0  # N
# Torque: a moment at the TCP loads each wrist joint (12 Nm) with its projection on the joint's
# axis; with three near-orthogonal wrist axes the most the wrist holds is 12 sqrt(3) = 20.8 Nm
# (20.7 Nm in the home pose).
MAX_TORQUE = 20.0  # Nm
MAX_SPEED = CARTESIAN_SPEED
MAX_ANGULAR_SPEED = CARTESIAN_ANGULAR_SPEED
MAX_ACCEL = CARTESIAN_ACCEL
# Joint margin: between two checks a joint at rest can gain DDQ_MAX * T and cover
# DDQ_MAX * T^2 / 2, and braking from there takes as much again: a smaller margin cannot be
# kept (10 rad/s^2 * (1/15 s)^2 = 0.0444 rad, rounded up).
MIN_JOINT_MARGIN = _round_up(max(DDQ_MAX) * CHECK_PERIOD**2, 0.001)  # rad
MAX_JOINT_MARGIN = 0.5  # rad: a wider margin leaves joint 4 (2.89 rad of range) unusable
# Workspace: the box around the reach sphere (centred on the shoulder); nothing outside it
# can be reached, so a wider box checks nothing.
WORKSPACE_MIN = (-REACH, -REACH, round(SHOULDER_HEIGHT - REACH, 3))  # m, base frame
WORKSPACE_MAX = (REACH, REACH, round(SHOULDER_HEIGHT + REACH, 3))  # m, base frame
# Stiffness: rotation at libfranka's top of range. Translation: the FR3 publishes no bound
# for a torque-mode law like the cell's (libfranka's own impedance stops at 3000 N/m); the
# cell's law is validated to 5000 N/m, which the peg's spiral search uses in x and y. A driver
# for the real arm through libfranka's impedance must clamp to 3000 N/m.
MAX_STIFFNESS = (5000.0, IMPEDANCE_ROTATIONAL)  # N/m, Nm/rad
# Watchdog: the FR3 stops itself when its 1 kHz command stream stalls, which a commander at
# 15 Hz above a controller that keeps the last set-point never triggers; the envelope's own
# bound: a hung commander is caught within 1 s (15 periods, the shipped tasks' value).
MAX_WATCHDOG_PERIODS = 15

# -- what libfranka enforces below the envelope, that a cell file may only tighten -------------
# (crux/cell_file.py: collision thresholds are bounded by TAU_MAX per joint and by MAX_FORCE and
# MAX_TORQUE at the TCP, above which a threshold checks nothing)
TORQUE_RATE_MAX = 1000.0  # Nm/s per joint: libfranka's kMaxTorqueRate (franka::limitRate)
PAYLOAD_MAX = 3.0  # kg: the FR3 datasheet's payload
TCP_OFFSET = 0.1034  # m: the Franka Hand's TCP along the flange's z axis (sim/assets/fr3.xml)
