<?xml version="1.0"?>
<robot name="zero_axis">
  <link name="base">
    <inertial><mass value="100"/><inertia ixx="10" ixy="0" ixz="0" iyy="10" iyz="0" izz="10"/></inertial>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base"/><child link="link1"/>
    <origin xyz="1 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="1"/>
  </joint>
  <link name="link1">
    <inertial><origin xyz="0.5 0 0"/><mass value="10"/><inertia ixx="1É