<?xml version="1.0"?>
<!-- A hostile 6-DOF arm made up by the coopkin project (no real robot; every number is arbitrary): skew and
     unnormalised axes, negative axes, rpy on every origin, a continuous joint, fixed joints before the first moving
     joint, in mid-chain (one and two in a row) and after the last one (tool offset with xyz and rpy), a root link
     above the chain's base link, and side branches (a fixed camera, a moving finger) that are not on the chain.
     Chain: base_plate -> tool. Limits are arbitrary in-range values (speeds in rad/s). -->
<robot name="hostile6">
  <link name="world"/><link name="base_plate"/><link name="l0"/><link name="l1"/><link name="l2"/><link name="l2b"/>
  <link name="l3"/><link name="l3b"/><link name="l3c"/><link name="l4"/><link name="l5"/><link name="l6"/>
  <link name="flange"/><link name="tool"/><link name="camera"/><link name="finger"/>
  <joint name="mount" type="fixed"><parent link="world"/><child link="base_plate"/>
    <origin xyz="0.3 -0.2 0.1" rpy="0.1 0.2 0.3"/></joint>
  <joint name="plate" type="fixed"><parent link="base_plate"/><child link="l0"/>
    <origin xyz="0.01 0.02 0.05" rpy="0 0 0.4"/></joint>
  <joint name="j1" type="revolute"><parent link="l0"/><child link="l1"/>
    <origin xyz="0 0 0.12" rpy="0.05 -0.03 0.2"/><axis xyz="0.3 -1.2 0.5"/>
    <limit lower="-2.8" upper="2.8" velocity="2.0" effort="100"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.05 0.02 0.15" rpy="0.3 0.1 -0.2"/><axis xyz="0 0 -2"/>
    <limit lower="-2.0" upper="2.2" velocity="1.8" effort="100"/></joint>
  <joint name="l2_fixed" type="fixed"><parent link="l2"/><child link="l2b"/>
    <origin xyz="0.30 0.01 -0.02" rpy="-0.2 0.15 0.1"/></joint>
  <joint name="j3" type="continuous"><parent link="l2b"/><child link="l3"/>
    <origin xyz="0.02 0 0.03" rpy="0 0.25 0"/><axis xyz="1 1 0"/>
    <limit velocity="2.5" effort="50"/></joint>
  <joint name="l3_fixed_a" type="fixed"><parent link="l3"/><child link="l3b"/>
    <origin xyz="0.25 -0.03 0.02" rpy="0.1 0 0"/></joint>
  <joint name="l3_fixed_b" type="fixed"><parent link="l3b"/><child link="l3c"/>
    <origin xyz="0 0.02 0.03" rpy="0 0 -0.3"/></joint>
  <joint name="j4" type="revolute"><parent link="l3c"/><child link="l4"/>
    <origin xyz="0.02 0.01 0.05" rpy="0.2 -0.1 0.3"/><axis xyz="-1 0 0"/>
    <limit lower="-2.5" upper="2.5" velocity="3.0" effort="30"/></joint>
  <joint name="j5" type="revolute"><parent link="l4"/><child link="l5"/>
    <origin xyz="0 0.22 0.02" rpy="-0.4 0.2 0.1"/><axis xyz="0.1 0.9 -0.4"/>
    <limit lower="-2.0" upper="2.0" velocity="3.0" effort="30"/></joint>
  <joint name="j6" type="revolute"><parent link="l5"/><child link="l6"/>
    <origin xyz="0.03 0 0.19" rpy="0.15 0.3 -0.25"/><axis xyz="0 -0.7 0.7"/>
    <limit lower="-3.0" upper="3.0" velocity="4.0" effort="10"/></joint>
  <joint name="flange_joint" type="fixed"><parent link="l6"/><child link="flange"/>
    <origin xyz="0 0 0.04" rpy="0 0 0.5"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="flange"/><child link="tool"/>
    <origin xyz="0.03 -0.02 0.15" rpy="0.3 -0.4 0.2"/></joint>
  <joint name="camera_joint" type="fixed"><parent link="l3"/><child link="camera"/>
    <origin xyz="0.1 0.1 0" rpy="0 1.0 0"/></joint>
  <joint name="finger_joint" type="revolute"><parent link="l6"/><child link="finger"/>
    <origin xyz="0 0.05 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1" velocity="1" effort="1"/></joint>
</robot>
