<?xml version="1.0"?>
<!-- A 3-joint arm whose links carry mass properties no rigid body has, as robots of
     example-robot-data do (allegro hands, hyq's feet, pr2): link2's principal moments break
     the triangle inequality (0.01 + 0.01 < 0.05), link3's inertia is not positive
     semi-definite (ixy = 0.012 > ixx = iyy = 0.01: a moment of -0.002). Pinocchio computes
     with both; armdyn refuses them unless allow_nonphysical=True. -->
<robot name="nonphysical">
  <link name="base_link"/>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="5"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.1 0.02 0.2" rpy="0.2 -0.1 0.3"/>
      <mass value="2.0"/>
      <inertia ixx="0.02" ixy="0.001" ixz="0.0" iyy="0.03" iyz="0.0" izz="0.025"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0.1 0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="5"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0.3 0.1 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.01" ixy="0.0" ixz="0.0" iyy="0.01" iyz="0.0" izz="0.05"/>
    </inertial>
  </link>
  <joint name="joint3" type="continuous">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.05 0.05 0.1" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.01" ixy="0.012" ixz="0.0" iyy="0.01" iyz="0.0" izz="0.02"/>
    </inertial>
  </link>
</robot>
