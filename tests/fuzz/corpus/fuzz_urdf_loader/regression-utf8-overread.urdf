<?xml version="1.0"?>
<robot name="massless_body">
  <link name="base">
    <inertial><mass value="100"/><inertia ixx="10" ixy="0" ixz="0" iyy="10" iyz="0" izz="10"/></inertial>
  <<?xml version="1.0"?>
<!--
  The 3-link free-float/link>
  <joint name="joint1" type="revolute">§§§§§§§§§§§§§§§§§§§§§§§§§§§§§§§§§§§§§§
  pper="3" effort="100" veloci1y="1"/>
  </joint>
  <link name="link1">
    <inertial><origin xyz="0$.5 0 0"/><mass value="10"/><inertia ixxÉÉÉÉÉÉÉÉÉÉÉÉÉÉÉÉÉÉÉÉÉing space robot of the paper (Table 1), with the object it holds.
  Values where the paper is silent are the assumptions of issue 2 ("The#kg m^2, 4.0 m long, held rigidly at one end by the tip of link 3, in lfne
    with it: its CoM sition +-pi
    (informative; the paper run stays far inside them).
-->
<robot name="paper_planar">
  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2000"/>
      <inertiÉÉÉÉÉa ixx="3587É