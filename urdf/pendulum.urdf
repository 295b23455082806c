<?xml version="1.0"?>
<!--
  1-DoF pendulum (hand-written reference model with a known closed form).

  joint1: revolute about +y at the base origin.
  link1:  bob of mass m = 2.0 kg, centre of mass at (0, 0, -l), l = 0.5 m,
          i.e. hanging straight down along -z at q = 0.  Treated as a small
          bob (not a rod) with isotropic inertia about its CoM
          Ixx = Iyy = Izz = I = 0.01 kg m^2.
  Gravity (pinocchio default): g0 = (0, 0, -9.81) m/s^2.

  Kinematics: CoM = R_y(q) (0, 0, -l) = (-l sin q, 0, -l cos q), so a positive
  rotation about +y swings the bob toward -x (and up).
  Potential:  V(q) = m 9.81 z = -m 9.81 l cos q.

  Equation of motion  tau = M qdd + g(q)  (no Coriolis term for 1 DoF):
    M    = I_yy + m l^2          = 0.01 + 2.0 * 0.25 = 0.51 kg m^2
    g(q) = dV/dq = m 9.81 l sin q = 9.81 sin q N m
  (g(q) is the torque needed to hold the bob at q; it is positive for q > 0.)
-->
<robot name="pendulum">

  <link name="base_link"/>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-3.0" upper="3.0" effort="50.0" velocity="5.0"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.0 0.0 -0.5" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.01" ixy="0.0" ixz="0.0" iyy="0.01" iyz="0.0" izz="0.01"/>
    </inertial>
  </link>

</robot>
