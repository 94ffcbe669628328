<?xml version="1.0"?>
<!-- Deliberately broken XML for loader tests: the <link> element is never closed and the
     joint tag is truncated. -->
<robot name="malformed">
  <link name="palm">
    <inertial>
      <mass value="0.25"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/>
    </inertial>
  <joint name="middle_flex1" type="revolute"
    <parent link="palm"/>
</robot>
