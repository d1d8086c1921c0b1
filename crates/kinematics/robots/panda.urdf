<?xml version="1.0"?>
<!--
  Franka Emika Panda, written from its published modified-DH (Craig) parameters:
    a     = 0, 0, 0, 0.0825, -0.0825, 0, 0.088 m
    d     = 0.333, 0, 0.316, 0, 0.384, 0, 0 m
    alpha = 0, -pi/2, pi/2, pi/2, -pi/2, pi/2, pi/2 rad
    flange d = 0.107 m (panda_link8)
  and its published joint position and velocity limits. Each joint origin is
  RotX(alpha_{i-1}) TransX(a_{i-1}) TransZ(d_i): xyz = (a, -sin(alpha) d, cos(alpha) d), rpy = (alpha, 0, 0).
  Masses are approximate; inertias are those of solid cylinders matching the collision shapes
  (coarse cylinders, not the vendor meshes). Used to compare IK solvers on a well-known robot.
-->
<robot name="panda">
  <link name="panda_link0">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0.000000 0.000000 0.000000"/>
      <mass value="2.9"/>
      <inertia ixx="0.0122767" ixy="0" ixz="0" iyy="0.0122767" iyz="0" izz="0.00522"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.1" rpy="0.000000 0.000000 0.000000"/>
      <geometry><cylinder radius="0.06" length="0.2"/></geometry>
    </collision>
  </link>
  <link name="panda_link1">
    <inertial>
      <origin xyz="0 0 -0.12" rpy="0.000000 0.000000 0.000000"/>
      <mass value="2.7"/>
      <inertia ixx="0.00972" ixy="0" ixz="0" iyy="0.00972" iyz="0" izz="0.00486"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.12" rpy="0.000000 0.000000 0.000000"/>
      <geometry><cylinder radius="0.06" length="0.18"/></geometry>
    </collision>
  </link>
  <link name="panda_link2">
    <inertial>
      <origin xyz="0 -0.05 0" rpy="1.570796 0.000000 0.000000"/>
      <mass value="2.7"/>
      <inertia ixx="0.00567" ixy="0" ixz="0" iyy="0.00567" iyz="0" izz="0.00486"/>
    </inertial>
    <collision>
      <origin xyz="0 -0.05 0" rpy="1.570796 0.000000 0.000000"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
    </collision>
  </link>
  <link name="panda_link3">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0.000000 0.000000 0.000000"/>
      <mass value="2.4"/>
      <inertia ixx="0.00728" ixy="0" ixz="0" iyy="0.00728" iyz="0" izz="0.00432"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.1" rpy="0.000000 0.000000 0.000000"/>
      <geometry><cylinder radius="0.06" length="0.16"/></geometry>
    </collision>
  </link>
  <link name="panda_link4">
    <inertial>
      <origin xyz="-0.04 0.05 0" rpy="1.570796 0.000000 0.000000"/>
      <mass value="2.4"/>
      <inertia ixx="0.00504" ixy="0" ixz="0" iyy="0.00504" iyz="0" izz="0.00432"/>
    </inertial>
    <collision>
      <origin xyz="-0.04 0.05 0" rpy="1.570796 0.000000 0.000000"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
    </collision>
  </link>
  <link name="panda_link5">
    <inertial>
      <origin xyz="0 0.03 -0.14" rpy="0.000000 0.000000 0.000000"/>
      <mass value="2.9"/>
      <inertia ixx="0.0122767" ixy="0" ixz="0" iyy="0.0122767" iyz="0" izz="0.00522"/>
    </inertial>
    <collision>
      <origin xyz="0 0.03 -0.14" rpy="0.000000 0.000000 0.000000"/>
      <geometry><cylinder radius="0.06" length="0.2"/></geometry>
    </collision>
  </link>
  <link name="panda_link6">
    <inertial>
      <origin xyz="0.04 0 0" rpy="0.000000 1.570796 0.000000"/>
      <mass value="1.5"/>
      <inertia ixx="0.0021875" ixy="0" ixz="0" iyy="0.0021875" iyz="0" izz="0.001875"/>
    </inertial>
    <collision>
      <origin xyz="0.04 0 0" rpy="0.000000 1.570796 0.000000"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
    </collision>
  </link>
  <link name="panda_link7">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0.000000 0.000000 0.000000"/>
      <mass value="0.7"/>
      <inertia ixx="0.000653333" ixy="0" ixz="0" iyy="0.000653333" iyz="0" izz="0.00056"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.04" rpy="0.000000 0.000000 0.000000"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
    </collision>
  </link>
  <link name="panda_link8">
    <inertial>
      <origin xyz="0 0 0.005" rpy="0.000000 0.000000 0.000000"/>
      <mass value="0.2"/>
      <inertia ixx="8.16667e-05" ixy="0" ixz="0" iyy="8.16667e-05" iyz="0" izz="0.00016"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.005" rpy="0.000000 0.000000 0.000000"/>
      <geometry><cylinder radius="0.04" length="0.01"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.175"/>
  </joint>
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87" velocity="2.175"/>
  </joint>
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" effort="12" velocity="2.61"/>
  </joint>
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
</robot>
