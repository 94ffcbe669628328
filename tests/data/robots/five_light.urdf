<?xml version="1.0"?>
<!-- Test hand five_light: the 7-axis arm, four three-phalanx fingers and an opposed thumb with abduction; phalanges of 5-15 g, pads on the fingertips and two proximal phalanges.
     Written by tests/data/make_test_hands.py. -->
<robot name="five_light">
  <material name="pedestal_grey"><color rgba="0.35 0.35 0.38 1"/></material>
  <material name="arm_blue"><color rgba="0.25 0.42 0.70 1"/></material>
  <material name="joint_dark"><color rgba="0.15 0.15 0.17 1"/></material>
  <material name="palm_grey"><color rgba="0.55 0.56 0.60 1"/></material>
  <material name="finger_dark"><color rgba="0.20 0.20 0.22 1"/></material>
  <material name="finger_light"><color rgba="0.85 0.85 0.88 1"/></material>
  <!-- root: a pedestal standing on the floor (z = 0), fixed to the world; shoulder centre at z = 1.05 -->
  <link name="base">
    <inertial>
      <origin xyz="0 0 0.425" rpy="0 0 0"/>
      <mass value="15"/>
      <inertia ixx="0.953125" ixy="0" ixz="0" iyy="0.953125" iyz="0" izz="0.1"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.425" rpy="0 0 0"/>
      <geometry><box size="0.2 0.2 0.85"/></geometry>
      <material name="pedestal_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.425" rpy="0 0 0"/>
      <geometry><box size="0.2 0.2 0.85"/></geometry>
    </collision>
  </link>
  <joint name="shoulder_yaw" type="revolute">
    <parent link="base"/>
    <child link="shoulder_yaw_link"/>
    <origin xyz="0 0 0.85" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="60" velocity="2"/>
    <dynamics damping="0.5" friction="0"/>
  </joint>
  <!-- column turning about the vertical axis -->
  <link name="shoulder_yaw_link">
    <inertial>
      <origin xyz="0 0 0.0675" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.0042875" ixy="0" ixz="0" iyy="0.0042875" iyz="0" izz="0.0025"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0675" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.135"/></geometry>
      <material name="arm_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0675" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.135"/></geometry>
    </collision>
  </link>
  <joint name="shoulder_pitch" type="revolute">
    <parent link="shoulder_yaw_link"/>
    <child link="shoulder_pitch_link"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2.6" effort="80" velocity="2"/>
    <dynamics damping="0.5" friction="0"/>
  </joint>
  <!-- shoulder centre (pitch and roll axes intersect here) -->
  <link name="shoulder_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.002028" ixy="0" ixz="0" iyy="0.002028" iyz="0" izz="0.002028"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry>
      <material name="joint_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry>
    </collision>
  </link>
  <joint name="shoulder_roll" type="revolute">
    <parent link="shoulder_pitch_link"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="50" velocity="2"/>
    <dynamics damping="0.3" friction="0"/>
  </joint>
  <!-- upper arm, shoulder to elbow 0.30 m along +z -->
  <link name="upper_arm">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.0200156" ixy="0" ixz="0" iyy="0.0200156" iyz="0" izz="0.00253125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.3"/></geometry>
      <material name="arm_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.3"/></geometry>
    </collision>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="30" velocity="2.5"/>
    <dynamics damping="0.3" friction="0"/>
  </joint>
  <!-- forearm, elbow side (0.10 m); elbow to wrist centre is 0.27 m -->
  <link name="forearm">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.00148" ixy="0" ixz="0" iyy="0.00148" iyz="0" izz="0.00096"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.1"/></geometry>
      <material name="arm_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="wrist_roll" type="revolute">
    <parent link="forearm"/>
    <child link="forearm_distal"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="8" velocity="3"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>
  <!-- forearm, wrist side (0.17 m), rolls about the forearm axis -->
  <link name="forearm_distal">
    <inertial>
      <origin xyz="0 0 0.085" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.00244313" ixy="0" ixz="0" iyy="0.00244313" iyz="0" izz="0.00055125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.085" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.17"/></geometry>
      <material name="arm_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.085" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.17"/></geometry>
    </collision>
  </link>
  <joint name="wrist_pitch" type="revolute">
    <parent link="forearm_distal"/>
    <child link="wrist_pitch_link"/>
    <origin xyz="0 0 0.17" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="10" velocity="3"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>
  <!-- wrist centre (pitch and yaw axes intersect here) -->
  <link name="wrist_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00018" ixy="0" ixz="0" iyy="0.00018" iyz="0" izz="0.00018"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="joint_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>
  <joint name="wrist_yaw" type="revolute">
    <parent link="wrist_pitch_link"/>
    <child link="wrist_yaw_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.5" upper="1.5" effort="6" velocity="3"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>
  <!-- wrist flange, 0.03 m from the wrist centre to the palm -->
  <link name="wrist_yaw_link">
    <inertial>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00015" ixy="0" ixz="0" iyy="0.00015" iyz="0" izz="0.000225"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.03"/></geometry>
      <material name="arm_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="palm_mount" type="fixed">
    <parent link="wrist_yaw_link"/>
    <child link="palm"/>
    <origin xyz="0 0 0.03" rpy="3.14159 -1.5708 0"/>
  </joint>
  <!-- PALM FRAME: origin at the wrist end of the palm centre, +x wrist->fingers, +z palm normal (grasping side), y = z x x. Box x in [0, 0.08], |y| <= 0.04, z in [-0.02, 0]. -->
  <link name="palm">
    <inertial>
      <origin xyz="0.04 0 -0.01" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.000141667" ixy="0" ixz="0" iyy="0.000141667" iyz="0" izz="0.000266667"/>
    </inertial>
    <visual>
      <origin xyz="0.04 0 -0.01" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 0.02"/></geometry>
      <material name="palm_grey"/>
    </visual>
    <collision>
      <origin xyz="0.04 0 -0.01" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 0.02"/></geometry>
    </collision>
  </link>
  <joint name="index_flex1" type="revolute">
    <parent link="palm"/>
    <child link="index_proximal"/>
    <origin xyz="0.08 -0.03 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.2" upper="1.7" effort="0.6" velocity="10"/>
    <dynamics damping="0.001" friction="0"/>
  </joint>
  <link name="index_proximal">
    <inertial>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="3.675e-07" ixy="0" ixz="0" iyy="1.30875e-06" iyz="0" izz="1.30875e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.015 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.007" length="0.03"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.015 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.007" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="index_flex2" type="revolute">
    <parent link="index_proximal"/>
    <child link="index_middle"/>
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="1.8" effort="0.3" velocity="10"/>
    <dynamics damping="0.001" friction="0"/>
  </joint>
  <link name="index_middle">
    <inertial>
      <origin xyz="0.012 0 0" rpy="0 0 0"/>
      <mass value="0.008"/>
      <inertia ixx="1.96e-07" ixy="0" ixz="0" iyy="4.82e-07" iyz="0" izz="4.82e-07"/>
    </inertial>
    <visual>
      <origin xyz="0.012 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.007" length="0.024"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.012 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.007" length="0.024"/></geometry>
    </collision>
  </link>
  <joint name="index_flex3" type="revolute">
    <parent link="index_middle"/>
    <child link="index_distal"/>
    <origin xyz="0.024 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="1.8" effort="0.3" velocity="10"/>
    <dynamics damping="0.001" friction="0"/>
  </joint>
  <link name="index_distal">
    <inertial>
      <origin xyz="0.01 0 0" rpy="0 0 0"/>
      <mass value="0.005"/>
      <inertia ixx="1.225e-07" ixy="0" ixz="0" iyy="3.65e-07" iyz="0" izz="3.65e-07"/>
    </inertial>
    <visual>
      <origin xyz="0.01 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.007" length="0.02"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.01 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.007" length="0.02"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.02 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.007"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.02 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.007"/></geometry>
    </collision>
  </link>
  <joint name="middle_flex1" type="revolute">
    <parent link="palm"/>
    <child link="middle_proximal"/>
    <origin xyz="0.08 -0.01 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.2" upper="1.7" effort="0.6" velocity="10"/>
    <dynamics damping="0.001" friction="0"/>
  </joint>
  <link name="middle_proximal">
    <inertial>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="3.675e-07" ixy="0" ixz="0" iyy="1.30875e-06" iyz="0" izz="1.30875e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.015 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.007" length="0.03"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.015 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.007" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="middle_flex2" type="revolute">
    <parent link="middle_proximal"/>
    <child link="middle_middle"/>
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="1.8" effort="0.3" velocity="10"/>
    <dynamics damping="0.001" friction="0"/>
  </joint>
  <link name="middle_middle">
    <inertial>
      <origin xyz="0.012 0 0" rpy="0 0 0"/>
      <mass value="0.008"/>
      <inertia ixx="1.96e-07" ixy="0" ixz="0" iyy="4.82e-07" iyz="0" izz="4.82e-07"/>
    </inertial>
    <visual>
      <origin xyz="0.012 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.007" length="0.024"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.012 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.007" length="0.024"/></geometry>
    </collision>
  </link>
  <joint name="middle_flex3" type="revolute">
    <parent link="middle_middle"/>
    <child link="middle_distal"/>
    <origin xyz="0.024 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="1.8" effort="0.3" velocity="10"/>
    <dynamics damping="0.001" friction="0"/>
  </joint>
  <link name="middle_distal">
    <inertial>
      <origin xyz="0.01 0 0" rpy="0 0 0"/>
      <mass value="0.005"/>
      <inertia ixx="1.225e-07" ixy="0" ixz="0" iyy="3.65e-07" iyz="0" izz="3.65e-07"/>
    </inertial>
    <visual>
      <origin xyz="0.01 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.007" length="0.02"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.01 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.007" length="0.02"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.02 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.007"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.02 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.007"/></geometry>
    </collision>
  </link>
  <joint name="ring_flex1" type="revolute">
    <parent link="palm"/>
    <child link="ring_proximal"/>
    <origin xyz="0.08 0.01 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.2" upper="1.7" effort="0.6" velocity="10"/>
    <dynamics damping="0.001" friction="0"/>
  </joint>
  <link name="ring_proximal">
    <inertial>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="3.675e-07" ixy="0" ixz="0" iyy="1.30875e-06" iyz="0" izz="1.30875e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.015 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.007" length="0.03"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.015 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.007" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="ring_flex2" type="revolute">
    <parent link="ring_proximal"/>
    <child link="ring_middle"/>
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="1.8" effort="0.3" velocity="10"/>
    <dynamics damping="0.001" friction="0"/>
  </joint>
  <link name="ring_middle">
    <inertial>
      <origin xyz="0.012 0 0" rpy="0 0 0"/>
      <mass value="0.008"/>
      <inertia ixx="1.96e-07" ixy="0" ixz="0" iyy="4.82e-07" iyz="0" izz="4.82e-07"/>
    </inertial>
    <visual>
      <origin xyz="0.012 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.007" length="0.024"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.012 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.007" length="0.024"/></geometry>
    </collision>
  </link>
  <joint name="ring_flex3" type="revolute">
    <parent link="ring_middle"/>
    <child link="ring_distal"/>
    <origin xyz="0.024 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="1.8" effort="0.3" velocity="10"/>
    <dynamics damping="0.001" friction="0"/>
  </joint>
  <link name="ring_distal">
    <inertial>
      <origin xyz="0.01 0 0" rpy="0 0 0"/>
      <mass value="0.005"/>
      <inertia ixx="1.225e-07" ixy="0" ixz="0" iyy="3.65e-07" iyz="0" izz="3.65e-07"/>
    </inertial>
    <visual>
      <origin xyz="0.01 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.007" length="0.02"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.01 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.007" length="0.02"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.02 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.007"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.02 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.007"/></geometry>
    </collision>
  </link>
  <joint name="little_flex1" type="revolute">
    <parent link="palm"/>
    <child link="little_proximal"/>
    <origin xyz="0.08 0.03 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.2" upper="1.7" effort="0.6" velocity="10"/>
    <dynamics damping="0.001" friction="0"/>
  </joint>
  <link name="little_proximal">
    <inertial>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="3.675e-07" ixy="0" ixz="0" iyy="1.30875e-06" iyz="0" izz="1.30875e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.015 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.007" length="0.03"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.015 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.007" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="little_flex2" type="revolute">
    <parent link="little_proximal"/>
    <child link="little_middle"/>
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="1.8" effort="0.3" velocity="10"/>
    <dynamics damping="0.001" friction="0"/>
  </joint>
  <link name="little_middle">
    <inertial>
      <origin xyz="0.012 0 0" rpy="0 0 0"/>
      <mass value="0.008"/>
      <inertia ixx="1.96e-07" ixy="0" ixz="0" iyy="4.82e-07" iyz="0" izz="4.82e-07"/>
    </inertial>
    <visual>
      <origin xyz="0.012 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.007" length="0.024"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.012 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.007" length="0.024"/></geometry>
    </collision>
  </link>
  <joint name="little_flex3" type="revolute">
    <parent link="little_middle"/>
    <child link="little_distal"/>
    <origin xyz="0.024 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="1.8" effort="0.3" velocity="10"/>
    <dynamics damping="0.001" friction="0"/>
  </joint>
  <link name="little_distal">
    <inertial>
      <origin xyz="0.01 0 0" rpy="0 0 0"/>
      <mass value="0.005"/>
      <inertia ixx="1.225e-07" ixy="0" ixz="0" iyy="3.65e-07" iyz="0" izz="3.65e-07"/>
    </inertial>
    <visual>
      <origin xyz="0.01 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.007" length="0.02"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.01 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.007" length="0.02"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.02 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.007"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.02 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.007"/></geometry>
    </collision>
  </link>
  <joint name="thumb_rot" type="revolute">
    <parent link="palm"/>
    <child link="thumb_base"/>
    <origin xyz="0.005 0 0" rpy="0 0 3.141593"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.6" upper="0.6" effort="0.5" velocity="10"/>
    <dynamics damping="0.001" friction="0"/>
  </joint>
  <link name="thumb_base">
    <inertial>
      <origin xyz="0 0 -0.009" rpy="0 0 0"/>
      <mass value="0.008"/>
      <inertia ixx="4.58e-07" ixy="0" ixz="0" iyy="4.58e-07" iyz="0" izz="4.84e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.009" rpy="0 0 0"/>
      <geometry><cylinder radius="0.011" length="0.018"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.009" rpy="0 0 0"/>
      <geometry><cylinder radius="0.011" length="0.018"/></geometry>
    </collision>
  </link>
  <joint name="thumb_flex1" type="revolute">
    <parent link="thumb_base"/>
    <child link="thumb_proximal"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.2" upper="1.7" effort="0.8" velocity="10"/>
    <dynamics damping="0.001" friction="0"/>
  </joint>
  <link name="thumb_proximal">
    <inertial>
      <origin xyz="0.016 0 0" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="4.8e-07" ixy="0" ixz="0" iyy="1.52e-06" iyz="0" izz="1.52e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.016 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.008" length="0.032"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.016 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.008" length="0.032"/></geometry>
    </collision>
  </link>
  <joint name="thumb_flex2" type="revolute">
    <parent link="thumb_proximal"/>
    <child link="thumb_middle"/>
    <origin xyz="0.032 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="1.8" effort="0.4" velocity="10"/>
    <dynamics damping="0.001" friction="0"/>
  </joint>
  <link name="thumb_middle">
    <inertial>
      <origin xyz="0.013 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="3.2e-07" ixy="0" ixz="0" iyy="7.23333e-07" iyz="0" izz="7.23333e-07"/>
    </inertial>
    <visual>
      <origin xyz="0.013 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.008" length="0.026"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.013 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.008" length="0.026"/></geometry>
    </collision>
  </link>
  <joint name="thumb_flex3" type="revolute">
    <parent link="thumb_middle"/>
    <child link="thumb_distal"/>
    <origin xyz="0.026 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="1.8" effort="0.4" velocity="10"/>
    <dynamics damping="0.001" friction="0"/>
  </joint>
  <link name="thumb_distal">
    <inertial>
      <origin xyz="0.011 0 0" rpy="0 0 0"/>
      <mass value="0.006"/>
      <inertia ixx="1.92e-07" ixy="0" ixz="0" iyy="5.46e-07" iyz="0" izz="5.46e-07"/>
    </inertial>
    <visual>
      <origin xyz="0.011 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.008" length="0.022"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.011 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.008" length="0.022"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.022 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.022 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
    </collision>
  </link>
</robot>
