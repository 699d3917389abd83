<?xml version="1.0"?>
<!-- flexlink model beam: layout midpoint, 16 elements, damping FirstModeRatio(0.01). Edit the properties, not the chain: regenerate with `flexlink model beam`. -->
<robot name="flexlink_beam_midpoint_n16" xmlns:flexlink="urn:flexlink">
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
      <origin xyz="0.00018706153728839406 0 0" rpy="0 0 0"/>
      <mass value="0.10245312500000002"/>
      <inertia ixx="0.0010000501133832127" ixy="0" ixz="0" iyy="0.0010002778216149943" iyz="-0.000000000000000000000011036622462289045" izz="0.0020002281170864236"/>
    </inertial>
    <visual>
      <origin xyz="0.0078125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.015625 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_1" type="continuous">
    <parent link="hub"/>
    <child link="segment_1"/>
    <origin xyz="0.015625 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.005286721628368058" friction="0"/>
  </joint>
  <gazebo reference="joint_1">
    <springStiffness>10.666666666666666</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_1">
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
  <joint name="joint_2" type="continuous">
    <parent link="segment_1"/>
    <child link="segment_2"/>
    <origin xyz="0.03125 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.005286721628368058" friction="0"/>
  </joint>
  <gazebo reference="joint_2">
    <springStiffness>10.666666666666666</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_2">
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
  <joint name="joint_3" type="continuous">
    <parent link="segment_2"/>
    <child link="segment_3"/>
    <origin xyz="0.03125 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.005286721628368058" friction="0"/>
  </joint>
  <gazebo reference="joint_3">
    <springStiffness>10.666666666666666</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_3">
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
  <joint name="joint_4" type="continuous">
    <parent link="segment_3"/>
    <child link="segment_4"/>
    <origin xyz="0.03125 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.005286721628368058" friction="0"/>
  </joint>
  <gazebo reference="joint_4">
    <springStiffness>10.666666666666666</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_4">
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
  <joint name="joint_5" type="continuous">
    <parent link="segment_4"/>
    <child link="segment_5"/>
    <origin xyz="0.03125 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.005286721628368058" friction="0"/>
  </joint>
  <gazebo reference="joint_5">
    <springStiffness>10.666666666666666</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_5">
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
  <joint name="joint_6" type="continuous">
    <parent link="segment_5"/>
    <child link="segment_6"/>
    <origin xyz="0.03125 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.005286721628368058" friction="0"/>
  </joint>
  <gazebo reference="joint_6">
    <springStiffness>10.666666666666666</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_6">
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
  <joint name="joint_7" type="continuous">
    <parent link="segment_6"/>
    <child link="segment_7"/>
    <origin xyz="0.03125 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.005286721628368058" friction="0"/>
  </joint>
  <gazebo reference="joint_7">
    <springStiffness>10.666666666666666</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_7">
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
  <joint name="joint_8" type="continuous">
    <parent link="segment_7"/>
    <child link="segment_8"/>
    <origin xyz="0.03125 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.005286721628368058" friction="0"/>
  </joint>
  <gazebo reference="joint_8">
    <springStiffness>10.666666666666666</springStiffness>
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
  <joint name="joint_9" type="continuous">
    <parent link="segment_8"/>
    <child link="segment_9"/>
    <origin xyz="0.03125 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.005286721628368058" friction="0"/>
  </joint>
  <gazebo reference="joint_9">
    <springStiffness>10.666666666666666</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_9">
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
  <joint name="joint_10" type="continuous">
    <parent link="segment_9"/>
    <child link="segment_10"/>
    <origin xyz="0.03125 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.005286721628368058" friction="0"/>
  </joint>
  <gazebo reference="joint_10">
    <springStiffness>10.666666666666666</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_10">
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
  <joint name="joint_11" type="continuous">
    <parent link="segment_10"/>
    <child link="segment_11"/>
    <origin xyz="0.03125 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.005286721628368058" friction="0"/>
  </joint>
  <gazebo reference="joint_11">
    <springStiffness>10.666666666666666</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_11">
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
  <joint name="joint_12" type="continuous">
    <parent link="segment_11"/>
    <child link="segment_12"/>
    <origin xyz="0.03125 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.005286721628368058" friction="0"/>
  </joint>
  <gazebo reference="joint_12">
    <springStiffness>10.666666666666666</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_12">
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
  <joint name="joint_13" type="continuous">
    <parent link="segment_12"/>
    <child link="segment_13"/>
    <origin xyz="0.03125 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.005286721628368058" friction="0"/>
  </joint>
  <gazebo reference="joint_13">
    <springStiffness>10.666666666666666</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_13">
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
  <joint name="joint_14" type="continuous">
    <parent link="segment_13"/>
    <child link="segment_14"/>
    <origin xyz="0.03125 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.005286721628368058" friction="0"/>
  </joint>
  <gazebo reference="joint_14">
    <springStiffness>10.666666666666666</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_14">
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
  <joint name="joint_15" type="continuous">
    <parent link="segment_14"/>
    <child link="segment_15"/>
    <origin xyz="0.03125 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.005286721628368058" friction="0"/>
  </joint>
  <gazebo reference="joint_15">
    <springStiffness>10.666666666666666</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_15">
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
  <joint name="joint_16" type="continuous">
    <parent link="segment_15"/>
    <child link="segment_16"/>
    <origin xyz="0.03125 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.005286721628368058" friction="0"/>
  </joint>
  <gazebo reference="joint_16">
    <springStiffness>10.666666666666666</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_16">
    <inertial>
      <origin xyz="0.0078125 0 0" rpy="0 0 0"/>
      <mass value="0.002453125"/>
      <inertia ixx="0.00000008197526041666667" ixy="0" ixz="0" iyy="0.00000013167978922526042" iyz="0" izz="0.00000005011338297526041"/>
    </inertial>
    <visual>
      <origin xyz="0.0078125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.015625 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="segment_16"/>
    <child link="tip"/>
    <origin xyz="0.015625 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
