// SPDX-License-Identifier: BSD-3-Clause
// The robot corpus of tests/data/robots/*.urdf built directly in C++ as fixed-size chains, templated on the scalar,
// from the same published numbers (see each URDF file's comment for the source), written independently of the
// URDF text: the UR5e and the Panda from their DH tables (the chain is computed from the table here, while the URDF
// origins were converted by hand), the iiwa from KUKA's data-sheet link lengths (joints at other points of their
// own axes than in the URDF), the made-up arms from their listed origins with the fixed joints folded here.
// Every number is converted to S before any arithmetic, so Chain<float, N> is a float model, not a rounded double
// model. tests/test_reference_kdl.cpp checks each against its URDF (FK to 1e-13 in double) and against KDL.
#pragma once

#include <cmath>
#include <limits>

#include "coopkin/chain.hpp"
#include "coopkin/dual_task.hpp"

namespace coopkin {
namespace test {

/// DualTaskOptions with the alignment C and every other field at its default.
template <typename S>
DualTaskOptions<S> aligned_options(const Matrix3<S>& C) {
  DualTaskOptions<S> o{};
  o.alignment = C;
  return o;
}

namespace robots {

template <typename S>
using V3 = Eigen::Matrix<S, 3, 1>;

/// parent_T_child from a translation and URDF roll-pitch-yaw, each number converted to S first.
template <typename S>
Pose<S> xyz_rpy(double x, double y, double z, double roll = 0, double pitch = 0, double yaw = 0) {
  return make_pose<S>(V3<S>(S(x), S(y), S(z)), V3<S>(S(roll), S(pitch), S(yaw)));
}

template <typename S>
V3<S> axis(double x, double y, double z) {
  return V3<S>(S(x), S(y), S(z));
}

/// Position limits [lower, upper], speed limit and (optional) acceleration limit.
template <typename S>
JointLimits<S> limits(double lower, double upper, double velocity,
                      double acceleration = std::numeric_limits<double>::infinity()) {
  return JointLimits<S>{S(lower), S(upper), S(velocity), S(acceleration)};
}

/// A continuous joint: no position limits, a speed limit.
template <typename S>
JointLimits<S> continuous(double velocity) {
  JointLimits<S> l;
  l.velocity = S(velocity);
  return l;
}

template <typename S>
S pi() {
  return S(3.141592653589793238462643383279502884L);
}

/// Standard DH link transform Tz(d) Tx(a) Rx(alpha) (what follows Rz(theta)).
template <typename S>
Pose<S> dh_standard(double d, double a, S alpha) {
  Pose<S> T = Pose<S>::Identity();
  T.translate(V3<S>(S(0), S(0), S(d)));
  T.translate(V3<S>(S(a), S(0), S(0)));
  T.rotate(Eigen::AngleAxis<S>(alpha, V3<S>::UnitX()));
  return T;
}

/// Modified (Craig) DH link transform Rx(alpha_prev) Tx(a_prev) Tz(d) (what precedes Rz(theta)).
template <typename S>
Pose<S> dh_modified(double a_prev, S alpha_prev, double d) {
  Pose<S> T = Pose<S>::Identity();
  T.rotate(Eigen::AngleAxis<S>(alpha_prev, V3<S>::UnitX()));
  T.translate(V3<S>(S(a_prev), S(0), S(0)));
  T.translate(V3<S>(S(0), S(0), S(d)));
  return T;
}

/// UR5e-like 6R from Universal Robots' standard DH table (tests/data/robots/ur5e.urdf, base_link -> flange).
template <typename S>
Chain<S, 6> ur5e() {
  const double d[6] = {0.1625, 0, 0, 0.1333, 0.0997, 0.0996};
  const double a[6] = {0, -0.425, -0.3922, 0, 0, 0};
  const S alpha[6] = {pi<S>() / 2, S(0), S(0), pi<S>() / 2, -pi<S>() / 2, S(0)};
  typename Chain<S, 6>::Joints j{};
  Pose<S> origin = Pose<S>::Identity();  // joint 1 sits at the base frame (DH frame 0)
  for (int i = 0; i < 6; ++i) {
    j[static_cast<std::size_t>(i)] = Joint<S>::revolute(
        origin, axis<S>(0, 0, 1), limits<S>(-2 * 3.141592653589793, 2 * 3.141592653589793, 3.141592653589793));
    origin = dh_standard<S>(d[i], a[i], alpha[i]);
  }
  return Chain<S, 6>(j, origin);  // the last DH link is the flange
}

/// KUKA iiwa14-like 7R from the data-sheet lengths 0.36 / 0.42 / 0.4 / 0.126 (tests/data/robots/iiwa14.urdf,
/// link_0 -> flange). Joints 1, 3, 5, 7 sit at the start of their segments here (the URDF puts them part-way):
/// a joint slid along its own axis gives the same kinematics.
template <typename S>
Chain<S, 7> iiwa14() {
  const double deg = 3.141592653589793 / 180;
  const double lim[7] = {170, 120, 170, 120, 170, 120, 175};
  const double speed[7] = {85, 85, 100, 75, 130, 135, 135};
  const double z[7] = {0, 0.36, 0, 0.42, 0, 0.4, 0};  // joint origins along the previous z [m]
  const V3<S> ax[7] = {axis<S>(0, 0, 1), axis<S>(0, 1, 0), axis<S>(0, 0, 1), axis<S>(0, -1, 0),
                       axis<S>(0, 0, 1), axis<S>(0, 1, 0), axis<S>(0, 0, 1)};
  typename Chain<S, 7>::Joints j{};
  for (int i = 0; i < 7; ++i)
    j[static_cast<std::size_t>(i)] =
        Joint<S>::revolute(xyz_rpy<S>(0, 0, z[i]), ax[i], limits<S>(-lim[i] * deg, lim[i] * deg, speed[i] * deg));
  return Chain<S, 7>(j, xyz_rpy<S>(0, 0, 0.126));
}

/// Franka Panda-like 7R from Franka's modified DH table, with the hand (-pi/4 about z) and its TCP (0.1034 m)
/// (tests/data/robots/panda.urdf, panda_link0 -> panda_hand_tcp). Carries Franka's acceleration limits too.
template <typename S>
Chain<S, 7> panda() {
  const double a[8] = {0, 0, 0, 0.0825, -0.0825, 0, 0.088, 0};  // a_(i-1)
  const double d[8] = {0.333, 0, 0.316, 0, 0.384, 0, 0, 0.107};
  const S h = pi<S>() / 2;
  const S alpha[8] = {S(0), -h, h, h, -h, h, h, S(0)};  // alpha_(i-1)
  const double qmin[7] = {-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973};
  const double qmax[7] = {2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973};
  const double speed[7] = {2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100};
  const double accel[7] = {15, 7.5, 10, 12.5, 15, 20, 20};
  typename Chain<S, 7>::Joints j{};
  for (int i = 0; i < 7; ++i)
    j[static_cast<std::size_t>(i)] = Joint<S>::revolute(dh_modified<S>(a[i], alpha[i], d[i]), axis<S>(0, 0, 1),
                                                        limits<S>(qmin[i], qmax[i], speed[i], accel[i]));
  Pose<S> tool = dh_modified<S>(a[7], alpha[7], d[7]);             // flange
  tool.rotate(Eigen::AngleAxis<S>(-pi<S>() / 4, V3<S>::UnitZ()));  // hand
  tool.translate(V3<S>(S(0), S(0), S(0.1034)));                    // TCP
  return Chain<S, 7>(j, tool);
}

/// The SCARA (R R P R) of tests/data/robots/scara.urdf (base -> tool): a master only.
template <typename S>
Chain<S, 4> scara() {
  typename Chain<S, 4>::Joints j{
      Joint<S>::revolute(xyz_rpy<S>(0, 0, 0.2), axis<S>(0, 0, 1), limits<S>(-2.5, 2.5, 6.0)),
      Joint<S>::revolute(xyz_rpy<S>(0.325, 0, 0), axis<S>(0, 0, 1), limits<S>(-2.6, 2.6, 6.0)),
      Joint<S>::prismatic(xyz_rpy<S>(0.275, 0, 0), axis<S>(0, 0, -1), limits<S>(0, 0.2, 1.0)),
      Joint<S>::revolute(xyz_rpy<S>(0, 0, 0), axis<S>(0, 0, 1),
                         limits<S>(-2 * 3.141592653589793, 2 * 3.141592653589793, 20.0)),
  };
  return Chain<S, 4>(j, xyz_rpy<S>(0, 0, -0.05));
}

/// tests/data/robots/hostile6.urdf (base_plate -> tool): the fixed joints folded here by hand.
template <typename S>
Chain<S, 6> hostile6() {
  const Pose<S> plate = xyz_rpy<S>(0.01, 0.02, 0.05, 0, 0, 0.4);
  const Pose<S> l2_fixed = xyz_rpy<S>(0.30, 0.01, -0.02, -0.2, 0.15, 0.1);
  const Pose<S> l3_fixed = xyz_rpy<S>(0.25, -0.03, 0.02, 0.1, 0, 0) * xyz_rpy<S>(0, 0.02, 0.03, 0, 0, -0.3);
  typename Chain<S, 6>::Joints j{
      Joint<S>::revolute(plate * xyz_rpy<S>(0, 0, 0.12, 0.05, -0.03, 0.2), axis<S>(0.3, -1.2, 0.5),
                         limits<S>(-2.8, 2.8, 2.0)),
      Joint<S>::revolute(xyz_rpy<S>(0.05, 0.02, 0.15, 0.3, 0.1, -0.2), axis<S>(0, 0, -2), limits<S>(-2.0, 2.2, 1.8)),
      Joint<S>::revolute(l2_fixed * xyz_rpy<S>(0.02, 0, 0.03, 0, 0.25, 0), axis<S>(1, 1, 0), continuous<S>(2.5)),
      Joint<S>::revolute(l3_fixed * xyz_rpy<S>(0.02, 0.01, 0.05, 0.2, -0.1, 0.3), axis<S>(-1, 0, 0),
                         limits<S>(-2.5, 2.5, 3.0)),
      Joint<S>::revolute(xyz_rpy<S>(0, 0.22, 0.02, -0.4, 0.2, 0.1), axis<S>(0.1, 0.9, -0.4), limits<S>(-2.0, 2.0, 3.0)),
      Joint<S>::revolute(xyz_rpy<S>(0.03, 0, 0.19, 0.15, 0.3, -0.25), axis<S>(0, -0.7, 0.7), limits<S>(-3.0, 3.0, 4.0)),
  };
  return Chain<S, 6>(j, xyz_rpy<S>(0, 0, 0.04, 0, 0, 0.5) * xyz_rpy<S>(0.03, -0.02, 0.15, 0.3, -0.4, 0.2));
}

/// tests/data/robots/hostile7.urdf (base -> tool).
template <typename S>
Chain<S, 7> hostile7() {
  typename Chain<S, 7>::Joints j{
      Joint<S>::revolute(xyz_rpy<S>(0, 0, 0.1, 0.1, 0, 0), axis<S>(0, 0, 1), limits<S>(-2.9, 2.9, 2.0)),
      Joint<S>::revolute(xyz_rpy<S>(0, 0.02, 0.18, 0, 0.2, 0.1), axis<S>(0, 1.5, 0.2), limits<S>(-2.0, 2.0, 2.0)),
      Joint<S>::revolute(xyz_rpy<S>(0, 0, 0.2, 0.05, 0.05, 0.05) * xyz_rpy<S>(0.01, 0, 0.12, -0.1, 0, 0.2),
                         axis<S>(0.05, -0.02, -1), continuous<S>(2.5)),
      Joint<S>::revolute(xyz_rpy<S>(0.02, 0, 0.28, 0, -0.3, 0), axis<S>(0, -1, 0), limits<S>(-2.5, 2.5, 2.5)),
      Joint<S>::revolute(xyz_rpy<S>(0, 0.01, 0.15, 0.2, 0.1, -0.1), axis<S>(-0.4, 0.3, 1.1), limits<S>(-2.9, 2.9, 3.0)),
      Joint<S>::revolute(xyz_rpy<S>(0, 0, 0.15) * xyz_rpy<S>(0, 0, 0.02, 0.3, 0, 0), axis<S>(0, 1, 0),
                         limits<S>(-2.0, 2.0, 3.0)),
      Joint<S>::revolute(xyz_rpy<S>(0, 0.02, 0.08, 0, 0.1, 0.2), axis<S>(-0.6, 0, -0.8), limits<S>(-3.0, 3.0, 4.0)),
  };
  return Chain<S, 7>(j, xyz_rpy<S>(0.02, 0.03, 0.12, 0.5, -0.3, 1.0));
}

/// tests/data/robots/prismatic7.urdf (base -> tool): joint 4 is prismatic.
template <typename S>
Chain<S, 7> prismatic7() {
  const double h = 3.141592653589793 / 2;
  typename Chain<S, 7>::Joints j{
      Joint<S>::revolute(xyz_rpy<S>(0, 0, 0.15), axis<S>(0, 0, 1), limits<S>(-2.9, 2.9, 2.0)),
      Joint<S>::revolute(xyz_rpy<S>(0, 0, 0.1, h, 0, 0), axis<S>(0, 0, 1), limits<S>(-2.0, 2.0, 2.0)),
      Joint<S>::revolute(xyz_rpy<S>(0.3, 0, 0, 0, 0, 0.2), axis<S>(0, 0, -1), limits<S>(-2.5, 2.5, 2.0)),
      Joint<S>::prismatic(xyz_rpy<S>(0.05, 0, 0, 0, -h, 0) * xyz_rpy<S>(0, 0, 0.02), axis<S>(0.1, 0.05, 1),
                          limits<S>(-0.05, 0.25, 0.5)),
      Joint<S>::revolute(xyz_rpy<S>(0, 0, 0.1, 0.2, 0, 0), axis<S>(1, 0, 0), limits<S>(-2.5, 2.5, 3.0)),
      Joint<S>::revolute(xyz_rpy<S>(0, 0, 0.08), axis<S>(0, 1, 0.3), limits<S>(-2.0, 2.0, 3.0)),
      Joint<S>::revolute(xyz_rpy<S>(0, 0, 0.06, 0, 0, 0.3), axis<S>(0, 0, 1), limits<S>(-3.0, 3.0, 4.0)),
  };
  return Chain<S, 7>(j, xyz_rpy<S>(0, 0.04, 0.1, 0, 0.3, 0));
}

}  // namespace robots
}  // namespace test
}  // namespace coopkin
