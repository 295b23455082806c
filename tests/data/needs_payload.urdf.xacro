<?xml version="1.0"?>
<!-- A pendulum whose mass is a required argument: $(arg payload) has no <xacro:arg> default. -->
<robot name="payload_pendulum" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <link name="base_link"/>
  <joint name="swing" type="revolute">
    <parent link="base_link"/>
    <child link="bob"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.0" upper="3.0" effort="10.0" velocity="5.0"/>
  </joint>
  <link name="bob">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="$(arg payload)"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
</robot>
