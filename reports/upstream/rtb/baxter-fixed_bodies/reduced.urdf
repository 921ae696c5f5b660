<?xml version="1.0"?>
<robot name="baxter">
  <link name="base" />
  <link name="left_lower_forearm">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="1" />
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01" />
    </inertial>
  </link>
  <link name="left_hand_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="1" />
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0001" />
    </inertial>
  </link>
  <joint name="left_w1" type="revolute">
    <origin rpy="0 0 0" xyz="0 0 0" />
    <axis xyz="0 0 1" />
    <parent link="base" />
    <child link="left_lower_forearm" />
    <limit lower="-3" upper="3" effort="1" velocity="1" />
  </joint>
  <joint name="left_hand_joint" type="fixed">
    <origin rpy="1.5707963267948966 0 0" xyz="0 0 0" />
    <parent link="left_lower_forearm" />
    <child link="left_hand_link" />
  </joint>
  <link name="l_gripper_r_finger">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0" />
      <mass value="1" />
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01" />
    </inertial>
  </link>
  <joint name="l_gripper_r_finger_joint" type="prismatic">
    <origin rpy="0 0 0" xyz="0 0 0" />
    <axis xyz="0 1 0" />
    <parent link="left_hand_link" />
    <child link="l_gripper_r_finger" />
    <limit lower="-3" upper="3" effort="1" velocity="1" />
  </joint>
</robot>
