<?xml version="1.0"?>
<!--
  cosim's elbow3: the 3-DOF anthropomorphic arm of spec/000 (Table A1), written
  from plant/src/models/elbow3.rs (Elbow3Params::default()). Same licence as
  cosim (MIT OR Apache-2.0).

  Joint 1 is the vertical yaw axis; joints 2 and 3 are horizontal pitch axes.
  q2 is the elevation of link 2 and q3 the angle of link 3 relative to link 2,
  so both turn about -y (a positive angle lifts the link). Link frames are
  the SolidWorks-style frames of the spec at the zero pose: x along the link,
  y the pitch axis, z up; the inertias are diagonal in them. The tool frame
  is massless (no <inertial>). The model has no joint limits, so the joints
  are continuous. plant/tests/urdf.rs checks this file against the closed
  form plant::models::elbow3::Elbow3.
-->
<robot name="elbow3">
  <link name="base_link"/>

  <joint name="joint1" type="continuous">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="link1">
    <!-- The centre-of-mass height lc1z does not enter the dynamics (yaw only). -->
    <inertial>
      <origin xyz="0 0 0.7461" rpy="0 0 0"/>
      <mass value="33.429"/>
      <inertia ixx="0.7486" ixy="0" ixz="0" iyy="0.5518" iyz="0" izz="0.5570"/>
    </inertial>
  </link>

  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <!-- shoulder height h = 0.25 -->
    <origin xyz="0 0 0.25" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.3477 0 0" rpy="0 0 0"/>
      <mass value="34.129"/>
      <inertia ixx="0.3080" ixy="0" ixz="0" iyy="2.4655" iyz="0" izz="2.3938"/>
    </inertial>
  </link>

  <joint name="joint3" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <!-- l2 = 0.7 -->
    <origin xyz="0.7 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.3142 0 0" rpy="0 0 0"/>
      <mass value="15.612"/>
      <inertia ixx="0.0446" ixy="0" ixz="0" iyy="0.7092" iyz="0" izz="0.7207"/>
    </inertial>
  </link>

  <joint name="tool_joint" type="fixed">
    <parent link="link3"/>
    <child link="tool"/>
    <!-- l3 = 0.6 -->
    <origin xyz="0.6 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tool"/>
</robot>
