<?xml version="1.0"?>
<robot name="UF_ROBOT">
  <link name="world" />
  <link name="link7">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0" />
      <mass value="1" />
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001" />
    </inertial>
  </link>
  <joint name="joint7" type="revolute">
    <origin rpy="0 0 0" xyz="0 0 0" />
    <parent link="world" />
    <child link="link7" />
    <axis xyz="0 0 1" />
    <limit lower="-3" upper="3" effort="1" velocity="1" />
  </joint>
  <link name="link_eef" />
  <joint name="joint_eef" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0" />
    <parent link="link7" />
    <child link="link_eef" />
  </joint>
</robot>
