<?xml version="1.0"?>
<!-- The paper's two-link planar manipulator (Section 5.2, Table 3, Figure 3):
     l1 = l2 = 2 m, m1 = m2 = 0.25 kg, each mass concentrated at the end of its
     link (point masses: zero rotational inertia). The paper's plane (e1, e2) is
     the URDF x-z plane: e1 = x, e2 = z (up), e3 = -y; both joint axes are e3 =
     (0, -1, 0). theta = (0, 0) is the arm stretched horizontally along +x;
     positive angles lift it (counter-clockwise in the paper's figure). -->
<robot name="paper_2dof">
  <link name="base"/>
  <joint name="theta1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="100" velocity="100"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="2 0 0" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="theta2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="2 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="100" velocity="100"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="2 0 0" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
</robot>
