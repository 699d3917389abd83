<?xml version="1.0"?>
<!-- flexlink model beam: layout midpoint, 1 elements, damping FirstModeRatio(0.01). Edit the properties, not the chain: regenerate with `flexlink model beam`. -->
<robot name="flexlink_beam_midpoint_n1" xmlns:flexlink="urn:flexlink">
  <flexlink:beam length_m="0.5" width_m="0.02" thickness_m="0.001" density_kgpm3="7850" youngs_modulus_pa="200000000000" hub_inertia_kgm2="0.002" tip_mass_kg="0" tip_inertia_kgm2="0"/>
  <link name="base"/>
  <joint name="hub_joint" type="continuous">
    <parent link="base"/>
    <child link="hub"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="hub">
    <inertial>
      <origin xyz="0.035233393177737875 0 0" rpy="0 0 0"/>
      <mass value="0.13925"/>
      <inertia ixx="0.0010013116041666665" ixy="0" ixz="0" iyy="0.0016461528313883903" iyz="-0.0000000000000000000002897820872149668" izz="0.00264484776888839"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.25 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_1" type="continuous">
    <parent link="hub"/>
    <child link="segment_1"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.0002959534064756974" friction="0"/>
  </joint>
  <gazebo reference="joint_1">
    <springStiffness>0.6666666666666666</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_1">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="0.03925"/>
      <inertia ixx="0.0000013116041666666667" ixy="0" ixz="0" iyy="0.00020573541666666666" iyz="0" izz="0.0002044303541666667"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.25 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="segment_1"/>
    <child link="tip"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
