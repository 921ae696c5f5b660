<?xml version="1.0"?>
<robot name="panda">
  <link name="panda_link0" />
  <link name="panda_link6">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0" />
      <mass value="1" />
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01" />
    </inertial>
  </link>
  <joint name="panda_joint6" type="revolute">
    <origin rpy="0 0 0" xyz="0 0 0" />
    <parent link="panda_link0" />
    <child link="panda_link6" />
    <axis xyz="0 0 1" />
    <limit lower="-3" upper="3" effort="1" velocity="1" />
  </joint>
  <link name="panda_link7">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="1" />
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01" />
    </inertial>
  </link>
  <joint name="panda_joint7" type="revolute">
    <origin rpy="1.5707963267948966 0 0" xyz="0 0 0" />
    <parent link="panda_link6" />
    <child link="panda_link7" />
    <axis xyz="0 0 1" />
    <limit lower="-3" upper="3" effort="1" velocity="1" />
  </joint>
  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link7" />
    <child link="panda_hand" />
    <origin rpy="0 0 -1.5707963267948966" xyz="0 0 0" />
  </joint>
  <link name="panda_hand">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="1" />
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001" />
    </inertial>
  </link>
  <link name="panda_rightfinger">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0" />
      <mass value="1" />
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06" />
    </inertial>
  </link>
  <joint name="panda_finger_joint2" type="prismatic">
    <parent link="panda_hand" />
    <child link="panda_rightfinger" />
    <origin rpy="0 0 0" xyz="0 0 0.06" />
    <axis xyz="0 -1 0" />
    <limit lower="-3" upper="3" effort="1" velocity="1" />
  </joint>
</robot>
