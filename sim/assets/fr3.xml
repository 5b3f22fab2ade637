<!--
Franka FR3 arm and Franka-hand-like gripper from primitives (capsules, boxes).

Kinematics: modified DH of the Panda/FR3 (a, d, alpha from franka_description); each body
frame is that joint's DH frame, so body i sits at (a, -sin(alpha) d, cos(alpha) d) with a
rotation of alpha about x. Flange 0.107 m after joint 7, hand rotated -pi/4 about the
flange z axis, TCP 0.1034 m from the flange. Joint position and torque limits and link
masses from franka_description; joint velocity limits are not enforced (large default-gain
moves peak at ~1.5 rad/s on joints 1-4 and ~3.9 rad/s on joint 7, under the 2.62 / 5.26
limits). Centres of mass and inertia tensors are rough estimates from the link shapes (not
Gaz et al.'s identified values); joint damping 1 / 0.5 Nms/rad, armature 0.1 / 0.05, no
joint friction. Kept in its own file so that
pinocchio.buildModelFromMJCF loads exactly the robot the simulator runs.

Collision classes: robot geoms have contype 2, conaffinity 1, so the robot never collides
with itself but does with everything of contype 1 (table, objects). Finger pads: box,
condim 4, friction 1.1, solref 0.003, priority 1.
-->
<mujoco model="fr3">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="fr3">
      <joint axis="0 0 1" damping="1.0" armature="0.1" frictionloss="0"/>
      <geom type="capsule" contype="2" conaffinity="1" group="2" rgba="0.93 0.93 0.95 1"
            condim="3" friction="0.6 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <default class="wrist">
        <joint damping="0.5" armature="0.05"/>
      </default>
      <default class="finger">
        <joint type="slide" axis="0 1 0" range="0 0.04" damping="2" armature="0.1"/>
        <geom type="box" rgba="0.2 0.2 0.2 1"/>
      </default>
      <default class="pad">
        <geom type="box" condim="4" friction="1.1 0.005 0.0001" solref="0.003 1"
              solimp="0.95 0.99 0.001" priority="1" rgba="0.1 0.1 0.1 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="link0" childclass="fr3">
      <inertial pos="-0.041 0 0.05" mass="2.3966" diaginertia="0.0095 0.0118 0.0111"/>
      <geom type="cylinder" size="0.09 0.07" pos="-0.03 0 0.07" rgba="0.25 0.25 0.27 1"/>
      <body name="link1" pos="0 0 0.333">
        <inertial pos="0 0 -0.095" mass="2.9275" diaginertia="0.0265 0.0265 0.0053"/>
        <joint name="fr3_joint1" range="-2.7437 2.7437" actuatorfrcrange="-87 87"/>
        <geom size="0.06" fromto="0 0 -0.19 0 0 0"/>
        <body name="link2" quat="0.7071067811865476 -0.7071067811865476 0 0">
          <inertial pos="0 -0.06 0" mass="2.9355" diaginertia="0.0150 0.0053 0.0150"/>
          <joint name="fr3_joint2" range="-1.7837 1.7837" actuatorfrcrange="-87 87"/>
          <geom size="0.06" fromto="0 0 -0.06 0 0 0.06"/>
          <geom size="0.06" fromto="0 0 0 0 -0.19 0"/>
          <body name="link3" pos="0 -0.316 0" quat="0.7071067811865476 0.7071067811865476 0 0">
            <inertial pos="0.035 0 -0.05" mass="2.2449" diaginertia="0.0118 0.0130 0.0080"/>
            <joint name="fr3_joint3" range="-2.9007 2.9007" actuatorfrcrange="-87 87"/>
            <geom size="0.055" fromto="0 0 -0.12 0 0 0"/>
            <geom size="0.055" fromto="0 0 0 0.0825 0 0"/>
            <body name="link4" pos="0.0825 0 0" quat="0.7071067811865476 0.7071067811865476 0 0">
              <inertial pos="-0.035 0.05 0" mass="2.6156" diaginertia="0.0140 0.0100 0.0150"/>
              <joint name="fr3_joint4" range="-3.0421 -0.1518" actuatorfrcrange="-87 87"/>
              <geom size="0.055" fromto="0 0 -0.05 0 0 0.05"/>
              <geom size="0.055" fromto="0 0 0 -0.0825 0.11 0"/>
              <body name="link5" pos="-0.0825 0.384 0" quat="0.7071067811865476 -0.7071067811865476 0 0">
                <inertial pos="0 0.03 -0.15" mass="2.3271" diaginertia="0.0300 0.0280 0.0050"/>
                <joint name="fr3_joint5" class="wrist" range="-2.8065 2.8065" actuatorfrcrange="-12 12"/>
                <geom size="0.05" fromto="0 0 -0.27 0 0 -0.03"/>
                <geom size="0.04" fromto="0 0.07 -0.2 0 0.07 -0.08"/>
                <body name="link6" quat="0.7071067811865476 0.7071067811865476 0 0">
                  <inertial pos="0.045 0 0" mass="1.8170" diaginertia="0.0030 0.0055 0.0055"/>
                  <joint name="fr3_joint6" class="wrist" range="0.5445 4.5169" actuatorfrcrange="-12 12"/>
                  <geom size="0.05" fromto="0 0 -0.04 0 0 0.02"/>
                  <geom size="0.045" fromto="0 0 0 0.088 0 0"/>
                  <body name="link7" pos="0.088 0 0" quat="0.7071067811865476 0.7071067811865476 0 0">
                    <inertial pos="0 0 0.06" mass="0.6271" diaginertia="0.0012 0.0012 0.0007"/>
                    <joint name="fr3_joint7" class="wrist" range="-3.0159 3.0159" actuatorfrcrange="-12 12"/>
                    <geom size="0.045" fromto="0 0 -0.03 0 0 0.085"/>
                    <site name="flange" pos="0 0 0.107" size="0.005" group="4"/>
                    <body name="hand" pos="0 0 0.107" quat="0.9238795325112867 0 0 -0.3826834323650898">
                      <inertial pos="0 0 0.03" mass="0.73" diaginertia="0.0025 0.0003 0.0025"/>
                      <site name="ft_sensor" size="0.005" group="4"/>
                      <site name="tcp" pos="0 0 0.1034" size="0.005" group="4"/>
                      <geom type="cylinder" size="0.035 0.005" pos="0 0 0.005"/>
                      <geom type="box" size="0.022 0.1 0.025" pos="0 0 0.034"/>
                      <body name="left_finger" pos="0 0 0.0584">
                        <inertial pos="0 0.012 0.025" mass="0.015" diaginertia="5e-6 5e-6 2e-6"/>
                        <joint name="fr3_finger_joint1" class="finger"/>
                        <geom class="finger" size="0.009 0.006 0.0175" pos="0 0.015 0.0175"/>
                        <geom class="pad" name="left_pad" size="0.009 0.0045 0.0095" pos="0 0.0045 0.045"/>
                      </body>
                      <body name="right_finger" pos="0 0 0.0584">
                        <inertial pos="0 -0.012 0.025" mass="0.015" diaginertia="5e-6 5e-6 2e-6"/>
                        <joint name="fr3_finger_joint2" class="finger" axis="0 -1 0"/>
                        <geom class="finger" size="0.009 0.006 0.0175" pos="0 -0.015 0.0175"/>
                        <geom class="pad" name="right_pad" size="0.009 0.0045 0.0095" pos="0 -0.0045 0.045"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <fixed name="fr3_gripper_width">
      <joint joint="fr3_finger_joint1" coef="1"/>
      <joint joint="fr3_finger_joint2" coef="1"/>
    </fixed>
  </tendon>

  <equality>
    <joint joint1="fr3_finger_joint1" joint2="fr3_finger_joint2" polycoef="0 1 0 0 0"
           solref="0.002 1" solimp="0.95 0.99 0.001"/>
  </equality>

  <actuator>
    <motor name="fr3_torque1" joint="fr3_joint1" ctrlrange="-87 87"/>
    <motor name="fr3_torque2" joint="fr3_joint2" ctrlrange="-87 87"/>
    <motor name="fr3_torque3" joint="fr3_joint3" ctrlrange="-87 87"/>
    <motor name="fr3_torque4" joint="fr3_joint4" ctrlrange="-87 87"/>
    <motor name="fr3_torque5" joint="fr3_joint5" ctrlrange="-12 12"/>
    <motor name="fr3_torque6" joint="fr3_joint6" ctrlrange="-12 12"/>
    <motor name="fr3_torque7" joint="fr3_joint7" ctrlrange="-12 12"/>
    <!-- The gripper: one servo on the width (tendon = sum of both finger slides), the fingers
         coupled by an equality like the Franka hand's single motor and rack. The target width
         is first-order filtered (tau 0.1 s) so the fingers move smoothly; the force on each
         finger is kp * (target - width) - kv * d(width)/dt, clamped to the commanded grasp
         force, which SimRobot.gripper writes into actuator_forcerange. -->
    <general name="fr3_gripper" tendon="fr3_gripper_width" dyntype="filterexact" dynprm="0.1"
             gainprm="5000" biastype="affine" biasprm="0 -5000 -30" ctrlrange="0 0.08"
             actrange="0 0.08" forcerange="-70 70"/>
  </actuator>

  <sensor>
    <force name="ft_force" site="ft_sensor"/>
    <torque name="ft_torque" site="ft_sensor"/>
  </sensor>
</mujoco>
