<?xml version="1.0"?>
<!-- A dual-arm cell in one description, written by the coopkin project for its tests: the corpus's UR5e-like arm
     (ur5e.urdf, every name prefixed "left_") and iiwa14-like arm (iiwa14.urdf, prefixed "right_") under one `world`,
     on mounts with rotated fixed origins, so that the slave base O2_T_O1 = left_base_link_T_right_link_0 comes from
     the file (tests: test_urdf, test_reference_kdl against KDL's chain between the two bases). -->
<robot name="two_arm_cell">
  <link name="world"/><link name="table"/>
  <joint name="world_table" type="fixed"><parent link="world"/><child link="table"/>
    <origin xyz="0.3 -0.1 0.75" rpy="0 0 0.2"/></joint>
  <joint name="table_left" type="fixed"><parent link="table"/><child link="left_base_link"/>
    <origin xyz="0 0.45 0.02" rpy="0.05 -0.1 -0.6"/></joint>
  <joint name="table_right" type="fixed"><parent link="table"/><child link="right_link_0"/>
    <origin xyz="0.05 -0.5 0" rpy="3.141592653589793 0 2.5"/></joint>
  <link name="left_base_link"/><link name="left_shoulder"/><link name="left_upper_arm"/><link name="left_forearm"/>
  <link name="left_wrist_1"/><link name="left_wrist_2"/><link name="left_wrist_3"/><link name="left_flange"/>
  <joint name="left_shoulder_pan" type="revolute"><parent link="left_base_link"/><child link="left_shoulder"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.141592653589793" effort="150"/></joint>
  <joint name="left_shoulder_lift" type="revolute"><parent link="left_shoulder"/><child link="left_upper_arm"/>
    <origin xyz="0 0 0.1625" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.141592653589793" effort="150"/></joint>
  <joint name="left_elbow" type="revolute"><parent link="left_upper_arm"/><child link="left_forearm"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.141592653589793" effort="150"/></joint>
  <joint name="left_wrist_1_joint" type="revolute"><parent link="left_forearm"/><child link="left_wrist_1"/>
    <origin xyz="-0.3922 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.141592653589793" effort="28"/></joint>
  <joint name="left_wrist_2_joint" type="revolute"><parent link="left_wrist_1"/><child link="left_wrist_2"/>
    <origin xyz="0 0 0.1333" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.141592653589793" effort="28"/></joint>
  <joint name="left_wrist_3_joint" type="revolute"><parent link="left_wrist_2"/><child link="left_wrist_3"/>
    <origin xyz="0 0 0.0997" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.141592653589793" effort="28"/></joint>
  <joint name="left_flange_joint" type="fixed"><parent link="left_wrist_3"/><child link="left_flange"/>
    <origin xyz="0 0 0.0996" rpy="0 0 0"/></joint>
  <link name="right_link_0"/><link name="right_link_1"/><link name="right_link_2"/><link name="right_link_3"/><link name="right_link_4"/>
  <link name="right_link_5"/><link name="right_link_6"/><link name="right_link_7"/><link name="right_flange"/>
  <joint name="right_A1" type="revolute"><parent link="right_link_0"/><child link="right_link_1"/>
    <origin xyz="0 0 0.1575"/><axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" velocity="1.4835298641951802" effort="320"/></joint>
  <joint name="right_A2" type="revolute"><parent link="right_link_1"/><child link="right_link_2"/>
    <origin xyz="0 0 0.2025"/><axis xyz="0 1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" velocity="1.4835298641951802" effort="320"/></joint>
  <joint name="right_A3" type="revolute"><parent link="right_link_2"/><child link="right_link_3"/>
    <origin xyz="0 0 0.2045"/><axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" velocity="1.7453292519943295" effort="176"/></joint>
  <joint name="right_A4" type="revolute"><parent link="right_link_3"/><child link="right_link_4"/>
    <origin xyz="0 0 0.2155"/><axis xyz="0 -1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" velocity="1.3089969389957472" effort="176"/></joint>
  <joint name="right_A5" type="revolute"><parent link="right_link_4"/><child link="right_link_5"/>
    <origin xyz="0 0 0.1845"/><axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" velocity="2.2689280275926285" effort="110"/></joint>
  <joint name="right_A6" type="revolute"><parent link="right_link_5"/><child link="right_link_6"/>
    <origin xyz="0 0 0.2155"/><axis xyz="0 1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" velocity="2.356194490192345" effort="40"/></joint>
  <joint name="right_A7" type="revolute"><parent link="right_link_6"/><child link="right_link_7"/>
    <origin xyz="0 0 0.081"/><axis xyz="0 0 1"/>
    <limit lower="-3.0543261909900767" upper="3.0543261909900767" velocity="2.356194490192345" effort="40"/></joint>
  <joint name="right_flange_joint" type="fixed"><parent link="right_link_7"/><child link="right_flange"/>
    <origin xyz="0 0 0.045"/></joint>
</robot>
