<?xml version="1.0"?>
<!-- A hostile redundant 7R arm made up by the coopkin project (no real robot; every number is arbitrary): skew and
     unnormalised axes, negative axes, rpy on almost every origin, a continuous joint, fixed joints in mid-chain
     (with rpy, and a pure translation), and a tool offset with xyz and rpy. Chain: base -> tool. -->
<robot name="hostile7">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l2b"/><link name="l3"/><link name="l4"/>
  <link name="l5"/><link name="l5b"/><link name="l6"/><link name="l7"/><link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" velocity="2.0" effort="100"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0.02 0.18" rpy="0 0.2 0.1"/><axis xyz="0 1.5 0.2"/>
    <limit lower="-2.0" upper="2.0" velocity="2.0" effort="100"/></joint>
  <joint name="l2_fixed" type="fixed"><parent link="l2"/><child link="l2b"/>
    <origin xyz="0 0 0.2" rpy="0.05 0.05 0.05"/></joint>
  <joint name="j3" type="continuous"><parent link="l2b"/><child link="l3"/>
    <origin xyz="0.01 0 0.12" rpy="-0.1 0 0.2"/><axis xyz="0.05 -0.02 -1"/>
    <limit velocity="2.5" effort="50"/></joint>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/>
    <origin xyz="0.02 0 0.28" rpy="0 -0.3 0"/><axis xyz="0 -1 0"/>
    <limit lower="-2.5" upper="2.5" velocity="2.5" effort="50"/></joint>
  <joint name="j5" type="revolute"><parent link="l4"/><child link="l5"/>
    <origin xyz="0 0.01 0.15" rpy="0.2 0.1 -0.1"/><axis xyz="-0.4 0.3 1.1"/>
    <limit lower="-2.9" upper="2.9" velocity="3.0" effort="30"/></joint>
  <joint name="l5_fixed" type="fixed"><parent link="l5"/><child link="l5b"/>
    <origin xyz="0 0 0.15"/></joint>
  <joint name="j6" type="revolute"><parent link="l5b"/><child link="l6"/>
    <origin xyz="0 0 0.02" rpy="0.3 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" velocity="3.0" effort="30"/></joint>
  <joint name="j7" type="revolute"><parent link="l6"/><child link="l7"/>
    <origin xyz="0 0.02 0.08" rpy="0 0.1 0.2"/><axis xyz="-0.6 0 -0.8"/>
    <limit lower="-3.0" upper="3.0" velocity="4.0" effort="10"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="l7"/><child link="tool"/>
    <origin xyz="0.02 0.03 0.12" rpy="0.5 -0.3 1.0"/></joint>
</robot>
