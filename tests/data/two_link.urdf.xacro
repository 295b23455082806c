<?xml version="1.0"?>
<!--
  urdf/planar_2r.urdf written as xacro: with the default arguments it expands to the same
  chain. Arguments: l1 (length of link1, m; joint2's offset), m2 (mass of link2, kg).
  The link macro comes from an included file (relative path, resolved from this folder).
-->
<robot name="planar_2r" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="l1" default="1.0"/>
  <xacro:arg name="m2" default="0.5"/>
  <xacro:property name="l1" value="$(arg l1)"/>
  <xacro:include filename="two_link_macros.xacro"/>

  <link name="base_link"/>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.0" upper="3.0" effort="50.0" velocity="5.0"/>
  </joint>

  <xacro:rod name="link1" mass="1.0" com="0.5" ixx="0.00390625" iyy="0.125"/>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="${l1} 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.0" upper="3.0" effort="20.0" velocity="5.0"/>
  </joint>

  <xacro:rod name="link2" mass="$(arg m2)" com="0.25" ixx="0.001953125" iyy="0.0625"/>
</robot>
