<?xml version="1.0"?>
<!-- The thesis's 4-DOF arm (syncpath.plants.arm4.Arm4 with its default parameters) written
     as URDF. Joint 1 turns about z at the base; joints 2-4 are parallel horizontal axes
     (axis -y, so that a positive angle raises the arm: q2 is the elevation of link 2); at
     q = 0 the links lie along x. Link 1 (the base column) has yaw inertia I1 = 0.01 kg m^2
     about z and its mass stays on the axis; links 2-4 are uniform slender rods along x
     (m l^2 / 12 about y and z, zero about x) of masses 0.5, 0.5, 0.3 kg and lengths
     l2 = l3 = l4 = 0.335 m; d1 = 0.070 m is the height of joint 2; the tool is a point mass
     of 0.1 kg at the end effector. -->
<robot name="arm4">
  <link name="base"/>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.1675 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.004676041666666667" iyz="0" izz="0.004676041666666667"/>
    </inertial>
  </link>
  <link name="link3">
    <inertial>
      <origin xyz="0.1675 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.004676041666666667" iyz="0" izz="0.004676041666666667"/>
    </inertial>
  </link>
  <link name="link4">
    <inertial>
      <origin xyz="0.1675 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.0028056250000000003" iyz="0" izz="0.0028056250000000003"/>
    </inertial>
  </link>
  <link name="tool">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="q1" type="continuous">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    
  </joint>
  <joint name="q2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    
  </joint>
  <joint name="q3" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.335 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    
  </joint>
  <joint name="q4" type="continuous">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.335 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="link4"/>
    <child link="tool"/>
    <origin xyz="0.335 0 0" rpy="0 0 0"/>
  </joint>
</robot>
