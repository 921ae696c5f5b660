<?xml version="1.0"?>
<robot name="fingeredu">
  <link name="base_link" />
  <link name="finger_upper_link">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0" />
      <mass value="1" />
      <inertia ixx="1e-05" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001" />
    </inertial>
  </link>
  <link name="finger_middle_link">
    <inertial>
      <origin rpy="0 0 0" xyz="0 -0.02 -0.08" />
      <mass value="1" />
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="1e-05" />
    </inertial>
  </link>
  <joint name="finger_base_to_upper_joint" type="revolute">
    <parent link="base_link" />
    <child link="finger_upper_link" />
    <axis xyz="-1 0 0" />
    <origin rpy="0 0 0" xyz="0 0 0" />
    <limit lower="-3" upper="3" effort="1" velocity="1" />
  </joint>
  <joint name="finger_upper_to_middle_joint" type="revolute">
    <parent link="finger_upper_link" />
    <child link="finger_middle_link" />
    <axis xyz="0 1 0" />
    <origin rpy="0 0 0" xyz="0 0 0" />
    <limit lower="-3" upper="3" effort="1" velocity="1" />
  </joint>
</robot>
