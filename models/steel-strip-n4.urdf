<?xml version="1.0"?>
<!-- flexlink model beam: layout midpoint, 4 elements, damping FirstModeRatio(0.01). Edit the properties, not the chain: regenerate with `flexlink model beam`. -->
<robot name="flexlink_beam_midpoint_n4" xmlns:flexlink="urn:flexlink">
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
      <origin xyz="0.0027924018212862832 0 0" rpy="0 0 0"/>
      <mass value="0.1098125"/>
      <inertia ixx="0.0010003279010416637" ixy="0" ixz="0" iyy="0.0010122475122019393" iyz="-0.0000000000000000000000724455218037434" izz="0.0020119212465769362"/>
    </inertial>
    <visual>
      <origin xyz="0.03125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.0625 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_1" type="continuous">
    <parent link="hub"/>
    <child link="segment_1"/>
    <origin xyz="0.0625 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.001312433217831426" friction="0"/>
  </joint>
  <gazebo reference="joint_1">
    <springStiffness>2.6666666666666665</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_1">
    <inertial>
      <origin xyz="0.0625 0 0" rpy="0 0 0"/>
      <mass value="0.019625"/>
      <inertia ixx="0.0000006558020833333334" ixy="0" ixz="0" iyy="0.000026207552083333332" iyz="0" izz="0.00002555502083333333"/>
    </inertial>
    <visual>
      <origin xyz="0.0625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.125 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_2" type="continuous">
    <parent link="segment_1"/>
    <child link="segment_2"/>
    <origin xyz="0.125 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.001312433217831426" friction="0"/>
  </joint>
  <gazebo reference="joint_2">
    <springStiffness>2.6666666666666665</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_2">
    <inertial>
      <origin xyz="0.0625 0 0" rpy="0 0 0"/>
      <mass value="0.019625"/>
      <inertia ixx="0.0000006558020833333334" ixy="0" ixz="0" iyy="0.000026207552083333332" iyz="0" izz="0.00002555502083333333"/>
    </inertial>
    <visual>
      <origin xyz="0.0625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.125 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_3" type="continuous">
    <parent link="segment_2"/>
    <child link="segment_3"/>
    <origin xyz="0.125 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.001312433217831426" friction="0"/>
  </joint>
  <gazebo reference="joint_3">
    <springStiffness>2.6666666666666665</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_3">
    <inertial>
      <origin xyz="0.0625 0 0" rpy="0 0 0"/>
      <mass value="0.019625"/>
      <inertia ixx="0.0000006558020833333334" ixy="0" ixz="0" iyy="0.000026207552083333332" iyz="0" izz="0.00002555502083333333"/>
    </inertial>
    <visual>
      <origin xyz="0.0625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.125 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_4" type="continuous">
    <parent link="segment_3"/>
    <child link="segment_4"/>
    <origin xyz="0.125 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.001312433217831426" friction="0"/>
  </joint>
  <gazebo reference="joint_4">
    <springStiffness>2.6666666666666665</springStiffness>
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
  <joint name="tip_joint" type="fixed">
    <parent link="segment_4"/>
    <child link="tip"/>
    <origin xyz="0.0625 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
