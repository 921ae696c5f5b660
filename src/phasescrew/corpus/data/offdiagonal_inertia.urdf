<?xml version="1.0"?>
<!-- two revolute joints (z, then y); both links have an inertia with products of inertia (off-diagonal terms), inertial frames not rotated -->
<robot name="offdiagonal_inertia">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/>
  </joint>
  <link name="arm">
    <inertial><origin xyz="0.5 0 0" rpy="0 0 0"/><mass value="1"/>
      <inertia ixx="0.2" ixy="0.013" ixz="-0.021" iyy="0.3" iyz="0.007" izz="0.4"/></inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="arm"/><child link="tip"/>
    <origin xyz="1 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/>
  </joint>
  <link name="tip">
    <inertial><origin xyz="0.5 0 0" rpy="0 0 0"/><mass value="1"/>
      <inertia ixx="0.2" ixy="0.013" ixz="-0.021" iyy="0.3" iyz="0.007" izz="0.4"/></inertial>
  </link>
</robot>
