<?xml version="1.0"?>
<!-- Hand-checked merging: a fixed branch on the base, a rotated massless mount, a rotated inertial
     frame, an unnormalised axis and a massless tool two fixed joints deep. -->
<robot name="merge">
  <link name="body">
    <inertial><mass value="10"/><inertia ixx="1" ixy="0" ixz="0" iyy="2" iyz="0" izz="3"/></inertial>
  </link>
  <joint name="panel_joint" type="fixed">
    <parent link="body"/><child link="panel"/>
    <origin xyz="0 1 0" rpy="0 0 1.5707963267948966"/>
  </joint>
  <link name="panel">
    <inertial><origin xyz="1 0 0"/><mass value="2"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.3"/></inertial>
  </link>
  <joint name="mount_joint" type="fixed">
    <parent link="body"/><child link="mount"/>
    <origin xyz="0.5 0 0" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="mount"/>
  <joint name="joint1" type="continuous">
    <parent link="mount"/><child link="link1"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 2"/>
    <limit effort="50" velocity="3"/>
  </joint>
  <link name="link1">
    <inertial><origin xyz="0 0 0.5" rpy="0 1.5707963267948966 0"/><mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial>
  </link>
  <joint name="marker_joint" type="fixed">
    <parent link="link1"/><child link="marker"/>
    <origin xyz="0 0 0.5"/>
  </joint>
  <link name="marker"/>
  <joint name="flange_joint" type="fixed">
    <parent link="link1"/><child link="flange"/>
    <origin xyz="0 0 1" rpy="0 0 0.3"/>
  </joint>
  <link name="flange"/>
  <joint name="tool_joint" type="fixed">
    <parent link="flange"/><child link="tool"/>
    <origin xyz="0.1 0 0"/>
  </joint>
  <link name="tool"/>
</robot>
