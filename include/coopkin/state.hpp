// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file state.hpp
/// The joint state of one arm at one instant: positions, velocities, accelerations (ruckig's InputParameter idea:
/// one named struct instead of a row of same-typed vectors that are easy to swap).

#include <type_traits>

#include "detail/so3.hpp"
#include "types.hpp"

namespace coopkin {

/// Joint state of an N-joint arm: q [rad or m], qdot [rad/s or m/s], qddot [rad/s^2 or m/s^2], in the arm's joint
/// space. A fixed-size state starts at zero; a run-time sized one (N = Eigen::Dynamic) is empty until built with
/// ArmState(n) (which allocates once; the solves never resize it).
template <typename Scalar, int N>
struct ArmState {
  JointVector<Scalar, N> q;      ///< joint positions [rad or m]
  JointVector<Scalar, N> qdot;   ///< joint velocities [rad/s or m/s]
  JointVector<Scalar, N> qddot;  ///< joint accelerations [rad/s^2 or m/s^2]

  /// Zero for fixed N, empty for Eigen::Dynamic.
  ArmState() noexcept : q(JointVector<Scalar, N>::Zero(N == Eigen::Dynamic ? 0 : N)), qdot(q), qddot(q) {}
  /// n joints, all zero.
  explicit ArmState(Eigen::Index n) : q(JointVector<Scalar, N>::Zero(n)), qdot(q), qddot(q) {}
  /// At rest at q (qdot = qddot = 0): the state of an arm whose rates a call does not read (slave_velocity's
  /// slave, slave_target's master, a seed). Explicit: a vector is not silently taken for a state.
  template <typename DQ>
  explicit ArmState(const Eigen::MatrixBase<DQ>& q_)
      : q(q_), qdot(JointVector<Scalar, N>::Zero(q_.size())), qddot(JointVector<Scalar, N>::Zero(q_.size())) {}
  /// From the three vectors (qddot zero when not given).
  template <typename DQ, typename DV>
  ArmState(const Eigen::MatrixBase<DQ>& q_, const Eigen::MatrixBase<DV>& qdot_)
      : q(q_), qdot(qdot_), qddot(JointVector<Scalar, N>::Zero(q_.size())) {}
  /// From the three vectors.
  template <typename DQ, typename DV, typename DA>
  ArmState(const Eigen::MatrixBase<DQ>& q_, const Eigen::MatrixBase<DV>& qdot_, const Eigen::MatrixBase<DA>& qddot_)
      : q(q_), qdot(qdot_), qddot(qddot_) {}

  /// Number of joints (of q; the solves check that qdot and qddot match).
  Eigen::Index size() const noexcept { return q.size(); }
  /// q, qdot and qddot have the same size n.
  bool has_size(Eigen::Index n) const noexcept { return q.size() == n && qdot.size() == n && qddot.size() == n; }
  /// Every entry finite.
  bool finite() const noexcept {
    return detail::all_finite(q) && detail::all_finite(qdot) && detail::all_finite(qddot);
  }
};

/// Class template argument deduction from Eigen vectors: `ArmState(q)`, `ArmState(q, qdot)`,
/// `ArmState(q, qdot, qddot)` take Scalar and N from q (a fixed-size q gives a fixed-size state).
/// Column vectors only: a row vector (q.transpose()) deduces nothing rather than a one-joint state.
template <typename DQ, std::enable_if_t<DQ::ColsAtCompileTime == 1, int> = 0>
ArmState(const Eigen::MatrixBase<DQ>&) -> ArmState<typename DQ::Scalar, DQ::RowsAtCompileTime>;
/// `ArmState(q, qdot)`: Scalar and N from q.
template <typename DQ, typename DV, std::enable_if_t<DQ::ColsAtCompileTime == 1, int> = 0>
ArmState(const Eigen::MatrixBase<DQ>&, const Eigen::MatrixBase<DV>&)
    -> ArmState<typename DQ::Scalar, DQ::RowsAtCompileTime>;
/// `ArmState(q, qdot, qddot)`: Scalar and N from q.
template <typename DQ, typename DV, typename DA, std::enable_if_t<DQ::ColsAtCompileTime == 1, int> = 0>
ArmState(const Eigen::MatrixBase<DQ>&, const Eigen::MatrixBase<DV>&, const Eigen::MatrixBase<DA>&)
    -> ArmState<typename DQ::Scalar, DQ::RowsAtCompileTime>;

}  // namespace coopkin
