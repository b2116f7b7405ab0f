<?xml version="1.0"?>
<!-- A small spatial chain for the import test: a tilted axis, rpy origins, a fixed joint,
     inertial rpy and off-diagonal inertias. Not a physical robot. -->
<robot name="tilted">
  <link name="world"/>
  <link name="arm">
    <inertial>
      <origin xyz="0.05 -0.02 0.2" rpy="0.1 0 0"/>
      <mass value="1.3"/>
      <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.003" izz="0.015"/>
    </inertial>
  </link>
  <link name="paddle">
    <inertial>
      <origin xyz="0.1 0 -0.25"/>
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
  <joint name="yaw" type="revolute">
    <parent link="world"/>
    <child link="arm"/>
    <origin xyz="0 0 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/>
  </joint>
  <joint name="tilt" type="continuous">
    <parent link="arm"/>
    <child link="paddle"/>
    <origin xyz="0.1 0.2 -0.3" rpy="0.3 0 0"/>
    <axis xyz="0 0.6 0.8"/>
  </joint>
  <joint name="mount" type="fixed">
    <parent link="paddle"/>
    <child link="weight"/>
    <origin xyz="0.2 0 -0.5" rpy="0 0 0.5"/>
  </joint>
</robot>
