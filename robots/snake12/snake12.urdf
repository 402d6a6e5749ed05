<?xml version="1.0"?>
<!-- A synthetic 12-joint arm for plant/tests/urdf.rs (issue 30: up to 12 joints),
     written by scripts/long_chains.py. -->
<robot name="snake12">
  <link name="base_link">
    <inertial><mass value="8.0"/><inertia ixx="0.2" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/></inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base_link"/>
    <child link="l1"/>
    <origin xyz="0 0 0.2" rpy="-0.015 0.094 0.1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" effort="400" velocity="2.0"/>
  </joint>
  <link name="l1">
    <inertial>
      <origin xyz="0.004 0.002 0.093" rpy="-0.355 -0.06 -0.338"/>
      <mass value="2.0"/>
      <inertia ixx="0.04285" ixy="-0.000723" ixz="0.000993" iyy="0.04022" iyz="0.00061" izz="0.0475"/>
    </inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="l1"/>
    <child link="l2"/>
    <origin xyz="0.024 -0.026 0.267" rpy="-0.255 0.112 -0.098"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.8" upper="2.8" effort="400" velocity="2.0"/>
  </joint>
  <link name="l2">
    <inertial>
      <origin xyz="-0.016 0.019 0.116" rpy="-0.387 -0.077 -0.365"/>
      <mass value="1.909"/>
      <inertia ixx="0.0459" ixy="-0.001342" ixz="0.001268" iyy="0.05426" iyz="2.7e-05" izz="0.03854"/>
    </inertial>
  </link>
  <joint name="j3" type="revolute">
    <parent link="l2"/>
    <child link="l3"/>
    <origin xyz="-0.011 0.007 0.149" rpy="0.118 -0.269 -0.197"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.8" upper="2.8" effort="400" velocity="2.0"/>
  </joint>
  <link name="l3">
    <inertial>
      <origin xyz="-0.019 0.009 0.117" rpy="0.476 0.164 -0.144"/>
      <mass value="1.818"/>
      <inertia ixx="0.05119" ixy="0.000279" ixz="-6.8e-05" iyy="0.04364" iyz="-0.000336" izz="0.04397"/>
    </inertial>
  </link>
  <joint name="j4" type="revolute">
    <parent link="l3"/>
    <child link="l4"/>
    <origin xyz="-0.008 0.011 0.241" rpy="-0.232 -0.159 -0.082"/>
    <axis xyz="0.3 1 0.2"/>
    <limit lower="-2.8" upper="2.8" effort="400" velocity="2.0"/>
  </joint>
  <link name="l4">
    <inertial>
      <origin xyz="0.001 -0.011 0.074" rpy="-0.112 0.272 -0.397"/>
      <mass value="1.727"/>
      <inertia ixx="0.04337" ixy="-0.001304" ixz="0.000891" iyy="0.04853" iyz="-0.000193" izz="0.04318"/>
    </inertial>
  </link>
  <joint name="j5" type="revolute">
    <parent link="l4"/>
    <child link="l5"/>
    <origin xyz="0.003 -0.019 0.245" rpy="-0.278 -0.134 -0.093"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.8" upper="2.8" effort="400" velocity="2.0"/>
  </joint>
  <link name="l5">
    <inertial>
      <origin xyz="0.018 -0.001 0.116" rpy="-0.332 0.424 -0.136"/>
      <mass value="1.636"/>
      <inertia ixx="0.04314" ixy="-0.000762" ixz="-0.000571" iyy="0.03357" iyz="-6.2e-05" izz="0.04023"/>
    </inertial>
  </link>
  <joint name="j6" type="revolute">
    <parent link="l5"/>
    <child link="l6"/>
    <origin xyz="-0.019 0.015 0.284" rpy="-0.296 -0.139 0.162"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.8" upper="2.8" effort="400" velocity="2.0"/>
  </joint>
  <link name="l6">
    <inertial>
      <origin xyz="0.02 0.0 0.042" rpy="-0.178 0.287 0.332"/>
      <mass value="1.545"/>
      <inertia ixx="0.03618" ixy="-0.001137" ixz="0.000294" iyy="0.03463" iyz="0.001196" izz="0.03103"/>
    </inertial>
  </link>
  <joint name="j7" type="revolute">
    <parent link="l6"/>
    <child link="l7"/>
    <origin xyz="0.008 -0.016 0.215" rpy="-0.014 0.076 -0.142"/>
    <axis xyz="1 -0.4 0.5"/>
    <limit lower="-2.8" upper="2.8" effort="400" velocity="2.0"/>
  </joint>
  <link name="l7">
    <inertial>
      <origin xyz="0.018 0.001 0.096" rpy="0.205 -0.286 -0.215"/>
      <mass value="1.455"/>
      <inertia ixx="0.04287" ixy="-0.000486" ixz="0.000869" iyy="0.04211" iyz="-0.000516" izz="0.03146"/>
    </inertial>
  </link>
  <joint name="j8" type="revolute">
    <parent link="l7"/>
    <child link="l8"/>
    <origin xyz="-0.015 0.011 0.245" rpy="-0.221 0.232 -0.048"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.8" upper="2.8" effort="400" velocity="2.0"/>
  </joint>
  <link name="l8">
    <inertial>
      <origin xyz="0.018 0.01 0.073" rpy="0.088 0.401 0.289"/>
      <mass value="1.364"/>
      <inertia ixx="0.03057" ixy="0.000131" ixz="0.000272" iyy="0.03322" iyz="0.000916" izz="0.04064"/>
    </inertial>
  </link>
  <joint name="j9" type="revolute">
    <parent link="l8"/>
    <child link="l9"/>
    <origin xyz="0.005 -0.009 0.186" rpy="0.142 0.038 -0.29"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.8" upper="2.8" effort="400" velocity="2.0"/>
  </joint>
  <link name="l9">
    <inertial>
      <origin xyz="0.012 -0.005 0.048" rpy="-0.147 -0.188 0.434"/>
      <mass value="1.273"/>
      <inertia ixx="0.0345" ixy="0.00081" ixz="0.000836" iyy="0.03697" iyz="7.1e-05" izz="0.03562"/>
    </inertial>
  </link>
  <joint name="j10" type="revolute">
    <parent link="l9"/>
    <child link="l10"/>
    <origin xyz="0.011 0.002 0.232" rpy="-0.225 0.021 0.12"/>
    <axis xyz="0.2 0.3 1"/>
    <limit lower="-2.8" upper="2.8" effort="400" velocity="2.0"/>
  </joint>
  <link name="l10">
    <inertial>
      <origin xyz="-0.016 -0.008 0.096" rpy="0.26 0.159 0.435"/>
      <mass value="1.182"/>
      <inertia ixx="0.0283" ixy="-0.000334" ixz="0.00035" iyy="0.02654" iyz="-0.000677" izz="0.02845"/>
    </inertial>
  </link>
  <joint name="j11" type="revolute">
    <parent link="l10"/>
    <child link="l11"/>
    <origin xyz="-0.008 -0.028 0.208" rpy="-0.034 -0.192 0.1"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.8" upper="2.8" effort="400" velocity="2.0"/>
  </joint>
  <link name="l11">
    <inertial>
      <origin xyz="-0.009 -0.012 0.075" rpy="-0.28 0.419 0.001"/>
      <mass value="1.091"/>
      <inertia ixx="0.02554" ixy="0.000775" ixz="-0.000859" iyy="0.02442" iyz="-0.000244" izz="0.02539"/>
    </inertial>
  </link>
  <joint name="j12" type="revolute">
    <parent link="l11"/>
    <child link="l12"/>
    <origin xyz="0.012 -0.02 0.204" rpy="0.064 0.206 -0.15"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.8" upper="2.8" effort="400" velocity="2.0"/>
  </joint>
  <link name="l12">
    <inertial>
      <origin xyz="-0.004 0.007 0.093" rpy="0.472 0.054 0.181"/>
      <mass value="1.0"/>
      <inertia ixx="0.0246" ixy="-0.000436" ixz="6.1e-05" iyy="0.02855" iyz="0.000418" izz="0.02832"/>
    </inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="l12"/>
    <child link="tip"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
