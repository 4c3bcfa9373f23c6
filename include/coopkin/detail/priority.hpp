// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file detail/priority.hpp
/// The two-level task-priority inverse of the symmetric solve (DualTaskPriority::relative_first): the relative rows
/// strictly above the absolute ones. Derivation: docs/math.md, "The symmetric formulation", task priority.

#include "../status.hpp"
#include "../types.hpp"
#include "dls.hpp"

namespace coopkin {
namespace detail {

/// Right inverse K of the 12 x N task matrix J = [J_a; J_r] (rows 0-5 absolute, 6-11 relative) with the relative
/// task first (Nakamura, Hanafusa & Yoshikawa 1987; Siciliano & Slotine 1991):
///   K b = J_r^+ b_r + Jh^+ (b_a - J_a J_r^+ b_r),   Jh = J_a (I - J_r^+ J_r),
/// each ^+ the damped inverse of DampingOptions (DampedInverse<S, N, 6>). With J_r^+ undamped, Jh^+'s range lies in
/// J_r's null space and the relative rows are met to rounding whatever Jh's damping gives up; with neither damped,
/// K = J^+ (the minimum-norm inverse of DampedInverse<S, N, 12>). With J_r^+ damped, P_r = I - J_r^+ J_r is not a
/// projector: Jh is J_a P_r^2 (each row projected twice) and solve() applies P_r once more to Jh^+'s part; K and
/// solve_transpose() stay each other's transpose. The status and sigma_min are the two 6-row blocks' (the smaller
/// sigma_min; sigma_min of J itself can be lower, by up to the factor 1 + ||J_a|| / sigma_min(J_r): docs/math.md).
/// The interface is DampedInverse's (compute, solve, solve_transpose, the status, sigma_min and damping).
/// Allocation: none for fixed N; for N = Eigen::Dynamic none after reserve(n).
template <typename Scalar, int N>
class PriorityInverse {
 public:
  using Matrix = Eigen::Matrix<Scalar, 12, N>;     ///< the task matrix J (12 x N)
  using RowVector = Eigen::Matrix<Scalar, 12, 1>;  ///< a right side b, [absolute; relative]
  using ColVector = Eigen::Matrix<Scalar, N, 1>;   ///< a solution x (joint space)

  /// Size the buffers for n columns once (run-time sizes; a no-op for fixed N). Allocates.
  void reserve(Eigen::Index n) {
    if constexpr (N == Eigen::Dynamic) {
      jr_.resize(6, n);
      jh_.resize(6, n);
      col_.resize(n);
      work_.resize(n);
      rel_.reserve(n);
      abs_.reserve(n);
    }
  }

  /// Factorise J_r, then Jh = J_a P_r (each row of J_a projected out of J_r's row space twice, as
  /// project_out_twice). Returns the worse status of the two inverses. J must outlive the solves.
  Status compute(const Matrix& J, const DampingOptions<Scalar>& opt) noexcept {
    J_ = &J;
    jr_ = J.template bottomRows<6>();
    jh_.resize(6, J.cols());  // a no-op once reserved (run-time sizes) and for fixed sizes
    const Status sr = rel_.compute(jr_, opt);
    for (int i = 0; i < 6; ++i) {
      col_ = J.row(i).transpose();
      project_out_twice(jr_, rel_, col_, work_);
      jh_.row(i) = col_.transpose();
    }
    const Status sa = abs_.compute(jh_, opt);
    return status_ = worst(sr, sa);
  }

  /// x = K b (damped as computed); x has J's column count.
  void solve(const RowVector& b, ColVector& x) const noexcept {
    const Vector6<Scalar> br = b.template tail<6>();
    rel_.solve(br, x);  // J_r^+ b_r
    const Vector6<Scalar> ra = b.template head<6>() - J_->template topRows<6>().lazyProduct(x);
    abs_.solve(ra, work_);  // y = Jh^+ (b_a - J_a J_r^+ b_r), in J_r's null space up to rounding
    // x = J_r^+ (b_r - J_r y) + y: y's rounding in J_r's row space is taken back out of the relative rows.
    const Vector6<Scalar> rr = br - jr_.lazyProduct(work_);
    rel_.solve(rr, x);
    x += work_;
  }

  /// t = K^T v (12 rows), the transpose of what solve() applies, K = [P Jh^+, J_r^+ - P Jh^+ J_a J_r^+] with
  /// P = I - J_r^+ J_r (a projector when J_r^+ is undamped, then P Jh^+ = Jh^+):
  /// t = [Jh^+T P^T v; J_r^+T (v - J_a^T Jh^+T P^T v)].
  RowVector solve_transpose(const ColVector& v) const noexcept {
    RowVector t;
    work_ = v;
    work_.noalias() -= jr_.transpose().lazyProduct(rel_.solve_transpose(v));  // P^T v
    const Vector6<Scalar> ta = abs_.solve_transpose(work_);
    work_ = v;
    work_.noalias() -= J_->template topRows<6>().transpose().lazyProduct(ta);
    t.template head<6>() = ta;
    t.template tail<6>() = rel_.solve_transpose(work_);
    return t;
  }

  Status status() const noexcept { return status_; }
  /// The status of J_r's inverse: ok when the relative rows are met to rounding.
  Status relative_status() const noexcept { return rel_.status(); }
  /// The smaller sigma_min of J_r and Jh (each a certified lower bound on its fast path).
  Scalar min_singular_value() const noexcept {
    return rel_.min_singular_value() < abs_.min_singular_value() ? rel_.min_singular_value()
                                                                 : abs_.min_singular_value();
  }
  /// The larger damping of the two inverses.
  Scalar damping() const noexcept { return rel_.damping() > abs_.damping() ? rel_.damping() : abs_.damping(); }

 private:
  const Matrix* J_{nullptr};
  Eigen::Matrix<Scalar, 6, N> jr_, jh_;  ///< J_r and Jh = J_a P_r
  DampedInverse<Scalar, N, 6> rel_, abs_;
  ColVector col_;
  mutable ColVector work_;  ///< the solves' buffer: one object per solve at a time (as the scratch it lives in)
  Status status_{Status::ok};
};

}  // namespace detail
}  // namespace coopkin
