// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file kinematics.hpp
/// Forward kinematics, the geometric Jacobian and its time derivative for one serial chain.
///
/// Conventions for every function here: frames are the chain's base frame; the Jacobian is 6xN with base-frame
/// axes and its reference point at the tool origin; rows 0-2 are linear velocity [m/s] (the paper's J_lambda) and
/// rows 3-5 angular velocity [rad/s] (J_alpha). Joint values in rad (revolute) or m (prismatic). All functions are
/// noexcept, allocation-free for fixed N, and do not check for NaN (they evaluate; the solves check).

#include "chain.hpp"
#include "detail/chain_pass.hpp"

namespace coopkin {

/// Tool pose and Jacobian from one pass.
template <typename Scalar, int N>
struct PoseJacobian {
  Pose<Scalar> pose;                   ///< tool frame in the base frame
  JacobianMatrix<Scalar, N> jacobian;  ///< 6xN, base axes, tool-origin reference point, [linear; angular]
};

/// Tool pose in the chain's base frame: the forward map behind eqs 5-6 (p_T2 and R_T2 of the master, p_T1 and
/// R_T1 of the slave). An evaluation: use the solves for checked input.
/// \param chain the serial chain
/// \param q joint values [rad or m], chain.size() entries
/// \return base_T_tool, the tool frame in the chain's base frame [m]
/// \pre chain.valid() and a finite q (not checked: NaN otherwise; Debug builds assert the sizes)
template <typename Scalar, int N, typename Derived>
Pose<Scalar> forward_kinematics(const Chain<Scalar, N>& chain, const Eigen::MatrixBase<Derived>& q) noexcept {
  detail::PassOut<Scalar, N> out;
  detail::chain_pass<detail::kPose>(chain, q, out);
  Pose<Scalar> T = Pose<Scalar>::Identity();
  T.linear() = out.R;
  T.translation() = out.p;
  return T;
}

/// Geometric Jacobian (6xN): base-frame axes, reference point at the tool origin, rows [linear (J_lambda);
/// angular (J_alpha)]; column i is [z_i x (p_tool - p_i); z_i] for a revolute joint and [z_i; 0] for a prismatic one.
/// J = [J_lambda; J_alpha] of eqs 8-11 and eq 15.
/// \param chain the serial chain
/// \param q joint values [rad or m], chain.size() entries
/// \return J, 6 x chain.size(); linear rows m/rad (revolute) or m/m (prismatic), angular rows rad/rad or 0
/// \pre chain.valid() and a finite q (not checked: NaN otherwise; Debug builds assert the sizes)
template <typename Scalar, int N, typename Derived>
JacobianMatrix<Scalar, N> jacobian(const Chain<Scalar, N>& chain, const Eigen::MatrixBase<Derived>& q) noexcept {
  detail::PassOut<Scalar, N> out;
  detail::chain_pass<detail::kJacobian>(chain, q, out);
  return out.J;
}

/// Tool pose (base frame) and Jacobian (as jacobian()) from a single pass: the pose of eqs 5-6 and the Jacobian of
/// eqs 8-11.
/// \param chain the serial chain
/// \param q joint values [rad or m], chain.size() entries
/// \return forward_kinematics' pose and jacobian's 6 x chain.size() matrix, with their frames and units
/// \pre chain.valid() and a finite q (not checked: NaN otherwise; Debug builds assert the sizes)
/// \see forward_kinematics, jacobian
template <typename Scalar, int N, typename Derived>
PoseJacobian<Scalar, N> pose_and_jacobian(const Chain<Scalar, N>& chain, const Eigen::MatrixBase<Derived>& q) noexcept {
  detail::PassOut<Scalar, N> out;
  detail::chain_pass<detail::kJacobian>(chain, q, out);
  PoseJacobian<Scalar, N> r{Pose<Scalar>::Identity(), out.J};
  r.pose.linear() = out.R;
  r.pose.translation() = out.p;
  return r;
}

/// Tool twist J(q) qdot: [linear velocity of the tool origin; angular velocity], base-frame axes. Computed without
/// forming J. (v, omega) = J(q) qdot, the left sides of eqs 8-9.
/// \param chain the serial chain
/// \param q joint values [rad or m], chain.size() entries
/// \param qdot joint rates [rad/s or m/s], chain.size() entries
/// \return the twist [m/s; rad/s]
/// \pre chain.valid(), finite q and qdot (not checked: NaN otherwise; Debug builds assert the sizes)
template <typename Scalar, int N, typename DQ, typename DQd>
Vector6<Scalar> tool_twist(const Chain<Scalar, N>& chain, const Eigen::MatrixBase<DQ>& q,
                           const Eigen::MatrixBase<DQd>& qdot) noexcept {
  detail::PassOut<Scalar, N> out;
  detail::chain_pass<detail::kTwist>(chain, q, qdot, qdot, out);
  return out.twist;
}

/// dJ/dt(q, qdot) * qdot: the tool's classical acceleration [linear; angular] when qddot = 0, in the same
/// convention as jacobian() (base axes, tool-origin reference point). Equals KDL's ChainJntToJacDotSolver (HYBRID)
/// times qdot. The Jdot qdot term of eqs 12-13.
/// \param chain the serial chain
/// \param q joint values [rad or m], chain.size() entries
/// \param qdot joint rates [rad/s or m/s], chain.size() entries
/// \return Jdot qdot, a classical acceleration [m/s^2; rad/s^2]
/// \pre chain.valid(), finite q and qdot (not checked: NaN otherwise; Debug builds assert the sizes)
template <typename Scalar, int N, typename DQ, typename DQd>
Vector6<Scalar> jacobian_dot_times_qdot(const Chain<Scalar, N>& chain, const Eigen::MatrixBase<DQ>& q,
                                        const Eigen::MatrixBase<DQd>& qdot) noexcept {
  detail::PassOut<Scalar, N> out;
  detail::chain_pass<detail::kBias>(chain, q, qdot, qdot, out);
  return out.bias;
}

/// dJ/dt(q, qdot): the time derivative of jacobian() along the motion qdot, as a 6xN matrix (column i is d/dt of
/// column i). jacobian_derivative(c, q, qd) * qd == jacobian_dot_times_qdot(c, q, qd). Equals KDL's
/// ChainJntToJacDotSolver::JntToJacDot (HYBRID representation). The Jdot of eqs 12-13 (and of the redundant
/// slave's consistent acceleration, docs/math.md).
/// \param chain the serial chain
/// \param q joint values [rad or m], chain.size() entries
/// \param qdot joint rates [rad/s or m/s], chain.size() entries
/// \return Jdot, 6 x chain.size(); linear rows m/(rad s) or m/(m s), angular rows rad/(rad s) or 0
/// \pre chain.valid(), finite q and qdot (not checked: NaN otherwise; Debug builds assert the sizes)
template <typename Scalar, int N, typename DQ, typename DQd>
JacobianMatrix<Scalar, N> jacobian_derivative(const Chain<Scalar, N>& chain, const Eigen::MatrixBase<DQ>& q,
                                              const Eigen::MatrixBase<DQd>& qdot) noexcept {
  detail::PassOut<Scalar, N> out;
  detail::chain_pass<detail::kJdot>(chain, q, qdot, qdot, out);
  return out.Jd;
}

/// Tool classical acceleration J qddot + Jdot qdot: [linear acceleration of the tool origin; angular acceleration],
/// base-frame axes. The left side of eqs 12-13.
/// \param chain the serial chain
/// \param q joint values [rad or m], chain.size() entries
/// \param qdot joint rates [rad/s or m/s], chain.size() entries
/// \param qddot joint accelerations [rad/s^2 or m/s^2], chain.size() entries
/// \return the acceleration [m/s^2; rad/s^2]
/// \pre chain.valid(), finite q, qdot and qddot (not checked: NaN otherwise; Debug builds assert the sizes)
template <typename Scalar, int N, typename DQ, typename DQd, typename DQdd>
Vector6<Scalar> tool_acceleration(const Chain<Scalar, N>& chain, const Eigen::MatrixBase<DQ>& q,
                                  const Eigen::MatrixBase<DQd>& qdot, const Eigen::MatrixBase<DQdd>& qddot) noexcept {
  detail::PassOut<Scalar, N> out;
  detail::chain_pass<detail::kBias | detail::kAccel>(chain, q, qdot, qddot, out);
  return out.accel + out.bias;
}

}  // namespace coopkin
