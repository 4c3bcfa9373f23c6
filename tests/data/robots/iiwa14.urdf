<?xml version="1.0"?>
<!-- KUKA LBR iiwa 14 R820-like 7R arm, written by the coopkin project from KUKA's data sheet: base to shoulder
     0.36 m (here split 0.1575 + 0.2025 at joint 1), shoulder to elbow 0.42 m (0.2045 + 0.2155 at joint 3), elbow
     to wrist 0.4 m (0.1845 + 0.2155 at joint 5), wrist to flange 0.126 m (0.081 + 0.045 at joint 7); the split
     positions are those of the common iiwa description packages (they slide joints along their own axes, which
     leaves the kinematics unchanged). Axes z, y, z, -y, z, y, z (the KUKA sign convention of A4).
     Limits from the data sheet: A1, A3, A5 +-170 deg, A2, A4, A6 +-120 deg, A7 +-175 deg; speeds 85, 85, 100, 75,
     130, 135, 135 deg/s; torques 320, 320, 176, 176, 110, 40, 40 Nm. -->
<robot name="iiwa14_like">
  <link name="link_0"/><link name="link_1"/><link name="link_2"/><link name="link_3"/><link name="link_4"/>
  <link name="link_5"/><link name="link_6"/><link name="link_7"/><link name="flange"/>
  <joint name="A1" type="revolute"><parent link="link_0"/><child link="link_1"/>
    <origin xyz="0 0 0.1575"/><axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" velocity="1.4835298641951802" effort="320"/></joint>
  <joint name="A2" type="revolute"><parent link="link_1"/><child link="link_2"/>
    <origin xyz="0 0 0.2025"/><axis xyz="0 1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" velocity="1.4835298641951802" effort="320"/></joint>
  <joint name="A3" type="revolute"><parent link="link_2"/><child link="link_3"/>
    <origin xyz="0 0 0.2045"/><axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" velocity="1.7453292519943295" effort="176"/></joint>
  <joint name="A4" type="revolute"><parent link="link_3"/><child link="link_4"/>
    <origin xyz="0 0 0.2155"/><axis xyz="0 -1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" velocity="1.3089969389957472" effort="176"/></joint>
  <joint name="A5" type="revolute"><parent link="link_4"/><child link="link_5"/>
    <origin xyz="0 0 0.1845"/><axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" velocity="2.2689280275926285" effort="110"/></joint>
  <joint name="A6" type="revolute"><parent link="link_5"/><child link="link_6"/>
    <origin xyz="0 0 0.2155"/><axis xyz="0 1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" velocity="2.356194490192345" effort="40"/></joint>
  <joint name="A7" type="revolute"><parent link="link_6"/><child link="link_7"/>
    <origin xyz="0 0 0.081"/><axis xyz="0 0 1"/>
    <limit lower="-3.0543261909900767" upper="3.0543261909900767" velocity="2.356194490192345" effort="40"/></joint>
  <joint name="flange_joint" type="fixed"><parent link="link_7"/><child link="flange"/>
    <origin xyz="0 0 0.045"/></joint>
</robot>
