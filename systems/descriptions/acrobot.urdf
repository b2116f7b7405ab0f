<?xml version="1.0"?>
<!--
  The acrobot of acrobot.toml as a URDF (read by acrobot-urdf.toml).

  Spong's acrobot with the parameters of Drake's AcrobotPlant (drake/examples/acrobot,
  acrobot_params.h): m1 = m2 = 1 kg, l1 = 1 m, l2 = 2 m, lc1 = 0.5 m, lc2 = 1 m,
  Ic1 = 0.083 kg m^2, Ic2 = 0.33 kg m^2 about the centres of mass, g = 9.81 m/s^2.

  Frames: world x horizontal, z up; the links lie along +x at joint zero, and both joints
  turn about -y, so a positive angle lifts a link from +x towards +z (counterclockwise seen
  from -y). This is acrobot.toml's convention: shoulder = the angle of link 1 from the
  horizontal, elbow = the angle of link 2 relative to link 1; upright at shoulder = pi/2,
  elbow = 0. The links are thin rods along x: the inertia about their own axis (ixx) is 0,
  and only iyy (about the joint axes) enters the dynamics. Written for this project from
  the parameters above.
-->
<robot name="acrobot">
  <link name="base"/>
  <link name="upper">
    <inertial>
      <origin xyz="0.5 0 0"/>
      <mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.083" iyz="0" izz="0.083"/>
    </inertial>
  </link>
  <link name="lower">
    <inertial>
      <origin xyz="1 0 0"/>
      <mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.33" iyz="0" izz="0.33"/>
    </inertial>
  </link>
  <joint name="shoulder" type="continuous">
    <parent link="base"/>
    <child link="upper"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 -1 0"/>
  </joint>
  <joint name="elbow" type="continuous">
    <parent link="upper"/>
    <child link="lower"/>
    <origin xyz="1 0 0"/>
    <axis xyz="0 -1 0"/>
  </joint>
</robot>
