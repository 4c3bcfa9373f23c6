<?xml version="1.0"?>
<!-- The PowerCube 6-DOF arm of include/coopkin/models/powercube.hpp (sources and assumptions: docs/powercube.md).
     Base frame origin at the shoulder point, z up; at q = 0 the arm is stretched along +y.
     Modules: j1 PR090 yaw, j2 PR090 shoulder pitch, j3 PR070 elbow pitch, j4 PR070 forearm roll,
     j5/j6 PW070 wrist pitch/roll. Efforts from the TUM B21 PowerCube arm description. -->
<robot name="powercube6">
  <link name="base_link"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="link3"/>
  <link name="link4"/>
  <link name="link5"/>
  <link name="link6"/>
  <link name="tool"/>
  <joint name="j1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-4.642575810304917" upper="4.642575810304917" effort="206" velocity="2.6"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-4.642575810304917" upper="4.642575810304917" effort="206" velocity="2.6"/>
  </joint>
  <joint name="j3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0 0.26 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-2.059488517353309" upper="2.059488517353309" effort="73" velocity="2.6"/>
  </joint>
  <joint name="j4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0 0.31 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-4.642575810304917" upper="4.642575810304917" effort="73" velocity="2.6"/>
  </joint>
  <joint name="j5" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-1.8675022996339325" upper="1.8675022996339325" effort="35" velocity="4.1"/>
  </joint>
  <joint name="j6" type="revolute">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-4.642575810304917" upper="4.642575810304917" effort="35" velocity="6.283185307179586"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="link6"/><child link="tool"/>
    <origin xyz="0 0.258 0" rpy="-1.5707963267948966 0 0"/>
  </joint>
</robot>
