<?xml version="1.0"?>
<!-- A small test arm exercising every supported joint type against Pinocchio: a revolute
     base yaw, a prismatic joint, a continuous joint about an unaligned axis, a revolute
     wrist, a locked revolute branch with a mass on it, full (off-diagonal) inertias and
     placements with rotations. -->
<robot name="rpcr">
  <link name="base"/>
  <link name="l1">
    <inertial><origin xyz="0.01 0.02 0.1" rpy="0.1 0.2 0.3"/><mass value="2.0"/>
      <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.0015" izz="0.01"/></inertial>
  </link>
  <link name="l2">
    <inertial><origin xyz="0.1 0.0 0.01" rpy="0 0 0"/><mass value="1.2"/>
      <inertia ixx="0.004" ixy="0.0002" ixz="0.0001" iyy="0.012" iyz="0" izz="0.011"/></inertial>
  </link>
  <link name="l3">
    <inertial><origin xyz="0.05 0.01 -0.02" rpy="0.3 0 -0.2"/><mass value="0.8"/>
      <inertia ixx="0.003" ixy="-0.0003" ixz="0.0002" iyy="0.004" iyz="0.0001" izz="0.002"/></inertial>
  </link>
  <link name="l4">
    <inertial><origin xyz="0.12 0 0" rpy="0 0 0"/><mass value="0.5"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial>
  </link>
  <link name="branch">
    <inertial><origin xyz="0 0.05 0" rpy="0 0 0"/><mass value="0.3"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0004"/></inertial>
  </link>
  <link name="tip"/>
  <joint name="yaw" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.2"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="50" velocity="3"/>
  </joint>
  <joint name="slide" type="prismatic">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0.05 0 0.3" rpy="0 0.3 0"/><axis xyz="1 0 0"/>
    <limit lower="0.0" upper="0.4" effort="100" velocity="1"/>
  </joint>
  <joint name="turn" type="continuous">
    <parent link="l2"/><child link="l3"/>
    <origin xyz="0.2 0 0" rpy="0.1 0 0"/><axis xyz="0.6 0.8 0"/>
  </joint>
  <joint name="wrist" type="revolute">
    <parent link="l3"/><child link="l4"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="3"/>
  </joint>
  <joint name="fold" type="revolute">
    <parent link="l2"/><child link="branch"/>
    <origin xyz="0 0.05 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="3"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="l4"/><child link="tip"/>
    <origin xyz="0.25 0.02 0" rpy="0 0 0"/>
  </joint>
</robot>
