<?xml version="1.0"?>
<!-- Well-formed XML that urdfdom rejects: the joint's child link does not exist. -->
<robot name="missing_link">
  <link name="base">
    <inertial><mass value="100"/><inertia ixx="10" ixy="0" ixz="0" iyy="10" iyz="0" izz="10"/></inertial>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base"/><child link="ghost"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="100" velocity="1"/>
  </joint>
</robot>
