<?xml version="1.0"?>
<!--
  The 3-link free-floating space robot of the paper (Table 1), with the object it holds.
  Values where the paper is silent are the assumptions of issue 2 ("The paper scenario"):
  - Motion in the x-y plane, every joint axis along z; no gravity. The base CoM is at the base frame
    origin; Ixx = Iyy = Izz for every body (only Izz matters in the plane).
  - Base: 2000 kg, I 3587.9 kg m^2, 3.5 m long; joint 1 at (1.75, 0, 0), half the base length.
  - Links 1-3: 2.5, 2.5, 0.5 m along each link's x axis, CoM at mid-length; 50, 50, 5 kg;
    I 26.2, 26.2, 0.23 kg m^2. Joint i+1 sits at the tip of link i.
  - Object: 100 kg, I 200 kg m^2, 4.0 m long, held rigidly at one end by the tip of link 3, in line
    with it: its CoM is 2.0 m beyond that tip. Fixed joint: it is merged into link 3.
  - "poi": the point of interest, origin of Sigma_E, at the object's CoM, with link 3's axes.
  - Joint limits are not from the paper: effort 1e5 N m (generous: far above the torques the paper
    run needs, so that the torque drive's limit never binds), velocity 2 rad/s and position +-pi
    (informative; the paper run stays far inside them).
-->
<robot name="paper_planar">
  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2000"/>
      <inertia ixx="3587.9" ixy="0" ixz="0" iyy="3587.9" iyz="0" izz="3587.9"/>
    </inertial>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="1.75 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="1e5" velocity="2"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="1.25 0 0" rpy="0 0 0"/>
      <mass value="50"/>
      <inertia ixx="26.2" ixy="0" ixz="0" iyy="26.2" iyz="0" izz="26.2"/>
    </inertial>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="2.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="1e5" velocity="2"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="1.25 0 0" rpy="0 0 0"/>
      <mass value="50"/>
      <inertia ixx="26.2" ixy="0" ixz="0" iyy="26.2" iyz="0" izz="26.2"/>
    </inertial>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="2.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="1e5" velocity="2"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.23" ixy="0" ixz="0" iyy="0.23" iyz="0" izz="0.23"/>
    </inertial>
  </link>

  <!-- The held object: its frame at the grasped end (the tip of link 3), CoM 2.0 m further on. -->
  <joint name="grasp" type="fixed">
    <parent link="link3"/>
    <child link="object"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
  </joint>
  <link name="object">
    <inertial>
      <origin xyz="2.0 0 0" rpy="0 0 0"/>
      <mass value="100"/>
      <inertia ixx="200" ixy="0" ixz="0" iyy="200" iyz="0" izz="200"/>
    </inertial>
  </link>

  <!-- Sigma_E: the point of interest at the object's CoM, link 3's axes. Massless frame. -->
  <joint name="poi_joint" type="fixed">
    <parent link="object"/>
    <child link="poi"/>
    <origin xyz="2.0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="poi"/>
</robot>
