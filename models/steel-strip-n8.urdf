<?xml version="1.0"?>
<!-- flexlink model beam: layout midpoint, 8 elements, damping FirstModeRatio(0.01). Edit the properties, not the chain: regenerate with `flexlink model beam`. -->
<robot name="flexlink_beam_midpoint_n8" xmlns:flexlink="urn:flexlink">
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
      <origin xyz="0.0007307491808162048 0 0" rpy="0 0 0"/>
      <mass value="0.10490625"/>
      <inertia ixx="0.001000163950520839" ixy="0" ixz="0" iyy="0.001001704608908822" iyz="-0.0000000000000000000000362227609018717" izz="0.002001541476096327"/>
    </inertial>
    <visual>
      <origin xyz="0.015625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03125 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_1" type="continuous">
    <parent link="hub"/>
    <child link="segment_1"/>
    <origin xyz="0.03125 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.002639468314262877" friction="0"/>
  </joint>
  <gazebo reference="joint_1">
    <springStiffness>5.333333333333333</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_1">
    <inertial>
      <origin xyz="0.03125 0 0" rpy="0 0 0"/>
      <mass value="0.0098125"/>
      <inertia ixx="0.0000003279010416666667" ixy="0" ixz="0" iyy="0.000003521256510416666" iyz="0" izz="0.0000031949908854166663"/>
    </inertial>
    <visual>
      <origin xyz="0.03125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.0625 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_2" type="continuous">
    <parent link="segment_1"/>
    <child link="segment_2"/>
    <origin xyz="0.0625 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.002639468314262877" friction="0"/>
  </joint>
  <gazebo reference="joint_2">
    <springStiffness>5.333333333333333</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_2">
    <inertial>
      <origin xyz="0.03125 0 0" rpy="0 0 0"/>
      <mass value="0.0098125"/>
      <inertia ixx="0.0000003279010416666667" ixy="0" ixz="0" iyy="0.000003521256510416666" iyz="0" izz="0.0000031949908854166663"/>
    </inertial>
    <visual>
      <origin xyz="0.03125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.0625 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_3" type="continuous">
    <parent link="segment_2"/>
    <child link="segment_3"/>
    <origin xyz="0.0625 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.002639468314262877" friction="0"/>
  </joint>
  <gazebo reference="joint_3">
    <springStiffness>5.333333333333333</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_3">
    <inertial>
      <origin xyz="0.03125 0 0" rpy="0 0 0"/>
      <mass value="0.0098125"/>
      <inertia ixx="0.0000003279010416666667" ixy="0" ixz="0" iyy="0.000003521256510416666" iyz="0" izz="0.0000031949908854166663"/>
    </inertial>
    <visual>
      <origin xyz="0.03125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.0625 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_4" type="continuous">
    <parent link="segment_3"/>
    <child link="segment_4"/>
    <origin xyz="0.0625 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.002639468314262877" friction="0"/>
  </joint>
  <gazebo reference="joint_4">
    <springStiffness>5.333333333333333</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_4">
    <inertial>
      <origin xyz="0.03125 0 0" rpy="0 0 0"/>
      <mass value="0.0098125"/>
      <inertia ixx="0.0000003279010416666667" ixy="0" ixz="0" iyy="0.000003521256510416666" iyz="0" izz="0.0000031949908854166663"/>
    </inertial>
    <visual>
      <origin xyz="0.03125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.0625 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_5" type="continuous">
    <parent link="segment_4"/>
    <child link="segment_5"/>
    <origin xyz="0.0625 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.002639468314262877" friction="0"/>
  </joint>
  <gazebo reference="joint_5">
    <springStiffness>5.333333333333333</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_5">
    <inertial>
      <origin xyz="0.03125 0 0" rpy="0 0 0"/>
      <mass value="0.0098125"/>
      <inertia ixx="0.0000003279010416666667" ixy="0" ixz="0" iyy="0.000003521256510416666" iyz="0" izz="0.0000031949908854166663"/>
    </inertial>
    <visual>
      <origin xyz="0.03125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.0625 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_6" type="continuous">
    <parent link="segment_5"/>
    <child link="segment_6"/>
    <origin xyz="0.0625 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.002639468314262877" friction="0"/>
  </joint>
  <gazebo reference="joint_6">
    <springStiffness>5.333333333333333</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_6">
    <inertial>
      <origin xyz="0.03125 0 0" rpy="0 0 0"/>
      <mass value="0.0098125"/>
      <inertia ixx="0.0000003279010416666667" ixy="0" ixz="0" iyy="0.000003521256510416666" iyz="0" izz="0.0000031949908854166663"/>
    </inertial>
    <visual>
      <origin xyz="0.03125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.0625 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_7" type="continuous">
    <parent link="segment_6"/>
    <child link="segment_7"/>
    <origin xyz="0.0625 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.002639468314262877" friction="0"/>
  </joint>
  <gazebo reference="joint_7">
    <springStiffness>5.333333333333333</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_7">
    <inertial>
      <origin xyz="0.03125 0 0" rpy="0 0 0"/>
      <mass value="0.0098125"/>
      <inertia ixx="0.0000003279010416666667" ixy="0" ixz="0" iyy="0.000003521256510416666" iyz="0" izz="0.0000031949908854166663"/>
    </inertial>
    <visual>
      <origin xyz="0.03125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.0625 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_8" type="continuous">
    <parent link="segment_7"/>
    <child link="segment_8"/>
    <origin xyz="0.0625 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.002639468314262877" friction="0"/>
  </joint>
  <gazebo reference="joint_8">
    <springStiffness>5.333333333333333</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_8">
    <inertial>
      <origin xyz="0.015625 0 0" rpy="0 0 0"/>
      <mass value="0.00490625"/>
      <inertia ixx="0.00000016395052083333334" ixy="0" ixz="0" iyy="0.0000005628133138020833" iyz="0" izz="0.00000039968050130208335"/>
    </inertial>
    <visual>
      <origin xyz="0.015625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03125 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="segment_8"/>
    <child link="tip"/>
    <origin xyz="0.03125 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
