// SPDX-License-Identifier: BSD-3-Clause
// An independent forward kinematics for the tests: a product of 4x4 transforms in long double from the raw joint
// parameters (no normalisation or snapping on coopkin's side), the Jacobian by central differences of it.
#pragma once

#include <algorithm>
#include <cstdio>
#include <random>
#include <vector>

#include "support.hpp"

namespace coopkin {
namespace test {
namespace naive {

using LD = long double;
using M4 = Eigen::Matrix<LD, 4, 4>;
using V3L = Eigen::Matrix<LD, 3, 1>;

/// Raw joint description, independent of coopkin's Joint (no normalisation, no snapping on our side).
struct RawJoint {
  bool prismatic;
  double xyz[3];
  double rpy[3];
  double axis[3];
  JointLimits<double> lim;
};

inline M4 rpy_xyz(const double xyz[3], const double rpy[3]) {
  using AA = Eigen::AngleAxis<LD>;
  M4 T = M4::Identity();
  T.topLeftCorner<3, 3>() =
      (AA(rpy[2], V3L::UnitZ()) * AA(rpy[1], V3L::UnitY()) * AA(rpy[0], V3L::UnitX())).toRotationMatrix();
  T.topRightCorner<3, 1>() = V3L(xyz[0], xyz[1], xyz[2]);
  return T;
}

/// Naive FK: product of 4x4 transforms, the axis normalised here in long double.
inline M4 naive_fk(const std::vector<RawJoint>& js, const Eigen::VectorXd& q, const M4& tool) {
  M4 T = M4::Identity();
  for (std::size_t i = 0; i < js.size(); ++i) {
    const RawJoint& j = js[i];
    T = T * rpy_xyz(j.xyz, j.rpy);
    V3L a(j.axis[0], j.axis[1], j.axis[2]);
    a /= a.norm();
    M4 M = M4::Identity();
    if (j.prismatic)
      M.topRightCorner<3, 1>() = a * LD(q(static_cast<int>(i)));
    else
      M.topLeftCorner<3, 3>() = Eigen::AngleAxis<LD>(LD(q(static_cast<int>(i))), a).toRotationMatrix();
    T = T * M;
  }
  return T * tool;
}

template <int N>
Chain<double, N> build(const std::vector<RawJoint>& js, const Pose<double>& tool) {
  typename Chain<double, N>::Joints out{};
  if constexpr (N == Eigen::Dynamic) out.resize(js.size());
  for (std::size_t i = 0; i < js.size(); ++i) {
    const RawJoint& j = js[i];
    const Pose<double> o =
        make_pose<double>(Eigen::Vector3d(j.xyz[0], j.xyz[1], j.xyz[2]), Eigen::Vector3d(j.rpy[0], j.rpy[1], j.rpy[2]));
    const Eigen::Vector3d a(j.axis[0], j.axis[1], j.axis[2]);
    out[i] = j.prismatic ? Joint<double>::prismatic(o, a, j.lim) : Joint<double>::revolute(o, a, j.lim);
  }
  return Chain<double, N>(out, tool);
}

/// Max error of FK position/rotation against the naive FK, and of the Jacobian against central differences of it.
template <int N>
void compare_with_naive(const std::vector<RawJoint>& js, const Pose<double>& tool, const char* name, double tol_fk,
                        double tol_j) {
  const auto chain = build<N>(js, tool);
  ASSERT_TRUE(chain.valid()) << name;
  M4 toolL = M4::Identity();
  toolL.topLeftCorner<3, 3>() = tool.linear().cast<LD>();
  toolL.topRightCorner<3, 1>() = tool.translation().cast<LD>();
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-2.5, 2.5);
  double worst_fk = 0, worst_j = 0;
  const int n = static_cast<int>(js.size());
  for (int trial = 0; trial < 100; ++trial) {
    Eigen::VectorXd q(n);
    for (int i = 0; i < n; ++i) q(i) = js[static_cast<std::size_t>(i)].prismatic ? 0.1 * u(rng) : u(rng);
    const Eigen::Matrix<double, N, 1> qn = q;
    const Pose<double> T = forward_kinematics(chain, qn);
    const M4 R = naive_fk(js, q, toolL);
    const double efk = std::max((T.translation().cast<LD>() - R.topRightCorner<3, 1>()).cwiseAbs().maxCoeff(),
                                (T.linear().cast<LD>() - R.topLeftCorner<3, 3>()).cwiseAbs().maxCoeff());
    worst_fk = std::max(worst_fk, efk);
    // Jacobian by central differences of the naive FK in long double (h = 1e-7: error ~1e-13).
    const Eigen::Matrix<double, 6, N> J = jacobian(chain, qn);
    const LD h = 1e-7L;
    for (int i = 0; i < n; ++i) {
      Eigen::VectorXd qp = q, qm = q;
      qp(i) += static_cast<double>(h);
      qm(i) -= static_cast<double>(h);
      const LD hh = LD(qp(i)) - LD(qm(i));
      const M4 Tp = naive_fk(js, qp, toolL), Tm = naive_fk(js, qm, toolL);
      const V3L v = (Tp.topRightCorner<3, 1>() - Tm.topRightCorner<3, 1>()) / hh;
      const Eigen::Matrix<LD, 3, 3> Rd = (Tp.topLeftCorner<3, 3>() - Tm.topLeftCorner<3, 3>()) / hh;
      const Eigen::Matrix<LD, 3, 3> W = Rd * R.topLeftCorner<3, 3>().transpose();
      const V3L w(W(2, 1), W(0, 2), W(1, 0));
      const double ej = std::max((J.col(i).template head<3>().template cast<LD>() - v).cwiseAbs().maxCoeff(),
                                 (J.col(i).template tail<3>().template cast<LD>() - w).cwiseAbs().maxCoeff());
      worst_j = std::max(worst_j, ej);
    }
  }
  std::printf("[ naive FK ] %-28s N=%s  FK %.3g  J %.3g\n", name, N == Eigen::Dynamic ? "X" : "fixed", worst_fk,
              worst_j);
  EXPECT_LT(worst_fk, tol_fk) << name;
  EXPECT_LT(worst_j, tol_j) << name;
}

inline const double kPi = 3.141592653589793;
inline const JointLimits<double> kFree{};

}  // namespace naive
}  // namespace test
}  // namespace coopkin
