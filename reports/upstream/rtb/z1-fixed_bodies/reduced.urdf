<?xml version="1.0"?>
<robot name="z1_description">
  <link name="world" />
  <joint name="joint5" type="revolute">
    <origin rpy="0 0 0" xyz="0 0 0" />
    <parent link="world" />
    <child link="link05" />
    <axis xyz="0 0 1" />
    <limit lower="-3" upper="3" effort="1" velocity="1" />
  </joint>
  <link name="link05">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="1" />
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001" />
    </inertial>
  </link>
  <joint name="gripperStator" type="fixed">
    <origin rpy="0 0 0" xyz="0.1 0 0" />
    <parent link="link05" />
    <child link="gripperStator" />
  </joint>
  <link name="gripperStator">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0" />
      <mass value="1" />
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001" />
    </inertial>
  </link>
  <joint name="jointGripper" type="revolute">
    <origin rpy="0 0 0" xyz="0.05 0 0" />
    <parent link="gripperStator" />
    <child link="gripperMover" />
    <axis xyz="0 1 0" />
    <limit lower="-3" upper="3" effort="1" velocity="1" />
  </joint>
  <link name="gripperMover">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0" />
      <mass value="1" />
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0004" />
    </inertial>
  </link>
</robot>
