<?xml version="1.0"?>
<!-- Written by the coopkin project (no real robot; every number is arbitrary) to test that a mimic joint on the
     chain's path is refused: a 3-joint revolute arm base -> l1 -> l2 -> l3 -> tool whose middle joint j2 mimics
     j1 (multiplier 1, offset 0). A side branch off l3 carries a two-finger gripper whose finger_b_joint mimics
     finger_a_joint; with the chain base -> tool that mimic is off the path and must not matter. Chains:
     base -> tool (j1, j2 = mimic, j3: refused), base -> l1 (j1 only: accepted), l2 -> tool (j3 only: accepted). -->
<robot name="mimic_on_path">
  <link name="base"/>
  <link name="l1"/>
  <link name="l2"/>
  <link name="l3"/>
  <link name="tool"/>
  <link name="finger_a"/>
  <link name="finger_b"/>

  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="l1"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" effort="50" velocity="2.0"/>
  </joint>

  <joint name="j2" type="revolute">
    <parent link="l1"/>
    <child link="l2"/>
    <origin xyz="0 0 0.25" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="50" velocity="2.0"/>
    <mimic joint="j1" multiplier="1" offset="0"/>
  </joint>

  <joint name="j3" type="revolute">
    <parent link="l2"/>
    <child link="l3"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="30" velocity="2.5"/>
  </joint>

  <joint name="tool_joint" type="fixed">
    <parent link="l3"/>
    <child link="tool"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
  </joint>

  <!-- side branch: the gripper -->
  <joint name="finger_a_joint" type="prismatic">
    <parent link="l3"/>
    <child link="finger_a"/>
    <origin xyz="0.08 0.01 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.1"/>
  </joint>

  <joint name="finger_b_joint" type="prismatic">
    <parent link="l3"/>
    <child link="finger_b"/>
    <origin xyz="0.08 -0.01 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.1"/>
    <mimic joint="finger_a_joint" multiplier="1" offset="0"/>
  </joint>
</robot>
