<?xml version="1.0"?>
<!-- UR5e-like 6R arm, written by the coopkin project from the DH parameters published by Universal Robots
     ("DH parameters for calculations of kinematics and dynamics", UR5e): d1=0.1625, a2=-0.425, a3=-0.3922,
     d4=0.1333, d5=0.0997, d6=0.0996, alpha = (pi/2, 0, 0, pi/2, -pi/2, 0) (standard DH).
     Standard DH link i is Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i): joint i+1's origin is xyz="a_i 0 d_i"
     rpy="alpha_i 0 0" and every joint turns about its z axis; the flange is Tz(d6).
     Limits from UR's e-Series data sheet: +-360 deg on every joint; speeds 180 deg/s on every joint;
     torques (effort) 150 Nm (base, shoulder, elbow), 28 Nm (wrists). No meshes, no inertias (kinematics only). -->
<robot name="ur5e_like">
  <link name="base_link"/><link name="shoulder"/><link name="upper_arm"/><link name="forearm"/>
  <link name="wrist_1"/><link name="wrist_2"/><link name="wrist_3"/><link name="flange"/>
  <joint name="shoulder_pan" type="revolute"><parent link="base_link"/><child link="shoulder"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.141592653589793" effort="150"/></joint>
  <joint name="shoulder_lift" type="revolute"><parent link="shoulder"/><child link="upper_arm"/>
    <origin xyz="0 0 0.1625" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.141592653589793" effort="150"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper_arm"/><child link="forearm"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.141592653589793" effort="150"/></joint>
  <joint name="wrist_1_joint" type="revolute"><parent link="forearm"/><child link="wrist_1"/>
    <origin xyz="-0.3922 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.141592653589793" effort="28"/></joint>
  <joint name="wrist_2_joint" type="revolute"><parent link="wrist_1"/><child link="wrist_2"/>
    <origin xyz="0 0 0.1333" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.141592653589793" effort="28"/></joint>
  <joint name="wrist_3_joint" type="revolute"><parent link="wrist_2"/><child link="wrist_3"/>
    <origin xyz="0 0 0.0997" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.141592653589793" effort="28"/></joint>
  <joint name="flange_joint" type="fixed"><parent link="wrist_3"/><child link="flange"/>
    <origin xyz="0 0 0.0996" rpy="0 0 0"/></joint>
</robot>
