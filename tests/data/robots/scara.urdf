<?xml version="1.0"?>
<!-- A 4-DOF SCARA (R R P R) written by the coopkin project. Not a specific product: the dimensions are an
     assumption of the size of 600-mm-reach SCARAs (column 0.2 m, arm 1 0.325 m, arm 2 0.275 m, 0.2 m quill stroke
     downwards, 0.05 m tool below the quill), and so are the limits (+-2.5 / +-2.6 rad, quill 0 to 0.2 m, roll
     +-2 pi; speeds 6.0, 6.0 rad/s, 1.0 m/s, 20 rad/s; efforts are placeholders). Four joints: a master only
     (a slave needs >= 6). The quill axis is -z (a negative axis on a prismatic joint). -->
<robot name="scara">
  <link name="base"/><link name="arm1"/><link name="arm2"/><link name="quill"/><link name="roll"/><link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm1"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 1"/><limit lower="-2.5" upper="2.5" velocity="6.0" effort="50"/></joint>
  <joint name="j2" type="revolute"><parent link="arm1"/><child link="arm2"/>
    <origin xyz="0.325 0 0"/><axis xyz="0 0 1"/><limit lower="-2.6" upper="2.6" velocity="6.0" effort="30"/></joint>
  <joint name="j3" type="prismatic"><parent link="arm2"/><child link="quill"/>
    <origin xyz="0.275 0 0"/><axis xyz="0 0 -1"/><limit lower="0" upper="0.2" velocity="1.0" effort="200"/></joint>
  <joint name="j4" type="revolute"><parent link="quill"/><child link="roll"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="20.0" effort="5"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="roll"/><child link="tool"/><origin xyz="0 0 -0.05"/></joint>
</robot>
