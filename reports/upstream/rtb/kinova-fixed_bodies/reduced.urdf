<?xml version="1.0"?>
<robot name="kinova">
  <link name="base" />
  <link name="j2s6s200_link_6">
    <inertial>
      <mass value="1" />
      <origin xyz="0 0 0" />
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001" />
    </inertial>
  </link>
  <joint name="j2s6s200_joint_6" type="continuous">
    <parent link="base" />
    <child link="j2s6s200_link_6" />
    <axis xyz="0 0 1" />
    <origin rpy="0 0 0" xyz="0 0 0" />
  </joint>
  <link name="j2s6s200_end_effector">
    <inertial>
      <mass value="1" />
      <origin rpy="0 0 0" xyz="0 0 0" />
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0" />
    </inertial>
  </link>
  <joint name="j2s6s200_joint_end_effector" type="fixed">
    <parent link="j2s6s200_link_6" />
    <child link="j2s6s200_end_effector" />
    <origin rpy="0 1.5707963267948966 0" xyz="0 0 0" />
  </joint>
  <link name="j2s6s200_link_finger_1">
    <inertial>
      <mass value="1" />
      <origin xyz="0 0 0" />
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-07" />
    </inertial>
  </link>
  <joint name="j2s6s200_joint_finger_1" type="fixed">
    <parent link="j2s6s200_link_6" />
    <child link="j2s6s200_link_finger_1" />
    <origin rpy="0 0 0" xyz="0 0 0" />
  </joint>
</robot>
