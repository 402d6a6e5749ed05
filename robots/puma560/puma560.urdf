<?xml version="1.0"?>
<!--
  cosim's puma560, Armstrong, Khatib & Burdick link data (spec/puma560.md
  section 2.2; plant/src/models/puma560.rs, Puma560Variant::Akb), written from
  its modified-DH table. Same licence as cosim (MIT OR Apache-2.0).

  Each link frame is the modified-DH frame i (z_i the axis of joint i), so
  the centres of mass and inertias are the table's. A modified-DH row
  (a, alpha, d) of joint i is the joint origin
      xyz = (a, -d sin(alpha), d cos(alpha)),  rpy = (alpha, 0, 0),
  followed by the rotation about z (Rz commutes with the translation d).
  Joint angles are Armstrong's convention (the spec's); all offsets are 0.

  Differences from the table, and why:
  - Link 1's inertia is [0, 0, 0.35] in the table: only its moment about the
    joint-1 axis enters the dynamics (link 1 only ever turns about that fixed
    axis, and has no mass), but [0, 0, 0.35] violates the triangle inequality
    that cosim's URDF check enforces. It is written as [0.175, 0.175, 0.35],
    which has the same moment about z and gives the same M, C and G.
  - Armature: URDF has no rotor inertia. The reflected motor inertias Jm*G^2
    of joints 1-3 (291e-6*62.6111^2, 409e-6*107.815^2, 299e-6*53.7063^2
    kg m^2) are given to the model as plant::urdf::UrdfSpec::armature, as
    plant/tests/urdf.rs does.
  - No joint limits are given for this data set, so the joints are continuous.

  The closed form of cosim locks the wrist (joints 4-6) at 0; so does the test.
  The Robotics Toolbox standard table (the default variant) is not written as
  URDF: its link 3 inertia [0.066, 0.086, 0.0125] violates the triangle
  inequality (0.066 + 0.0125 < 0.086) and is refused by the URDF check.
-->
<robot name="puma560">
  <link name="base_link"/>

  <joint name="joint1" type="continuous">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0.175" ixy="0" ixz="0" iyy="0.175" iyz="0" izz="0.35"/>
    </inertial>
  </link>

  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <!-- a = 0, alpha = -90 deg, d = 0.2435 -->
    <origin xyz="0 0.2435 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.068 0.006 -0.016" rpy="0 0 0"/>
      <mass value="17.4"/>
      <inertia ixx="0.13" ixy="0" ixz="0" iyy="0.524" iyz="0" izz="0.539"/>
    </inertial>
  </link>

  <joint name="joint3" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <!-- a = 0.4318, alpha = 0, d = -0.0934 -->
    <origin xyz="0.4318 0 -0.0934" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 -0.070 0.014" rpy="0 0 0"/>
      <mass value="4.8"/>
      <inertia ixx="0.066" ixy="0" ixz="0" iyy="0.0125" iyz="0" izz="0.066"/>
    </inertial>
  </link>

  <joint name="joint4" type="continuous">
    <parent link="link3"/>
    <child link="link4"/>
    <!-- a = -0.0203, alpha = 90 deg, d = 0.4331 -->
    <origin xyz="-0.0203 -0.4331 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 0 -0.019" rpy="0 0 0"/>
      <mass value="0.82"/>
      <inertia ixx="1.8e-3" ixy="0" ixz="0" iyy="1.8e-3" iyz="0" izz="1.3e-3"/>
    </inertial>
  </link>

  <joint name="joint5" type="continuous">
    <parent link="link4"/>
    <child link="link5"/>
    <!-- a = 0, alpha = -90 deg, d = 0 -->
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.34"/>
      <inertia ixx="0.3e-3" ixy="0" ixz="0" iyy="0.3e-3" iyz="0" izz="0.4e-3"/>
    </inertial>
  </link>

  <joint name="joint6" type="continuous">
    <parent link="link5"/>
    <child link="link6"/>
    <!-- a = 0, alpha = 90 deg, d = 0 -->
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="0 0 0.032" rpy="0 0 0"/>
      <mass value="0.09"/>
      <inertia ixx="0.15e-3" ixy="0" ixz="0" iyy="0.15e-3" iyz="0" izz="0.04e-3"/>
    </inertial>
  </link>

  <joint name="flange_joint" type="fixed">
    <parent link="link6"/>
    <child link="flange"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="flange"/>
</robot>
