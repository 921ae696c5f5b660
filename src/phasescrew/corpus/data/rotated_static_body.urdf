<?xml version="1.0"?>
<!-- j1 (z) -> arm -> fixed joint weld, rolled by 0.8 rad about x -> pad (2 kg, inertia 0.2, 0.3, 0.4 in its own frame) -> j2 (y) -> tip: fusing pad into arm must rotate pad's inertia by the weld's rotation -->
<robot name="rotated_static_body">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/>
  </joint>
  <link name="arm">
    <inertial><origin xyz="0.5 0 0" rpy="0 0 0"/><mass value="1"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.07"/></inertial>
  </link>
  <joint name="weld" type="fixed">
    <parent link="arm"/><child link="pad"/>
    <origin xyz="1 0 0" rpy="0.8 0 0"/>
  </joint>
  <link name="pad">
    <inertial><origin xyz="0.2 0 0" rpy="0 0 0"/><mass value="2"/>
      <inertia ixx="0.2" ixy="0" ixz="0" iyy="0.3" iyz="0" izz="0.4"/></inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="pad"/><child link="tip"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/>
  </joint>
  <link name="tip">
    <inertial><origin xyz="0.5 0 0" rpy="0 0 0"/><mass value="1"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.07"/></inertial>
  </link>
</robot>
