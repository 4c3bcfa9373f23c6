// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file redundancy.hpp
/// Secondary objectives of a redundant slave (N > 6 joints): a joint velocity z(q) that the constraint solves add in
/// the null space of the slave Jacobian, q1dot = J^+ b + (I - J^+ J) z, consistently at acceleration level
/// (docs/math.md, "Redundant slaves"). The task (eqs 8-13) is unchanged by it.

#include <cmath>
#include <cstdint>
#include <limits>

#include "chain.hpp"
#include "types.hpp"

namespace coopkin {

/// Which secondary joint velocity z(q) a redundant slave follows in the null space (KDL's
/// ChainIkSolverVel_pinv_nso idea, for the closed chain). Both are gradient descents z = -alpha grad H of a cost H,
/// so the null-space term never increases H to first order (grad H . N z = -alpha |N grad H|^2 <= 0).
/// i indexes the joints with a finite range [l_i, u_i], c_i = (l_i + u_i) / 2, rho_i = (u_i - l_i) / 2,
/// k = NullSpaceOptions::gain [1/s]:
enum class NullSpaceObjective : std::uint8_t {
  none = 0,  ///< z = 0: the minimum-norm solution (the default)
  /// H = sum (q_i - c_i)^2 / 2, z_i = -k (q_i - c_i): each joint drawn toward the middle of its range.
  joint_centering,
  /// H = sum rho_i^2 / ((u_i - q_i)(q_i - l_i)) (Zghal et al. 1990: 1 at mid-range, infinite at a limit),
  /// z = -(k / 2) m grad H with m the mean of rho_i^2: about -k (m / rho_i^2)(q_i - c_i) near the middle, growing as
  /// 1 / (distance to the limit)^2 near either limit.
  joint_limit_avoidance,
};

/// Options of the null-space objective (CooperationOptions::null_space).
template <typename Scalar>
struct NullSpaceOptions {
  NullSpaceObjective objective{NullSpaceObjective::none};  ///< what z(q) is
  Scalar gain{Scalar(1)};                                  ///< k [1/s], finite and >= 0 (0 = no secondary motion)
  /// gain finite and >= 0, objective a listed value (the solves answer Status::invalid_input otherwise).
  bool valid() const noexcept {
    using std::isfinite;
    return isfinite(gain) && gain >= Scalar(0) && static_cast<std::uint8_t>(objective) <= 2u;
  }
};

namespace detail {

/// The objective's joint velocity z(q) and its time derivative zdot = (dz/dq) qdot along the motion qdot, added to
/// z and zdot (the caller initialises them: zero, or a user-given null-space velocity and its rate).
/// Joints without a finite range, with a half range above kMaxHalfRange (unlimited in practice) or with a zero speed
/// limit (locked) get no term. Each term's speed cap is the joint's speed limit, or k rho_i where that limit is
/// infinite; when some |z_i| would exceed its cap, the whole term is scaled down uniformly until it does not (its
/// direction, and so the descent, is kept; zdot is then that of the scaled term). Joints on or beyond a limit, or
/// so close to one that the gradient overflows, are pushed inward at their caps and the others get no term (H is
/// not defined there).
template <typename Scalar, int N, typename DQ, typename DV>
void add_null_space_objective(const Chain<Scalar, N>& chain, const NullSpaceOptions<Scalar>& o,
                              const Eigen::MatrixBase<DQ>& q, const Eigen::MatrixBase<DV>& qd,
                              JointVector<Scalar, N>& z, JointVector<Scalar, N>& zd) noexcept {
  using std::abs;
  using std::isfinite;
  if (o.objective == NullSpaceObjective::none || o.gain == Scalar(0)) return;
  constexpr Scalar kMaxHalfRange = Scalar(1e3);  // [rad or m]
  const int n = chain.size();
  const Scalar k = o.gain;
  const bool centering = o.objective == NullSpaceObjective::joint_centering;
  auto half_range = [&](int i) {
    const JointLimits<Scalar>& l = chain.joint(i).limits();
    return Scalar(0.5) * l.upper - Scalar(0.5) * l.lower;
  };
  auto ranged = [&](int i) {
    const JointLimits<Scalar>& l = chain.joint(i).limits();
    const Scalar rho = half_range(i);
    return isfinite(l.lower) && isfinite(l.upper) && rho > Scalar(0) && rho <= kMaxHalfRange && l.velocity != Scalar(0);
  };
  auto cap_of = [&](int i) {
    const Scalar v = chain.joint(i).limits().velocity;
    if (isfinite(v)) return v;
    const Scalar c = k * half_range(i);
    return isfinite(c) ? c : std::numeric_limits<Scalar>::max();
  };
  // m: the mean squared half range (joint_limit_avoidance's common metric; <= kMaxHalfRange^2, no overflow).
  Scalar m = 0;
  int ranged_count = 0;
  for (int i = 0; i < n; ++i) {
    if (!ranged(i)) continue;
    const Scalar rho = half_range(i);
    m += rho * rho;
    ++ranged_count;
  }
  if (ranged_count == 0) return;
  m /= Scalar(ranged_count);
  // t_i = the term's z_i, g_i = dt_i/dq_i (H is separable: the Hessian is diagonal), formed per joint where needed
  // (no work vectors: run-time sizes allocate nothing). Returns edge: 0, or -1 / +1 for joint i on or beyond its
  // lower / upper limit (or a gradient that overflows); t and g are 0 for joints that are not ranged.
  auto term = [&](int i, Scalar& t, Scalar& g) -> int {
    t = g = Scalar(0);
    if (!ranged(i)) return 0;
    const JointLimits<Scalar>& l = chain.joint(i).limits();
    const Scalar c = Scalar(0.5) * l.lower + Scalar(0.5) * l.upper, rho = half_range(i);
    if (centering) {
      t = -k * (q(i) - c);
      g = -k;
      return isfinite(t) ? 0 : (q(i) < c ? -1 : 1);
    }
    // x = (q - l) / rho, y = (u - q) / rho (x + y = 2): H_i = 1 / (x y), dH_i/dq = (x - y) / (rho (x y)^2),
    // d2H_i/dq2 = 2 (x y + (x - y)^2) / (rho^2 (x y)^3); z_i = -(k / 2) m dH_i/dq.
    const Scalar x = (q(i) - l.lower) / rho, y = (l.upper - q(i)) / rho;
    if (x > Scalar(0) && y > Scalar(0)) {
      const Scalar p = x * y;
      t = -Scalar(0.5) * k * (m / rho) * (x - y) / (p * p);
      g = -k * (m / (rho * rho)) * (p + (x - y) * (x - y)) / (p * p * p);
      if (isfinite(t) && isfinite(g)) return 0;
    }
    return x < y ? -1 : 1;
  };
  bool any_edge = false;
  for (int i = 0; i < n && !any_edge; ++i) {
    Scalar t, g;
    any_edge = term(i, t, g) != 0;
  }
  if (any_edge) {  // inward at the cap, every such joint; no gradient for the others
    for (int i = 0; i < n; ++i) {
      Scalar t, g;
      const int edge = term(i, t, g);
      if (edge != 0) z(i) += edge < 0 ? cap_of(i) : -cap_of(i);
    }
    return;
  }
  // Uniform scale alpha = min(1, min_i cap_i / |t_i|) keeps every term within its cap; where it binds at joint j,
  // d alpha/dt = -alpha (sign(t_j) g_j qd_j) / |t_j|.
  Scalar alpha = 1;
  int bind = -1;
  Scalar t_bind = 0, g_bind = 0;
  for (int i = 0; i < n; ++i) {
    Scalar t, g;
    (void)term(i, t, g);
    const Scalar a = abs(t);
    if (a > Scalar(0) && a * alpha > cap_of(i)) {
      alpha = cap_of(i) / a;
      bind = i;
      t_bind = t;
      g_bind = g;
    }
  }
  Scalar alpha_dot = 0;
  if (bind >= 0) {
    const Scalar sgn = t_bind > Scalar(0) ? Scalar(1) : Scalar(-1);
    alpha_dot = -alpha * sgn * g_bind * qd(bind) / abs(t_bind);  // t and g finite here, alpha <= 1
  }
  for (int i = 0; i < n; ++i) {
    Scalar t, g;
    (void)term(i, t, g);
    z(i) += alpha * t;
    zd(i) += alpha * g * qd(i) + alpha_dot * t;
  }
}

}  // namespace detail
}  // namespace coopkin
