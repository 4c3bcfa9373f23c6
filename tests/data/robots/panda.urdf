<?xml version="1.0"?>
<!-- Franka Emika Panda-like 7R arm, written by the coopkin project from Franka's published Craig (modified DH)
     table (Franka Control Interface documentation, "Robot and interface specifications"):
       joint  a [m]    d [m]   alpha [rad]
       1      0        0.333   0
       2      0        0       -pi/2
       3      0        0.316   pi/2
       4      0.0825   0       pi/2
       5      -0.0825  0.384   -pi/2
       6      0        0       pi/2
       7      0.088    0       pi/2
       flange 0        0.107   0
     Modified DH link i is Rx(alpha_(i-1)) Tx(a_(i-1)) Rz(theta_i) Tz(d_i); Tz(d_i) commutes with Rz(theta_i), so
     joint i's origin is xyz="a_(i-1)  -d_i sin(alpha_(i-1))  d_i cos(alpha_(i-1))" rpy="alpha_(i-1) 0 0" (the
     zero entries below are cos(pi/2) d = 1.9e-17 rounded), axis z. After the flange: the hand mounted at -pi/4
     about z and its TCP 0.1034 m further along z (franka_description's panda_hand, hand_tcp).
     Limits from the same document: q_min = (-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973),
     q_max = (2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973) rad; speed 2.1750 rad/s (joints 1-4),
     2.6100 rad/s (5-7); torque 87 Nm (1-4), 12 Nm (5-7). Acceleration limits (15, 7.5, 10, 12.5, 15, 20, 20 rad/s^2)
     are published too but URDF has no element for them (the C++ model in tests/robots.hpp carries them). -->
<robot name="panda_like">
  <link name="panda_link0"/><link name="panda_link1"/><link name="panda_link2"/><link name="panda_link3"/>
  <link name="panda_link4"/><link name="panda_link5"/><link name="panda_link6"/><link name="panda_link7"/>
  <link name="panda_link8"/><link name="panda_hand"/><link name="panda_hand_tcp"/>
  <joint name="panda_joint1" type="revolute"><parent link="panda_link0"/><child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.1750" effort="87"/></joint>
  <joint name="panda_joint2" type="revolute"><parent link="panda_link1"/><child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" velocity="2.1750" effort="87"/></joint>
  <joint name="panda_joint3" type="revolute"><parent link="panda_link2"/><child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.1750" effort="87"/></joint>
  <joint name="panda_joint4" type="revolute"><parent link="panda_link3"/><child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" velocity="2.1750" effort="87"/></joint>
  <joint name="panda_joint5" type="revolute"><parent link="panda_link4"/><child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.6100" effort="12"/></joint>
  <joint name="panda_joint6" type="revolute"><parent link="panda_link5"/><child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" velocity="2.6100" effort="12"/></joint>
  <joint name="panda_joint7" type="revolute"><parent link="panda_link6"/><child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.6100" effort="12"/></joint>
  <joint name="panda_joint8" type="fixed"><parent link="panda_link7"/><child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/></joint>
  <joint name="panda_hand_joint" type="fixed"><parent link="panda_link8"/><child link="panda_hand"/>
    <origin xyz="0 0 0" rpy="0 0 -0.7853981633974483"/></joint>
  <joint name="panda_hand_tcp_joint" type="fixed"><parent link="panda_hand"/><child link="panda_hand_tcp"/>
    <origin xyz="0 0 0.1034" rpy="0 0 0"/></joint>
</robot>
