<?xml version="1.0"?>
<!-- The paper's single degree-of-freedom robot (Section 5.1, Table 1, Figure 1):
     one revolute joint at the origin, a massless link of length l = 0.5 m with
     its mass m = 0.25 kg concentrated at the end. The paper's plane (e1, e2)
     is the URDF x-z plane: e1 = x, e2 = z (up, gravity -g e2 = world gravity
     (0, 0, -9.81)), e3 = e1 x e2 = -y. The joint axis is e3, i.e. (0, -1, 0),
     so that theta = 0 is the horizontal arm along +x and positive theta lifts it. -->
<robot name="paper_1dof">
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
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
</robot>
