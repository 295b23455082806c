<?xml version="1.0"?>
<!--
  Planar 2R arm moving in the x-z plane (hand-written reference model with a
  known closed form).  Both joints rotate about +y; at q = 0 the arm is
  stretched horizontally along +x.  Gravity (pinocchio default)
  g0 = (0, 0, -9.81) m/s^2 acts in the plane of motion.

  link1: l1 = 1.0 m (joint2 at (1, 0, 0)), CoM at lc1 = 0.5 m along x,
         m1 = 1.0 kg, I1 = diag(0.00390625, 0.125, 0.125) kg m^2 about its CoM.
  link2: CoM at lc2 = 0.25 m along x (its length beyond that is irrelevant),
         m2 = 0.5 kg, I2 = diag(0.001953125, 0.0625, 0.0625) kg m^2.
  Only I1 = I1yy and I2 = I2yy enter the dynamics.

  Sign convention: R_y(q) (1, 0, 0) = (cos q, 0, -sin q), i.e. a positive
  rotation about +y turns +x toward -z (the arm goes DOWN for q > 0).
  With c1 = cos q1, s2 = sin q2, c12 = cos(q1 + q2), ...:
    CoM1 = lc1 (c1, 0, -s1)
    CoM2 = l1 (c1, 0, -s1) + lc2 (c12, 0, -s12)
  The kinetic energy is the same as for the textbook planar 2R arm, so

  tau = M(q) qdd + C(q, qd) qd + g(q) with
    M11 = I1 + I2 + m1 lc1^2 + m2 (l1^2 + lc2^2 + 2 l1 lc2 cos q2)
        = 0.96875 + 0.25 cos q2
    M12 = M21 = I2 + m2 (lc2^2 + l1 lc2 cos q2)
        = 0.09375 + 0.125 cos q2
    M22 = I2 + m2 lc2^2
        = 0.09375
  Coriolis/centrifugal terms, with h = m2 l1 lc2 sin q2 = 0.125 sin q2:
    (C qd)_1 = -h (2 qd1 qd2 + qd2^2)
    (C qd)_2 =  h qd1^2
  Gravity, from V = 9.81 (m1 z1 + m2 z2)
              = -9.81 ((m1 lc1 + m2 l1) sin q1 + m2 lc2 sin(q1 + q2)):
    g1 = dV/dq1 = -9.81 ((m1 lc1 + m2 l1) cos q1 + m2 lc2 cos(q1 + q2))
                = -9.81 cos q1 - 1.22625 cos(q1 + q2)
    g2 = dV/dq2 = -9.81 m2 lc2 cos(q1 + q2)
                = -1.22625 cos(q1 + q2)
  (g is the holding torque; at q = 0 it is negative because gravity turns
  the horizontal arm in the +q direction.)
-->
<robot name="planar_2r">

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
      <origin xyz="0.5 0.0 0.0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.00390625" ixy="0.0" ixz="0.0" iyy="0.125" iyz="0.0" izz="0.125"/>
    </inertial>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-3.0" upper="3.0" effort="20.0" velocity="5.0"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001953125" ixy="0.0" ixz="0.0" iyy="0.0625" iyz="0.0" izz="0.0625"/>
    </inertial>
  </link>

</robot>
