"""MuJoCo backend of the Robot protocol: robot model, scenes, sensors, ground truth."""
