<?xml version="1.0"?>
<!-- graspd test hand: free-floating (root = palm), four fingers (outer two with a rotation about the palm normal).
     SI units (m, kg, kg m^2, rad, N m, rad/s). Inertias are those of the collision
     primitives (solid cylinder / box / sphere, finger tips: cylinder + hemisphere) about the COM.
     Finger flexion joints turn about -y of their frame (axis 0 -1 0): a POSITIVE flexion curls
     the finger towards +z of the palm (the palm normal). Finger link frames: origin at the joint,
     +x along the link; pads sit on the +z side of the links. -->
<robot name="four_finger_hand">
  <material name="pedestal_grey"><color rgba="0.35 0.35 0.38 1"/></material>
  <material name="arm_blue"><color rgba="0.25 0.42 0.70 1"/></material>
  <material name="joint_dark"><color rgba="0.15 0.15 0.17 1"/></material>
  <material name="palm_grey"><color rgba="0.55 0.56 0.60 1"/></material>
  <material name="finger_dark"><color rgba="0.20 0.20 0.22 1"/></material>
  <material name="finger_light"><color rgba="0.85 0.85 0.88 1"/></material>
  <!-- root = palm (free-floating hand). PALM FRAME: origin at the wrist end of the palm centre, +x wrist->fingers, +z palm normal, y = z x x. Box x in [0, 0.08], |y| <= 0.06, z in [-0.02, 0]. -->
  <link name="palm">
    <inertial>
      <origin xyz="0.04 0 -0.01" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00037" ixy="0" ixz="0" iyy="0.00017" iyz="0" izz="0.00052"/>
    </inertial>
    <visual>
      <origin xyz="0.04 0 -0.01" rpy="0 0 0"/>
      <geometry><box size="0.08 0.12 0.02"/></geometry>
      <material name="palm_grey"/>
    </visual>
    <collision>
      <origin xyz="0.04 0 -0.01" rpy="0 0 0"/>
      <geometry><box size="0.08 0.12 0.02"/></geometry>
    </collision>
  </link>
  <joint name="index_rot" type="revolute">
    <parent link="palm"/>
    <child link="index_base"/>
    <origin xyz="0.08 0.045 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.3" upper="1.9" effort="1" velocity="10"/>
    <dynamics damping="0.005" friction="0"/>
  </joint>
  <!-- index finger base: rotates about the palm normal -->
  <link name="index_base">
    <inertial>
      <origin xyz="0 0 -0.009" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="1.145e-06" ixy="0" ixz="0" iyy="1.145e-06" iyz="0" izz="1.21e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.009" rpy="0 0 0"/>
      <geometry><cylinder radius="0.011" length="0.018"/></geometry>
      <material name="finger_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.009" rpy="0 0 0"/>
      <geometry><cylinder radius="0.011" length="0.018"/></geometry>
    </collision>
  </link>
  <joint name="index_flex1" type="revolute">
    <parent link="index_base"/>
    <child link="index_proximal"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.2" upper="1.7" effort="1.5" velocity="10"/>
    <dynamics damping="0.005" friction="0"/>
  </joint>
  <!-- index proximal: frame at its joint, +x along the link -->
  <link name="index_proximal">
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
  <joint name="index_flex2" type="revolute">
    <parent link="index_proximal"/>
    <child link="index_distal"/>
    <origin xyz="0.045 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="1.8" effort="0.8" velocity="10"/>
    <dynamics damping="0.005" friction="0"/>
  </joint>
  <!-- index distal: frame at its joint, +x along the link, tip sphere at x = 0.035 -->
  <link name="index_distal">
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
  <joint name="middle_flex1" type="revolute">
    <parent link="palm"/>
    <child link="middle_proximal"/>
    <origin xyz="0.08 0.015 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.2" upper="1.7" effort="1.5" velocity="10"/>
    <dynamics damping="0.005" friction="0"/>
  </joint>
  <!-- middle proximal: frame at its joint, +x along the link -->
  <link name="middle_proximal">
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
  <joint name="middle_flex2" type="revolute">
    <parent link="middle_proximal"/>
    <child link="middle_distal"/>
    <origin xyz="0.045 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="1.8" effort="0.8" velocity="10"/>
    <dynamics damping="0.005" friction="0"/>
  </joint>
  <!-- middle distal: frame at its joint, +x along the link, tip sphere at x = 0.035 -->
  <link name="middle_distal">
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
  <joint name="ring_flex1" type="revolute">
    <parent link="palm"/>
    <child link="ring_proximal"/>
    <origin xyz="0.08 -0.015 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.2" upper="1.7" effort="1.5" velocity="10"/>
    <dynamics damping="0.005" friction="0"/>
  </joint>
  <!-- ring proximal: frame at its joint, +x along the link -->
  <link name="ring_proximal">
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
  <joint name="ring_flex2" type="revolute">
    <parent link="ring_proximal"/>
    <child link="ring_distal"/>
    <origin xyz="0.045 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="1.8" effort="0.8" velocity="10"/>
    <dynamics damping="0.005" friction="0"/>
  </joint>
  <!-- ring distal: frame at its joint, +x along the link, tip sphere at x = 0.035 -->
  <link name="ring_distal">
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
  <joint name="little_rot" type="revolute">
    <parent link="palm"/>
    <child link="little_base"/>
    <origin xyz="0.08 -0.045 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.9" upper="0.3" effort="1" velocity="10"/>
    <dynamics damping="0.005" friction="0"/>
  </joint>
  <!-- little finger base: rotates about the palm normal -->
  <link name="little_base">
    <inertial>
      <origin xyz="0 0 -0.009" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="1.145e-06" ixy="0" ixz="0" iyy="1.145e-06" iyz="0" izz="1.21e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.009" rpy="0 0 0"/>
      <geometry><cylinder radius="0.011" length="0.018"/></geometry>
      <material name="finger_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.009" rpy="0 0 0"/>
      <geometry><cylinder radius="0.011" length="0.018"/></geometry>
    </collision>
  </link>
  <joint name="little_flex1" type="revolute">
    <parent link="little_base"/>
    <child link="little_proximal"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.2" upper="1.7" effort="1.5" velocity="10"/>
    <dynamics damping="0.005" friction="0"/>
  </joint>
  <!-- little proximal: frame at its joint, +x along the link -->
  <link name="little_proximal">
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
  <joint name="little_flex2" type="revolute">
    <parent link="little_proximal"/>
    <child link="little_distal"/>
    <origin xyz="0.045 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="1.8" effort="0.8" velocity="10"/>
    <dynamics damping="0.005" friction="0"/>
  </joint>
  <!-- little distal: frame at its joint, +x along the link, tip sphere at x = 0.035 -->
  <link name="little_distal">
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
