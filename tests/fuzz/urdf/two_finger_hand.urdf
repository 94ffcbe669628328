<?xml version="1.0"?>
<!-- graspd test hand: free-floating (root = palm), two opposed 2-joint fingers.
     SI units (m, kg, kg m^2, rad, N m, rad/s). Inertias are those of the collision
     primitives (solid cylinder / box / sphere, finger tips: cylinder + hemisphere) about the COM.
     Finger flexion joints turn about -y of their frame (axis 0 -1 0): a POSITIVE flexion curls
     the finger towards +z of the palm (the palm normal). Finger link frames: origin at the joint,
     +x along the link; pads sit on the +z side of the links. -->
<robot name="two_finger_hand">
  <material name="pedestal_grey"><color rgba="0.35 0.35 0.38 1"/></material>
  <material name="arm_blue"><color rgba="0.25 0.42 0.70 1"/></material>
  <material name="joint_dark"><color rgba="0.15 0.15 0.17 1"/></material>
  <material name="palm_grey"><color rgba="0.55 0.56 0.60 1"/></material>
  <material name="finger_dark"><color rgba="0.20 0.20 0.22 1"/></material>
  <material name="finger_light"><color rgba="0.85 0.85 0.88 1"/></material>
  <!-- root = palm (free-floating hand). PALM FRAME: origin at the wrist end of the palm centre, +x wrist->fingers, +z palm normal, y = z x x. -->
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
  <joint name="left_flex1" type="revolute">
    <parent link="palm"/>
    <child link="left_proximal"/>
    <origin xyz="0.08 0.025 0" rpy="0 0 1.5708"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.2" upper="1.7" effort="1.5" velocity="10"/>
    <dynamics damping="0.005" friction="0"/>
  </joint>
  <!-- left proximal: frame at its joint, +x along the link -->
  <link name="left_proximal">
    <inertial>
      <origin xyz="0.0225 0 0" rpy="0 0 0"/>
      <mass value="0.035"/>
      <inertia ixx="1.4175e-06" ixy="0" ixz="0" iyy="6.615e-06" iyz="0" izz="6.615e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.0225 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.009" length="0.045"/></geometry>
      <material name="finger_light"/>
    </visual>
    <collision>
      <origin xyz="0.0225 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.009" length="0.045"/></geometry>
    </collision>
  </link>
  <joint name="left_flex2" type="revolute">
    <parent link="left_proximal"/>
    <child link="left_distal"/>
    <origin xyz="0.045 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="1.8" effort="0.8" velocity="10"/>
    <dynamics damping="0.005" friction="0"/>
  </joint>
  <!-- left distal: frame at its joint, +x along the link, tip sphere at x = 0.035 -->
  <link name="left_distal">
    <inertial>
      <origin xyz="0.0205549 0 0" rpy="0 0 0"/>
      <mass value="0.025"/>
      <inertia ixx="9.82866e-07" ixy="0" ixz="0" iyy="4.04859e-06" iyz="0" izz="4.04859e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.0175 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.009" length="0.035"/></geometry>
      <material name="finger_light"/>
    </visual>
    <visual>
      <origin xyz="0.035 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.009"/></geometry>
      <material name="finger_light"/>
    </visual>
    <collision>
      <origin xyz="0.0175 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.009" length="0.035"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.035 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.009"/></geometry>
    </collision>
  </link>
  <joint name="right_flex1" type="revolute">
    <parent link="palm"/>
    <child link="right_proximal"/>
    <origin xyz="0.08 -0.025 0" rpy="0 0 -1.5708"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.2" upper="1.7" effort="1.5" velocity="10"/>
    <dynamics damping="0.005" friction="0"/>
  </joint>
  <!-- right proximal: frame at its joint, +x along the link -->
  <link name="right_proximal">
    <inertial>
      <origin xyz="0.0225 0 0" rpy="0 0 0"/>
      <mass value="0.035"/>
      <inertia ixx="1.4175e-06" ixy="0" ixz="0" iyy="6.615e-06" iyz="0" izz="6.615e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.0225 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.009" length="0.045"/></geometry>
      <material name="finger_light"/>
    </visual>
    <collision>
      <origin xyz="0.0225 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.009" length="0.045"/></geometry>
    </collision>
  </link>
  <joint name="right_flex2" type="revolute">
    <parent link="right_proximal"/>
    <child link="right_distal"/>
    <origin xyz="0.045 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="1.8" effort="0.8" velocity="10"/>
    <dynamics damping="0.005" friction="0"/>
  </joint>
  <!-- right distal: frame at its joint, +x along the link, tip sphere at x = 0.035 -->
  <link name="right_distal">
    <inertial>
      <origin xyz="0.0205549 0 0" rpy="0 0 0"/>
      <mass value="0.025"/>
      <inertia ixx="9.82866e-07" ixy="0" ixz="0" iyy="4.04859e-06" iyz="0" izz="4.04859e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.0175 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.009" length="0.035"/></geometry>
      <material name="finger_light"/>
    </visual>
    <visual>
      <origin xyz="0.035 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.009"/></geometry>
      <material name="finger_light"/>
    </visual>
    <collision>
      <origin xyz="0.0175 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.009" length="0.035"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.035 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.009"/></geometry>
    </collision>
  </link>
</robot>
