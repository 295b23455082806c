<?xml version="1.0"?>
<!-- A general arm for the regressor tests: a prismatic joint, rotated inertial frames, a fixed
     side branch, an actuated off-chain branch (locked at 0), and <dynamics> on two joints. -->
<robot name="mixed_joints">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0.1 -0.2 0.3" rpy="0.3 -0.2 0.1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="3"/>
    <dynamics damping="0.7" friction="1.5"/>
  </joint>
  <link name="l1">
    <inertial>
      <origin xyz="0.05 0.02 0.1" rpy="0.4 0.1 -0.3"/>
      <mass value="2.5"/>
      <inertia ixx="0.03" ixy="0.002" ixz="-0.001" iyy="0.04" iyz="0.003" izz="0.02"/>
    </inertial>
  </link>
  <joint name="j2" type="prismatic">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0.0 0.1 0.4" rpy="0 0.5 0"/>
    <axis xyz="0.6 0 0.8"/>
    <limit lower="-0.5" upper="0.5" effort="10" velocity="1"/>
    <dynamics damping="2.0"/>
  </joint>
  <link name="l2">
    <inertial>
      <origin xyz="-0.02 0.03 0.05" rpy="-0.2 0.7 0.2"/>
      <mass value="1.2"/>
      <inertia ixx="0.01" ixy="0.001" ixz="0.0" iyy="0.015" iyz="-0.002" izz="0.012"/>
    </inertial>
  </link>
  <joint name="side_fixed" type="fixed">
    <parent link="l2"/><child link="side"/>
    <origin xyz="0.1 0.0 0.05" rpy="0.1 0.2 0.3"/>
  </joint>
  <link name="side">
    <inertial>
      <origin xyz="0.01 0.0 0.02" rpy="0 0 0.5"/>
      <mass value="0.4"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="j3" type="revolute">
    <parent link="l2"/><child link="l3"/>
    <origin xyz="0.0 0.0 0.3" rpy="-0.4 0 0.2"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="3"/>
  </joint>
  <link name="l3">
    <inertial>
      <origin xyz="0.0 0.04 0.15" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.008" ixy="0" ixz="0" iyy="0.009" iyz="0" izz="0.004"/>
    </inertial>
  </link>
  <joint name="branch" type="revolute">
    <parent link="l3"/><child link="finger"/>
    <origin xyz="0.05 0 0.1" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="finger">
    <inertial>
      <origin xyz="0 0.01 0.02" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="j4" type="continuous">
    <parent link="l3"/><child link="l4"/>
    <origin xyz="0.0 0.0 0.25" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
  </joint>
  <link name="l4">
    <inertial>
      <origin xyz="0.02 0.0 0.05" rpy="0.3 0.3 0.3"/>
      <mass value="0.5"/>
      <inertia ixx="0.002" ixy="0.0001" ixz="0" iyy="0.002" iyz="0" izz="0.001"/>
    </inertial>
  </link>
</robot>
