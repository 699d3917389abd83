<?xml version="1.0"?>
<!-- flexlink model beam: layout midpoint, 16 elements, damping FirstModeRatio(0.012). Edit the properties, not the chain: regenerate with `flexlink model beam`. -->
<robot name="flexlink_beam_midpoint_n16" xmlns:flexlink="urn:flexlink">
  <flexlink:beam length_m="0.34179" width_m="0.02" thickness_m="0.001" density_kgpm3="7850" youngs_modulus_pa="200000000000" hub_inertia_kgm2="0.018014" tip_mass_kg="0" tip_inertia_kgm2="0"/>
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
      <origin xyz="0.00008807772265318384 0 0" rpy="0 0 0"/>
      <mass value="0.1016769071875"/>
      <inertia ixx="0.009007016081878925" ixy="0" ixz="0" iyy="0.009007103074281054" iyz="0" izz="0.01801411887667545"/>
    </inertial>
    <visual>
      <origin xyz="0.00534046875 0 0" rpy="0 0 0"/>
      <geometry><box size="0.0106809375 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_1" type="continuous">
    <parent link="hub"/>
    <child link="segment_1"/>
    <origin xyz="0.0106809375 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.008090115681499532" friction="0"/>
  </joint>
  <gazebo reference="joint_1">
    <springStiffness>15.604123389605704</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_1">
    <inertial>
      <origin xyz="0.0106809375 0 0" rpy="0 0 0"/>
      <mass value="0.0033538143749999995"/>
      <inertia ixx="0.00000011207329703124998" ixy="0" ixz="0" iyy="0.0000002393309057825158" iyz="0" izz="0.00000012781657781376585"/>
    </inertial>
    <visual>
      <origin xyz="0.0106809375 0 0" rpy="0 0 0"/>
      <geometry><box size="0.021361874999999995 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_2" type="continuous">
    <parent link="segment_1"/>
    <child link="segment_2"/>
    <origin xyz="0.021361874999999995 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.008090115681499532" friction="0"/>
  </joint>
  <gazebo reference="joint_2">
    <springStiffness>15.604123389605704</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_2">
    <inertial>
      <origin xyz="0.010680937499999994 0 0" rpy="0 0 0"/>
      <mass value="0.0033538143749999995"/>
      <inertia ixx="0.00000011207329703124998" ixy="0" ixz="0" iyy="0.0000002393309057825158" iyz="0" izz="0.00000012781657781376585"/>
    </inertial>
    <visual>
      <origin xyz="0.010680937499999994 0 0" rpy="0 0 0"/>
      <geometry><box size="0.021361874999999995 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_3" type="continuous">
    <parent link="segment_2"/>
    <child link="segment_3"/>
    <origin xyz="0.021361875000000002 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.008090115681499532" friction="0"/>
  </joint>
  <gazebo reference="joint_3">
    <springStiffness>15.604123389605704</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_3">
    <inertial>
      <origin xyz="0.010680937499999994 0 0" rpy="0 0 0"/>
      <mass value="0.0033538143749999995"/>
      <inertia ixx="0.00000011207329703124998" ixy="0" ixz="0" iyy="0.0000002393309057825158" iyz="0" izz="0.00000012781657781376585"/>
    </inertial>
    <visual>
      <origin xyz="0.010680937499999994 0 0" rpy="0 0 0"/>
      <geometry><box size="0.021361874999999995 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_4" type="continuous">
    <parent link="segment_3"/>
    <child link="segment_4"/>
    <origin xyz="0.021361874999999995 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.008090115681499532" friction="0"/>
  </joint>
  <gazebo reference="joint_4">
    <springStiffness>15.604123389605704</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_4">
    <inertial>
      <origin xyz="0.010680937500000001 0 0" rpy="0 0 0"/>
      <mass value="0.0033538143750000008"/>
      <inertia ixx="0.00000011207329703125" ixy="0" ixz="0" iyy="0.000000239330905782516" iyz="0" izz="0.00000012781657781376598"/>
    </inertial>
    <visual>
      <origin xyz="0.010680937500000001 0 0" rpy="0 0 0"/>
      <geometry><box size="0.021361875000000002 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_5" type="continuous">
    <parent link="segment_4"/>
    <child link="segment_5"/>
    <origin xyz="0.021361875000000002 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.008090115681499532" friction="0"/>
  </joint>
  <gazebo reference="joint_5">
    <springStiffness>15.604123389605704</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_5">
    <inertial>
      <origin xyz="0.010680937500000001 0 0" rpy="0 0 0"/>
      <mass value="0.0033538143750000008"/>
      <inertia ixx="0.00000011207329703125" ixy="0" ixz="0" iyy="0.000000239330905782516" iyz="0" izz="0.00000012781657781376598"/>
    </inertial>
    <visual>
      <origin xyz="0.010680937500000001 0 0" rpy="0 0 0"/>
      <geometry><box size="0.021361875000000002 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_6" type="continuous">
    <parent link="segment_5"/>
    <child link="segment_6"/>
    <origin xyz="0.021361875000000002 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.008090115681499532" friction="0"/>
  </joint>
  <gazebo reference="joint_6">
    <springStiffness>15.604123389605704</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_6">
    <inertial>
      <origin xyz="0.010680937500000015 0 0" rpy="0 0 0"/>
      <mass value="0.0033538143750000008"/>
      <inertia ixx="0.00000011207329703125" ixy="0" ixz="0" iyy="0.000000239330905782516" iyz="0" izz="0.00000012781657781376598"/>
    </inertial>
    <visual>
      <origin xyz="0.010680937500000015 0 0" rpy="0 0 0"/>
      <geometry><box size="0.021361875000000002 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_7" type="continuous">
    <parent link="segment_6"/>
    <child link="segment_7"/>
    <origin xyz="0.021361875000000002 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.008090115681499532" friction="0"/>
  </joint>
  <gazebo reference="joint_7">
    <springStiffness>15.604123389605704</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_7">
    <inertial>
      <origin xyz="0.010680937499999987 0 0" rpy="0 0 0"/>
      <mass value="0.0033538143750000008"/>
      <inertia ixx="0.00000011207329703125" ixy="0" ixz="0" iyy="0.000000239330905782516" iyz="0" izz="0.00000012781657781376598"/>
    </inertial>
    <visual>
      <origin xyz="0.010680937499999987 0 0" rpy="0 0 0"/>
      <geometry><box size="0.021361875000000002 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_8" type="continuous">
    <parent link="segment_7"/>
    <child link="segment_8"/>
    <origin xyz="0.021361875000000002 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.008090115681499532" friction="0"/>
  </joint>
  <gazebo reference="joint_8">
    <springStiffness>15.604123389605704</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_8">
    <inertial>
      <origin xyz="0.010680937500000015 0 0" rpy="0 0 0"/>
      <mass value="0.0033538143750000008"/>
      <inertia ixx="0.00000011207329703125" ixy="0" ixz="0" iyy="0.000000239330905782516" iyz="0" izz="0.00000012781657781376598"/>
    </inertial>
    <visual>
      <origin xyz="0.010680937500000015 0 0" rpy="0 0 0"/>
      <geometry><box size="0.021361875000000002 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_9" type="continuous">
    <parent link="segment_8"/>
    <child link="segment_9"/>
    <origin xyz="0.021361874999999975 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.008090115681499532" friction="0"/>
  </joint>
  <gazebo reference="joint_9">
    <springStiffness>15.604123389605704</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_9">
    <inertial>
      <origin xyz="0.010680937500000015 0 0" rpy="0 0 0"/>
      <mass value="0.0033538143750000008"/>
      <inertia ixx="0.00000011207329703125" ixy="0" ixz="0" iyy="0.000000239330905782516" iyz="0" izz="0.00000012781657781376598"/>
    </inertial>
    <visual>
      <origin xyz="0.010680937500000015 0 0" rpy="0 0 0"/>
      <geometry><box size="0.021361875000000002 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_10" type="continuous">
    <parent link="segment_9"/>
    <child link="segment_10"/>
    <origin xyz="0.021361875000000002 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.008090115681499532" friction="0"/>
  </joint>
  <gazebo reference="joint_10">
    <springStiffness>15.604123389605704</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_10">
    <inertial>
      <origin xyz="0.010680937499999987 0 0" rpy="0 0 0"/>
      <mass value="0.0033538143750000008"/>
      <inertia ixx="0.00000011207329703125" ixy="0" ixz="0" iyy="0.000000239330905782516" iyz="0" izz="0.00000012781657781376598"/>
    </inertial>
    <visual>
      <origin xyz="0.010680937499999987 0 0" rpy="0 0 0"/>
      <geometry><box size="0.021361875000000002 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_11" type="continuous">
    <parent link="segment_10"/>
    <child link="segment_11"/>
    <origin xyz="0.021361875000000002 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.008090115681499532" friction="0"/>
  </joint>
  <gazebo reference="joint_11">
    <springStiffness>15.604123389605704</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_11">
    <inertial>
      <origin xyz="0.010680937500000015 0 0" rpy="0 0 0"/>
      <mass value="0.0033538143750000008"/>
      <inertia ixx="0.00000011207329703125" ixy="0" ixz="0" iyy="0.000000239330905782516" iyz="0" izz="0.00000012781657781376598"/>
    </inertial>
    <visual>
      <origin xyz="0.010680937500000015 0 0" rpy="0 0 0"/>
      <geometry><box size="0.021361875000000002 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_12" type="continuous">
    <parent link="segment_11"/>
    <child link="segment_12"/>
    <origin xyz="0.021361875000000002 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.008090115681499532" friction="0"/>
  </joint>
  <gazebo reference="joint_12">
    <springStiffness>15.604123389605704</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_12">
    <inertial>
      <origin xyz="0.010680937499999987 0 0" rpy="0 0 0"/>
      <mass value="0.003353814374999996"/>
      <inertia ixx="0.00000011207329703124987" ixy="0" ixz="0" iyy="0.00000023933090578251536" iyz="0" izz="0.00000012781657781376548"/>
    </inertial>
    <visual>
      <origin xyz="0.010680937499999987 0 0" rpy="0 0 0"/>
      <geometry><box size="0.021361874999999975 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_13" type="continuous">
    <parent link="segment_12"/>
    <child link="segment_13"/>
    <origin xyz="0.021361874999999975 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.008090115681499532" friction="0"/>
  </joint>
  <gazebo reference="joint_13">
    <springStiffness>15.604123389605704</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_13">
    <inertial>
      <origin xyz="0.010680937499999987 0 0" rpy="0 0 0"/>
      <mass value="0.003353814374999996"/>
      <inertia ixx="0.00000011207329703124987" ixy="0" ixz="0" iyy="0.00000023933090578251536" iyz="0" izz="0.00000012781657781376548"/>
    </inertial>
    <visual>
      <origin xyz="0.010680937499999987 0 0" rpy="0 0 0"/>
      <geometry><box size="0.021361874999999975 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_14" type="continuous">
    <parent link="segment_13"/>
    <child link="segment_14"/>
    <origin xyz="0.02136187500000003 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.008090115681499532" friction="0"/>
  </joint>
  <gazebo reference="joint_14">
    <springStiffness>15.604123389605704</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_14">
    <inertial>
      <origin xyz="0.010680937499999987 0 0" rpy="0 0 0"/>
      <mass value="0.003353814374999996"/>
      <inertia ixx="0.00000011207329703124987" ixy="0" ixz="0" iyy="0.00000023933090578251536" iyz="0" izz="0.00000012781657781376548"/>
    </inertial>
    <visual>
      <origin xyz="0.010680937499999987 0 0" rpy="0 0 0"/>
      <geometry><box size="0.021361874999999975 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_15" type="continuous">
    <parent link="segment_14"/>
    <child link="segment_15"/>
    <origin xyz="0.021361874999999975 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.008090115681499532" friction="0"/>
  </joint>
  <gazebo reference="joint_15">
    <springStiffness>15.604123389605704</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_15">
    <inertial>
      <origin xyz="0.010680937499999987 0 0" rpy="0 0 0"/>
      <mass value="0.003353814374999996"/>
      <inertia ixx="0.00000011207329703124987" ixy="0" ixz="0" iyy="0.00000023933090578251536" iyz="0" izz="0.00000012781657781376548"/>
    </inertial>
    <visual>
      <origin xyz="0.010680937499999987 0 0" rpy="0 0 0"/>
      <geometry><box size="0.021361874999999975 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="joint_16" type="continuous">
    <parent link="segment_15"/>
    <child link="segment_16"/>
    <origin xyz="0.02136187500000003 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.008090115681499532" friction="0"/>
  </joint>
  <gazebo reference="joint_16">
    <springStiffness>15.604123389605704</springStiffness>
    <springReference>0</springReference>
  </gazebo>
  <link name="segment_16">
    <inertial>
      <origin xyz="0.005340468749999994 0 0" rpy="0 0 0"/>
      <mass value="0.001676907187499998"/>
      <inertia ixx="0.000000056036648515624935" ixy="0" ixz="0" iyy="0.00000007183904291031437" iyz="0" izz="0.000000016081878925939432"/>
    </inertial>
    <visual>
      <origin xyz="0.005340468749999994 0 0" rpy="0 0 0"/>
      <geometry><box size="0.010680937499999987 0.001 0.02"/></geometry>
    </visual>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="segment_16"/>
    <child link="tip"/>
    <origin xyz="0.010680937499999987 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
