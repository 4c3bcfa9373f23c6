<?xml version="1.0"?>
<!-- A 7-DOF arm with a prismatic joint in mid-chain (joint 4, on a skew unnormalised axis), made up by the coopkin
     project (no real robot; every number is arbitrary): rpy origins standing in for y axes, a negative axis, a
     fixed joint with a -pi/2 pitch before the prismatic joint, and a tool offset. Chain: base -> tool.
     Speeds in rad/s, the prismatic joint's in m/s (its travel -0.05 to 0.25 m). -->
<robot name="prismatic7">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="l3b"/><link name="l4"/>
  <link name="l5"/><link name="l6"/><link name="l7"/><link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.15"/><axis xyz="0 0 1"/><limit lower="-2.9" upper="2.9" velocity="2.0" effort="100"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.1" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.0" upper="2.0" velocity="2.0" effort="100"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.3 0 0" rpy="0 0 0.2"/><axis xyz="0 0 -1"/>
    <limit lower="-2.5" upper="2.5" velocity="2.0" effort="80"/></joint>
  <joint name="l3_fixed" type="fixed"><parent link="l3"/><child link="l3b"/>
    <origin xyz="0.05 0 0" rpy="0 -1.5707963267948966 0"/></joint>
  <joint name="j4" type="prismatic"><parent link="l3b"/><child link="l4"/>
    <origin xyz="0 0 0.02"/><axis xyz="0.1 0.05 1"/>
    <limit lower="-0.05" upper="0.25" velocity="0.5" effort="200"/></joint>
  <joint name="j5" type="revolute"><parent link="l4"/><child link="l5"/>
    <origin xyz="0 0 0.1" rpy="0.2 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-2.5" upper="2.5" velocity="3.0" effort="30"/></joint>
  <joint name="j6" type="revolute"><parent link="l5"/><child link="l6"/>
    <origin xyz="0 0 0.08"/><axis xyz="0 1 0.3"/><limit lower="-2.0" upper="2.0" velocity="3.0" effort="30"/></joint>
  <joint name="j7" type="revolute"><parent link="l6"/><child link="l7"/>
    <origin xyz="0 0 0.06" rpy="0 0 0.3"/><axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" velocity="4.0" effort="10"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="l7"/><child link="tool"/>
    <origin xyz="0 0.04 0.1" rpy="0 0.3 0"/></joint>
</robot>
