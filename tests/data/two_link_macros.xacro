<?xml version="1.0"?>
<!-- A link along x with its centre of mass at com (m) and inertia diag(ixx, iyy, iyy). -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="rod" params="name mass com ixx iyy">
    <link name="${name}">
      <inertial>
        <origin xyz="${com} 0 0" rpy="0 0 0"/>
        <mass value="${mass}"/>
        <inertia ixx="${ixx}" ixy="0" ixz="0" iyy="${iyy}" iyz="0" izz="${iyy}"/>
      </inertial>
    </link>
  </xacro:macro>
</robot>
