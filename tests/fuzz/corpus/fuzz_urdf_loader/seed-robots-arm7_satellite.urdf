<?xml version="1.0"?>
<!--
  A 7-joint arm on a satellite base, for the non-planar (3-D) tests. Not a real product: a KUKA
  iiwa / Franka-like layout (axes z, y, z, y, z, y, z in the joint frames, with the Franka-style
  0.0825 m elbow offsets and a wrist offset), about 2 m reach, 61 kg of arm.
  - Base: 500 kg, inertia about its CoM diag(300, 350, 400) kg m^2 plus small products of inertia;
    the CoM is offset from the base frame origin by (0.03, -0.02, 0.05) m.
  - The arm is mounted at (0.8, 0, 0.5) m in the base frame, tilted (rpy 0, 0.35, 0.15) by a fixed,
    massless mount link.
  - Joint 5 and joint 7 frames are rotated about z (0.5 rad, -pi/4) to exercise joint rotations;
    link 2 and link 6 inertials have rotated principal axes.
  - A 2 kg gripper on a fixed joint (merged into link 7) carries the massless tool frame "tool",
    the end effector Sigma_E.
  - Effort limits are iiwa-like (320/176/110/40 N m); velocity limits are informative only.
-->
<robot name="arm7_satellite">
  <link name="base_link">
    <inertial>
      <origin xyz="0.03 -0.02 0.05" rpy="0 0 0"/>
      <mass value="500"/>
      <inertia ixx="300" ixy="4" ixz="-6" iyy="350" iyz="3" izz="400"/>
    </inertial>
  </link>

  <joint name="mount_joint" type="fixed">
    <parent link="base_link"/>
    <child link="arm_mount"/>
    <origin xyz="0.8 0 0.5" rpy="0 0.35 0.15"/>
  </joint>
  <link name="arm_mount"/>

  <joint name="joint1" type="revolute">
    <parent link="arm_mount"/>
    <child link="link1"/>
    <origin xyz="0 0 0.10" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="320" velocity="1.5"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 -0.03 0.15" rpy="0 0 0"/>
      <mass value="12"/>
      <inertia ixx="0.2" ixy="0" ixz="0" iyy="0.19" iyz="0.012" izz="0.05"/>
    </inertial>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.26" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.9" upper="2.9" effort="320" velocity="1.5"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0.03 0.21" rpy="0.1 0 0"/>
      <mass value="14"/>
      <inertia ixx="0.3" ixy="0.001" ixz="-0.002" iyy="0.29" iyz="0.02" izz="0.06"/>
    </inertial>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0.42" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="176" velocity="1.7"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0.03 0.13" rpy="0 0 0"/>
      <mass value="9"/>
      <inertia ixx="0.12" ixy="0" ixz="0" iyy="0.11" iyz="-0.01" izz="0.03"/>
    </inertial>
  </link>

  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.0825 0 0.20" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.9" upper="2.9" effort="176" velocity="1.7"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="-0.04 0 0.16" rpy="0 0 0"/>
      <mass value="8"/>
      <inertia ixx="0.1" ixy="0" ixz="0.008" iyy="0.1" iyz="0" izz="0.025"/>
    </inertial>
  </link>

  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="-0.0825 0 0.38" rpy="0 0 0.5"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="110" velocity="2.2"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0 0.02 0.12" rpy="0 0 0"/>
      <mass value="6"/>
      <inertia ixx="0.06" ixy="0.002" ixz="0" iyy="0.055" iyz="0" izz="0.015"/>
    </inertial>
  </link>

  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0.30" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.9" upper="2.9" effort="40" velocity="2.5"/>
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="0.03 0 0.04" rpy="0 0.2 0"/>
      <mass value="5"/>
      <inertia ixx="0.02" ixy="0" ixz="0.003" iyy="0.025" iyz="0" izz="0.02"/>
    </inertial>
  </link>

  <joint name="joint7" type="revolute">
    <parent link="link6"/>
    <child link="link7"/>
    <origin xyz="0.088 0 0.10" rpy="0 0 -0.7853981633974483"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="40" velocity="2.5"/>
  </joint>
  <link name="link7">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.012" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.008"/>
    </inertial>
  </link>

  <!-- The gripper, rigidly on the flange (merged into link 7), and the tool frame on it. -->
  <joint name="gripper_joint" type="fixed">
    <parent link="link7"/>
    <child link="gripper"/>
    <origin xyz="0 0 0.107" rpy="0 0 -0.7853981633974483"/>
  </joint>
  <link name="gripper">
    <inertial>
      <origin xyz="0 0 0.06" rpy="0.2 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.006" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <!-- A grasped payload (as the paper's robot holds an object): a 20 kg box 0.3 x 0.3 x 0.4 m held at
       one end face, its CoM 0.2 m beyond the gripper. Σ_E ("tool") is the payload's CoM. Without
       it the wrist's rotational inertia about joint 7 is 0.01 kg m^2 and a 100 Hz law cannot be
       both stable there and useful at the base joints. -->
  <joint name="payload_joint" type="fixed">
    <parent link="gripper"/>
    <child link="payload"/>
    <origin xyz="0 0 0.12" rpy="0 0 0"/>
  </joint>
  <link name="payload">
    <inertial>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <mass value="20"/>
      <inertia ixx="0.4167" ixy="0" ixz="0" iyy="0.4167" iyz="0" izz="0.3"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="payload"/>
    <child link="tool"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
  </joint>
  <link name="tool"/>
</robot>
