<?xml version="1.0"?>
<!--
  The RTR manipulator of Section 9 of the paper (Figure 3).

  joint1  revolute about the world z axis             theta_1 [rad]
  joint2  prismatic along z (the column)               theta_2 [m]
  joint3  revolute about the horizontal axis normal     theta_3 [rad]
          to link 2, oriented so that theta_3 > 0 lifts the tool

  Links 2 and 3 are homogeneous thin rods (zero axial moment):
    l2 = 0.9 m, m2 = 20 kg;  l3 = 1.0 m, m3 = 20 kg.
  Nothing else carries mass.  Gravity is along -z (Pinocchio's default).
  The end-effector frame `tool` is the tip of link 3, so that
    p = (cos t1 (l3 cos t3 + l2), sin t1 (l3 cos t3 + l2), l3 sin t3 + t2)
  as in the paper's eq. (59).
  The paper gives no joint limits. These admit its experiments, whose helix takes joint 1
  to 7.1 rad and joint 2 to 6.1 m in 100 s (pfollow reports a run leaving them).
  The collision geometry is the visual one of links 1-3 (the column and the two rods).
-->
<robot name="rtr">
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.1"/></geometry>
      <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
    </visual>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-12.5664" upper="12.5664" effort="500" velocity="3"/>
  </joint>

  <!-- Link 1 is the massless rotating column, as long as joint 2's travel. -->
  <link name="link1">
    <visual>
      <origin xyz="0 0 3" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="10.0"/></geometry>
      <material name="steel"><color rgba="0.7 0.7 0.75 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 3" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="10.0"/></geometry>
    </collision>
  </link>

  <joint name="joint2" type="prismatic">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0" upper="8.0" effort="1000" velocity="1"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.45 0 0" rpy="0 0 0"/>
      <mass value="20"/>
      <!-- thin rod of length 0.9 m along x: Iyy = Izz = m l^2 / 12 -->
      <inertia ixx="0" ixy="0" ixz="0" iyy="1.35" iyz="0" izz="1.35"/>
    </inertial>
    <visual>
      <origin xyz="0.45 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.045" length="0.9"/></geometry>
      <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.45 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.045" length="0.9"/></geometry>
    </collision>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.9 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.1416" upper="3.1416" effort="500" velocity="3"/>
  </joint>

  <link name="link3">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="20"/>
      <!-- thin rod of length 1.0 m along x: Iyy = Izz = m l^2 / 12 -->
      <inertia ixx="0" ixy="0" ixz="0" iyy="1.6666666666666667" iyz="0" izz="1.6666666666666667"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="1.0"/></geometry>
      <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="1.0"/></geometry>
    </collision>
  </link>

  <joint name="tool_joint" type="fixed">
    <parent link="link3"/>
    <child link="tool"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="tool">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="red"><color rgba="0.85 0.1 0.1 1"/></material>
    </visual>
  </link>
</robot>
