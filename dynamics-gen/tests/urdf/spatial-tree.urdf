<?xml version="1.0"?>
<!-- A spatial branching tree for checking the symbolic path against CRBA/RNEA: tilted and
     unnormalized axes, rpy origins, a fixed joint, a prismatic joint, inertial frames with
     rpy and off-diagonal inertias. Not a physical robot. -->
<robot name="spatial_tree">
  <link name="world"/>
  <link name="arm">
    <inertial>
      <origin xyz="0.05 -0.02 0.2" rpy="0.1 0.2 0.3"/>
      <mass value="1.3"/>
      <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.003" izz="0.015"/>
    </inertial>
  </link>
  <link name="carriage">
    <inertial>
      <origin xyz="0.01 0.02 -0.03"/>
      <mass value="0.4"/>
      <inertia ixx="0.004" ixy="0.0005" ixz="0" iyy="0.005" iyz="-0.0004" izz="0.006"/>
    </inertial>
  </link>
  <link name="paddle">
    <inertial>
      <origin xyz="0.1 0 -0.25" rpy="-0.3 0 0.5"/>
      <mass value="0.7"/>
      <inertia ixx="0.011" ixy="-0.002" ixz="0.001" iyy="0.009" iyz="0.0015" izz="0.004"/>
    </inertial>
  </link>
  <link name="weight">
    <inertial>
      <origin xyz="0 0.05 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.0015"/>
    </inertial>
  </link>
  <link name="hand">
    <inertial>
      <origin xyz="0.02 0.03 0.04" rpy="0 0.4 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.0007" ixy="0.0001" ixz="0.0002" iyy="0.0009" iyz="-0.0001" izz="0.0005"/>
    </inertial>
  </link>
  <joint name="base_yaw" type="revolute">
    <parent link="world"/>
    <child link="arm"/>
    <origin xyz="0 0 0.3" rpy="0 0 0.2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/>
  </joint>
  <joint name="slide" type="prismatic">
    <parent link="arm"/>
    <child link="carriage"/>
    <origin xyz="0.1 0 0.4" rpy="0.1 -0.2 0.3"/>
    <axis xyz="1 0 0.5"/>
    <limit lower="-0.5" upper="0.5" effort="10" velocity="1"/>
  </joint>
  <joint name="tilt" type="continuous">
    <parent link="arm"/>
    <child link="paddle"/>
    <origin xyz="0.1 0.2 -0.3" rpy="0.3 0.2 -0.1"/>
    <axis xyz="0 0.6 0.8"/>
  </joint>
  <joint name="mount" type="fixed">
    <parent link="paddle"/>
    <child link="weight"/>
    <origin xyz="0.2 0 -0.5" rpy="1.5707963267948966 0 0"/>
  </joint>
  <joint name="wrist" type="continuous">
    <parent link="weight"/>
    <child link="hand"/>
    <origin xyz="0 0.1 0"/>
    <axis xyz="1 1 0"/>
  </joint>
</robot>
