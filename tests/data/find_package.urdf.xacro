<?xml version="1.0"?>
<!-- Includes by ROS package path: expanding it needs a ROS installation. -->
<robot name="ros_arm" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:include filename="$(find my_arm_description)/urdf/arm.xacro"/>
  <link name="base_link"/>
</robot>
