<?xml version="1.0"?>
<!-- one revolute joint about z; the link's inertia is diagonal (0.2, 0.3, 0.4) in an inertial frame rolled by 1 rad
     about x, so about the joint axis it is 0.4 cos^2(1) + 0.3 sin^2(1) (plus m d^2), not 0.3 -->
<robot name="inertial_rpy">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/>
  </joint>
  <link name="arm">
    <inertial><origin xyz="0.5 0 0" rpy="1 0 0"/><mass value="1"/>
      <inertia ixx="0.2" ixy="0" ixz="0" iyy="0.3" iyz="0" izz="0.4"/></inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="arm"/><child link="tip"/>
    <origin xyz="1 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/>
  </joint>
  <link name="tip">
    <inertial><origin xyz="0.5 0 0" rpy="0 0.5 0"/><mass value="1"/>
      <inertia ixx="0.2" ixy="0" ixz="0" iyy="0.3" iyz="0" izz="0.4"/></inertial>
  </link>
</robot>
