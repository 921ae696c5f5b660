<?xml version="1.0"?>
<!-- one revolute joint about y; its link "arm" is massless; two 1 kg links are fixed to arm, side by side:
     t1 at (1, 0, 0) and t2 at (0, 0, 1), both children of arm -->
<robot name="two_fixed_siblings">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/>
  </joint>
  <link name="arm"/>
  <joint name="w1" type="fixed">
    <parent link="arm"/><child link="t1"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
  </joint>
  <link name="t1">
    <inertial><origin xyz="0.3 0 0" rpy="0 0 0"/><mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="w2" type="fixed">
    <parent link="arm"/><child link="t2"/>
    <origin xyz="0 0 1" rpy="0 0 0"/>
  </joint>
  <link name="t2">
    <inertial><origin xyz="0.3 0 0" rpy="0 0 0"/><mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
</robot>
