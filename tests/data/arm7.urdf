<?xml version="1.0"?>
<!-- A redundant 7R test arm (the arm_7r() chain of tests/support.hpp), with fixed joints and a side branch. -->
<robot name="arm7">
  <link name="world"/><link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="l4"/>
  <link name="l5"/><link name="l6"/><link name="l7"/><link name="flange"/><link name="tcp"/><link name="camera"/>
  <joint name="mount" type="fixed"><parent link="world"/><child link="base"/><origin xyz="0 0 0.1"/></joint>
  <joint name="a1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.2"/><axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="2"/></joint>
  <joint name="a2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="2"/></joint>
  <joint name="a3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0 0 0.4"/><axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="2"/></joint>
  <joint name="a4" type="revolute"><parent link="l3"/><child link="l4"/><origin xyz="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="2"/></joint>
  <joint name="a5" type="revolute"><parent link="l4"/><child link="l5"/><origin xyz="0 0 0.39"/><axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="2"/></joint>
  <joint name="a6" type="revolute"><parent link="l5"/><child link="l6"/><origin xyz="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="2"/></joint>
  <joint name="a7" type="revolute"><parent link="l6"/><child link="l7"/><origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="2"/></joint>
  <joint name="flange_joint" type="fixed"><parent link="l7"/><child link="flange"/><origin xyz="0 0 0.05"/></joint>
  <joint name="tcp_joint" type="fixed"><parent link="flange"/><child link="tcp"/><origin xyz="0 0 0.08"/></joint>
  <joint name="camera_joint" type="fixed"><parent link="l3"/><child link="camera"/><origin xyz="0.1 0 0"/></joint>
</robot>
