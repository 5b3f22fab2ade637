<?xml version="1.0"?>
<urdf name="not a mujoco model"/>
