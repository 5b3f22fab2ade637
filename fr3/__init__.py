"""The Franka Research 3 behind the `skills.robot.Robot` protocol (issue 25).

`FR3Robot` (fr3/robot.py) runs the 1 kHz torque loop of control/impedance.py over a connection
shaped like pylibfranka's (fr3/connection.py): the real arm through pylibfranka, or the
stand-in plant (fr3/standin.py), the simulated Lego cell standing in for the robot.
"""
