// SPDX-License-Identifier: BSD-3-Clause
// Shared test helpers: test chains, fixed-seed random configurations, finite differences, per-scalar tolerances.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <type_traits>

#include <gtest/gtest.h>

#include "coopkin/coopkin.hpp"
#include "coopkin/models/powercube.hpp"
#include "coopkin/models/powercube_ik.hpp"

namespace coopkin {
namespace test {

/// True in the sanitized builds (COOPKIN_SANITIZE defines COOPKIN_SANITIZED): there, ASan + UBSan at -O1 run 10-30x
/// slower, and the tests whose cost is the size of their sample run a smaller sample of the same checks; the plain
/// builds run the whole sample (docs/testing.md, "Sanitized builds").
#ifdef COOPKIN_SANITIZED
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif

/// Names typed tests by scalar ("Suite/double", "Suite/float").
struct ScalarName {
  template <typename T>
  static std::string GetName(int) {
    return std::is_same<T, double>::value ? "double" : "float";
  }
};
/// The scalars of the typed tests: double and float; double only in the sanitized builds' test programs but
/// test_no_malloc and test_adversarial (COOPKIN_TEST_DOUBLE_ONLY, tests/CMakeLists.txt; docs/testing.md,
/// "Sanitized builds").
#ifdef COOPKIN_TEST_DOUBLE_ONLY
using Scalars = ::testing::Types<double>;
#else
using Scalars = ::testing::Types<double, float>;
#endif

template <typename S>
using Vec3 = Eigen::Matrix<S, 3, 1>;
template <typename S>
using Vec6 = Eigen::Matrix<S, 6, 1>;

/// Per-scalar tolerances of the test suite (one place).
template <typename S>
struct Tol;
template <>
struct Tol<double> {
  static constexpr double fd_step = 1e-6;            // central differences of FK
  static constexpr double jacobian = 1e-7;           // |J - J_fd| relative to max(1, |J|)
  static constexpr double fk_exact = 1e-12;          // two exact formulations of the same FK
  static constexpr double traj_step = 1e-2;          // 5-point stencil step along trajectories [s]
  static constexpr double traj_velocity = 1e-6;      // relative, slave velocity vs IK finite differences
  static constexpr double traj_acceleration = 1e-4;  // relative, slave acceleration vs IK finite differences
  static constexpr double residual = 1e-10;          // closed-chain residual after IK
};
template <>
struct Tol<float> {
  static constexpr float fd_step = 3e-3f;
  static constexpr float jacobian = 3e-3f;
  static constexpr float fk_exact = 2e-5f;
  static constexpr float traj_step = 5e-2f;
  static constexpr float traj_velocity = 3e-3f;
  static constexpr float traj_acceleration = 5e-2f;
  static constexpr float residual = 5e-5f;
};

template <typename S>
Pose<S> pose_xyz_rpy(double x, double y, double z, double r, double p, double yw) {
  return make_pose<S>(Vec3<S>(S(x), S(y), S(z)), Vec3<S>(S(r), S(p), S(yw)));
}

/// A 6R arm with rotated origins and skew (non-coordinate) axes: exercises the general Rodrigues path.
template <typename S>
Chain<S, 6> skew_6r() {
  JointLimits<S> l{S(-3), S(3), S(3), S(10)};
  typename Chain<S, 6>::Joints j{
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0, 0.1, 0, 0, 0.2), Vec3<S>(0, 0, 1), l),
      Joint<S>::revolute(pose_xyz_rpy<S>(0.05, 0, 0.2, 0.3, 0, 0), Vec3<S>(0, 1, 1), l),
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0.3, 0.02, 0, -0.2, 0.1), Vec3<S>(1, 0, 0), l),
      Joint<S>::revolute(pose_xyz_rpy<S>(0.02, 0.25, 0, 0.1, 0.1, 0), Vec3<S>(0.2, 1, -0.1), l),
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0.05, 0.01, 0, 0, -0.3), Vec3<S>(-1, 0, 0), l),
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0.04, 0, 0.2, 0, 0), Vec3<S>(0, 0, -1), l),
  };
  return Chain<S, 6>(j, pose_xyz_rpy<S>(0.01, 0.12, 0.03, 0.1, -0.2, 0.3));
}

/// Six joints with a prismatic third joint.
template <typename S>
Chain<S, 6> mixed_6() {
  JointLimits<S> l{S(-3), S(3), S(3), S(10)};
  JointLimits<S> lp{S(-0.2), S(0.4), S(0.5), S(2)};
  typename Chain<S, 6>::Joints j{
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0, 0.2, 0, 0, 0), Vec3<S>(0, 0, 1), l),
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0, 0.1, 0, 0, 0), Vec3<S>(1, 0, 0), l),
      Joint<S>::prismatic(pose_xyz_rpy<S>(0, 0.2, 0, 0, 0.1, 0), Vec3<S>(0, 1, 0.1), lp),
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0.2, 0, 0, 0, 0), Vec3<S>(0, 1, 0), l),
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0, 0, 0, 0, 0), Vec3<S>(1, 0, 0), l),
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0.1, 0, -0.4, 0, 0), Vec3<S>(0, 1, 0), l),
  };
  return Chain<S, 6>(j, pose_xyz_rpy<S>(0, 0.1, 0, 0, 0, 0));
}

/// A redundant 7R arm (S-R-S like).
template <typename S>
Chain<S, 7> arm_7r() {
  JointLimits<S> l{S(-2.9), S(2.9), S(2), S(10)};
  typename Chain<S, 7>::Joints j{
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0, 0.3, 0, 0, 0), Vec3<S>(0, 0, 1), l),
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0, 0, 0, 0, 0), Vec3<S>(0, 1, 0), l),
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0, 0.4, 0, 0, 0), Vec3<S>(0, 0, 1), l),
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0, 0, 0, 0, 0), Vec3<S>(0, -1, 0), l),
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0, 0.39, 0, 0, 0), Vec3<S>(0, 0, 1), l),
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0, 0, 0, 0, 0), Vec3<S>(0, 1, 0), l),
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0, 0, 0, 0, 0), Vec3<S>(0, 0, 1), l),
  };
  return Chain<S, 7>(j, pose_xyz_rpy<S>(0, 0, 0.13, 0, 0, 0));
}

/// Independent FK: the plain product of 4x4 transforms origin_i * motion_i(q_i), then the tool.
template <typename S, int N, typename D>
Pose<S> naive_fk(const Chain<S, N>& c, const Eigen::MatrixBase<D>& q) {
  Pose<S> T = Pose<S>::Identity();
  for (int i = 0; i < c.size(); ++i) {
    T = T * c.joint(i).origin();
    Pose<S> M = Pose<S>::Identity();
    if (c.joint(i).type() == JointType::revolute)
      M.linear() = Eigen::AngleAxis<S>(q(i), c.joint(i).axis()).toRotationMatrix();
    else
      M.translation() = c.joint(i).axis() * q(i);
    T = T * M;
  }
  return T * c.tool();
}

/// Uniform random configuration inside the joint limits, shrunk by `margin` [rad] (finite ranges only).
template <typename S, int N>
Eigen::Matrix<S, N, 1> random_q(const Chain<S, N>& c, std::mt19937& rng, double margin = 0.05) {
  Eigen::Matrix<S, N, 1> q(c.size());
  for (int i = 0; i < c.size(); ++i) {
    double lo = double(c.joint(i).limits().lower), hi = double(c.joint(i).limits().upper);
    if (!std::isfinite(lo)) lo = -M_PI;
    if (!std::isfinite(hi)) hi = M_PI;
    std::uniform_real_distribution<double> u(lo + margin, hi - margin);
    q(i) = S(u(rng));
  }
  return q;
}

template <typename S, int N>
Eigen::Matrix<S, N, 1> random_vec(int n, std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  Eigen::Matrix<S, N, 1> v(n);
  for (int i = 0; i < n; ++i) v(i) = S(u(rng));
  return v;
}

/// Central finite difference of FK: [dp/dt; omega] for the path q + t * dq at t = 0.
template <typename S, int N, typename D1, typename D2>
Vec6<S> fd_twist(const Chain<S, N>& c, const Eigen::MatrixBase<D1>& q, const Eigen::MatrixBase<D2>& dq, S h) {
  const Eigen::Matrix<S, N, 1> qp = q + h * dq, qm = q - h * dq;
  const Pose<S> Tp = forward_kinematics(c, qp), Tm = forward_kinematics(c, qm);
  Vec6<S> t;
  t.template head<3>() = (Tp.translation() - Tm.translation()) / (S(2) * h);
  t.template tail<3>() = detail::log_so3(Tp.linear() * Tm.linear().transpose()) / (S(2) * h);
  return t;
}

/// max |a - b| / max(1, max |b|)
template <typename DA, typename DB>
double rel_err(const Eigen::MatrixBase<DA>& a, const Eigen::MatrixBase<DB>& b) {
  const double scale = std::max(1.0, double(b.cwiseAbs().maxCoeff()));
  return double((a - b).cwiseAbs().maxCoeff()) / scale;
}

/// The paper's bolt pose for the PowerCube master, and a pose moved by dist along a fixed unit direction and turned
/// by angle about a fixed unit axis (the adjustment layer's tests start from it).
template <typename S>
Eigen::Matrix<S, 6, 1> bolt_pose_q() {
  Eigen::Matrix<S, 6, 1> q;  // master tool at (0.10, 0.40, 0.45) m, tool z along +y
  q << S(-0.613556), S(1.82229), S(-1.12872), S(0.833694), S(-0.890901), S(-0.605725);
  return q;
}

template <typename S>
Pose<S> perturbed(const Pose<S>& T, S dist, S angle) {
  Pose<S> D = T;
  D.translation() += dist * Vec3<S>(S(0.6), S(-0.48), S(0.64));  // unit direction
  D.linear() = Eigen::AngleAxis<S>(angle, Vec3<S>(S(0.36), S(0.48), S(0.8))) * T.linear();
  return D;
}

}  // namespace test
}  // namespace coopkin
