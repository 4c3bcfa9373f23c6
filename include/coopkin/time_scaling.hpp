// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file time_scaling.hpp
/// Limit-aware time scaling of a master plan (docs/math.md, "Limit-aware time scaling"): the master follows a
/// nominal plan q2(tau) in plan time tau, and real time runs with tau_dot = s (the scale, 1 = nominal speed) and
/// tau_ddot = sdot. The slave's rates are then q1dot = s V and q1ddot = s^2 A + sdot V, with V and A the slave
/// velocity and acceleration of the nominal plan (s = 1, sdot = 0). slave_time_scaling returns V, A, the largest
/// steady scale the slave's speed and acceleration limits allow here, and the path accelerations sdot that keep
/// every slave acceleration within its limit at the current scale: the numbers a plan runner needs to slow the
/// master down instead of only seeing a limit flag.

#include <cmath>
#include <limits>

#include "chain.hpp"
#include "constants.hpp"
#include "cooperation.hpp"
#include "grasp.hpp"
#include "pair.hpp"
#include "state.hpp"
#include "status.hpp"
#include "types.hpp"

namespace coopkin {

/// Result of slave_time_scaling. s (`scale`) is dimensionless (plan seconds per real second), sdot in 1/s.
/// "No bound" is +-infinity in sdot_min / sdot_max (the only non-finite outputs: when no joint bounds that side,
/// or a bound overflows for a tiny V_i); every other field is always finite. When the status is not usable there is no
/// scale: max_scale = 0, limiting_joint = -1, the interval is empty (sdot_min = sdot_max = 0, feasible false).
template <typename Scalar, int N>
struct TimeScalingResult {
  Status status{Status::ok};  ///< numerical outcome, see slave_time_scaling
  /// V = dq1/dtau: slave joint velocities of the nominal plan (s = 1) [rad/s or m/s]; at scale s, q1dot = s V.
  JointVector<Scalar, N> qdot_nominal;
  /// A: slave joint accelerations of the nominal plan (s = 1, sdot = 0, slave qdot = V) [rad/s^2 or m/s^2]; at
  /// scale s and path acceleration sdot, q1ddot = s^2 A + sdot V.
  JointVector<Scalar, N> qddot_nominal;
  /// Largest s in [0, 1] with s |V_i| <= v_i and s^2 |A_i| <= a_i for every joint i (sdot = 0: the steady speed the
  /// slave can hold here) [dimensionless]; 1 when the nominal plan is feasible, 0 without a usable solve.
  Scalar max_scale{0};
  int limiting_joint{-1};            ///< slave joint whose limit sets max_scale < 1; -1 when max_scale = 1 (or none)
  Limit limiting_kind{Limit::none};  ///< Limit::velocity or Limit::acceleration of limiting_joint; none with -1
  Scalar scale{0};  ///< the scale s the fields below are for: the input (0 if it was not finite) [dimensionless]
  /// Smallest path acceleration sdot [1/s] keeping every |s^2 A_i + sdot V_i| <= a_i at scale s; -infinity when no
  /// joint bounds it; 0 when the interval is empty (feasible false).
  Scalar sdot_min{0};
  /// Largest such sdot [1/s]; +infinity when no joint bounds it; 0 when the interval is empty (feasible false).
  Scalar sdot_max{0};
  /// [sdot_min, sdot_max] is non-empty: some sdot keeps every slave acceleration within its limit at scale s.
  /// Always true when s <= max_scale (sdot = 0 then qualifies).
  bool feasible{false};
  bool speed_feasible{false};  ///< s |V_i| <= v_i for every joint: scale s keeps every slave speed within its limit
  Diagnostics<Scalar> diagnostics{};  ///< of the velocity solve: sigma_min of J_s, damping, residual_norm

  /// Scale s may be run as is: usable(status), its speeds within the limits and a non-empty sdot interval.
  bool ok() const noexcept { return usable(status) && feasible && speed_feasible; }
};

/// The 0.2 name of TimeScalingResult.
template <typename Scalar, int N>
using TimeScaling [[deprecated("renamed TimeScalingResult in 0.3")]] = TimeScalingResult<Scalar, N>;

namespace detail {

/// The limit arithmetic of slave_time_scaling (docs/math.md, "Limit-aware time scaling"), on finite V and A.
template <typename Scalar, int NS>
void scale_bounds(const Chain<Scalar, NS>& slave, Scalar s, TimeScalingResult<Scalar, NS>& r) noexcept {
  using std::abs;
  using std::sqrt;
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  const Scalar eps = Constants<Scalar>::epsilon();
  // Steady scale: the smallest per-joint bound below 1; ties keep the lower joint, velocity before acceleration.
  // The comparisons are written so that an infinite limit never bounds and a zero limit bounds to 0.
  Scalar best{1};
  r.speed_feasible = true;
  Scalar lo = -inf, hi = inf;
  bool feasible = true;
  for (int i = 0; i < slave.size(); ++i) {
    const JointLimits<Scalar>& l = slave.joint(i).limits();
    const Scalar V = r.qdot_nominal(i), A = r.qddot_nominal(i);
    const Scalar aV = abs(V), aA = abs(A);
    // Each bound is rounded down until the checks below (the same expressions) pass at it: then s <= max_scale
    // gives speed_feasible and feasible exactly, in floating point too.
    if (aV > Scalar(0) && aV * best > l.velocity) {
      Scalar b = l.velocity / aV;
      for (int k = 0; k < 4 && aV * b > l.velocity; ++k) b -= b * eps;
      if (aV * b > l.velocity) b = Scalar(0);
      best = b < best ? b : best;
      r.limiting_joint = i;
      r.limiting_kind = Limit::velocity;
    }
    if (aA > Scalar(0) && (aA * best) * best > l.acceleration) {
      Scalar b = sqrt(l.acceleration / aA);
      for (int k = 0; k < 4 && (aA * b) * b > l.acceleration; ++k) b -= b * eps;
      if ((aA * b) * b > l.acceleration) b = Scalar(0);
      best = b < best ? b : best;
      r.limiting_joint = i;
      r.limiting_kind = Limit::acceleration;
    }
    // Speed at the given scale (s V_i overflows to infinity only beyond any finite limit).
    if (!(V == Scalar(0) || aV * s <= l.velocity)) r.speed_feasible = false;
    // Path acceleration interval: -a_i - s^2 A_i <= sdot V_i <= a_i - s^2 A_i.
    if (!(l.acceleration < inf)) continue;                      // no acceleration limit: no bound from this joint
    const Scalar c = A == Scalar(0) ? Scalar(0) : (A * s) * s;  // s^2 A_i, +-inf only on overflow
    if (V == Scalar(0)) {
      if (!(abs(c) <= l.acceleration)) feasible = false;
      continue;
    }
    Scalar low = (-l.acceleration - c) / V, high = (l.acceleration - c) / V;
    if (V < Scalar(0)) {
      const Scalar t = low;
      low = high;
      high = t;
    }
    // A bound beyond the scalar's range: an unreachable side (low = +inf, high = -inf) empties the interval, an
    // overflow toward the open side (low = -inf, high = +inf) bounds nothing.
    if (!(low < inf) || !(high > -inf)) feasible = false;
    lo = low > lo ? low : lo;
    hi = high < hi ? high : hi;
  }
  r.max_scale = best;
  if (best >= Scalar(1)) {
    r.max_scale = Scalar(1);
    r.limiting_joint = -1;
    r.limiting_kind = Limit::none;
  }
  r.feasible = feasible && lo <= hi;
  r.sdot_min = r.feasible ? lo : Scalar(0);
  r.sdot_max = r.feasible ? hi : Scalar(0);
}

}  // namespace detail

namespace detail {

/// The body of slave_time_scaling, on the slave's joint vector.
template <typename Scalar, int NM, int NS, typename DS>
TimeScalingResult<Scalar, NS> slave_time_scaling_at(const CooperativePair<Scalar, NM, NS>& pair,
                                                    const ArmState<Scalar, NM>& master_nominal,
                                                    const Eigen::MatrixBase<DS>& q_slave,
                                                    const Grasp<Scalar>& grasp_nominal, Scalar scale,
                                                    const CooperationOptions<Scalar>& options) noexcept {
  using std::isfinite;
  const Eigen::Index ns = pair.slave().size();
  TimeScalingResult<Scalar, NS> r;
  r.qdot_nominal.setZero(ns);
  r.qddot_nominal.setZero(ns);
  r.scale = isfinite(scale) ? scale : Scalar(0);
  // Sizes first: a wrong-sized vector must not be bound to a fixed-size state.
  if (!(isfinite(scale) && scale >= Scalar(0)) || !options.valid() || q_slave.size() != ns ||
      !master_nominal.has_size(pair.master().size())) {
    r.status = Status::invalid_input;
    return r;
  }
  // The scaling holds for the feed-forward solve only: every option but the damping keeps its default (no feedback
  // gains, no null-space objective of a redundant slave; so also options added later, whose defaults are the plain
  // solve), and no limit flags (the limits are this function's business).
  CooperationOptions<Scalar> o{};
  o.damping = options.damping;
  o.check_limits = false;
  const VelocityResult<Scalar, NS> v =
      slave_velocity_at(pair, master_nominal.q, master_nominal.qdot, q_slave, grasp_nominal, o, {});
  r.diagnostics = v.diagnostics;
  r.qdot_nominal = v.qdot;
  r.status = v.status;
  if (v.status == Status::invalid_input || v.status == Status::non_finite_input) return r;
  const ArmState<Scalar, NS> at_nominal(q_slave, v.qdot);  // A is taken at slave qdot = V
  const AccelerationResult<Scalar, NS> a = slave_acceleration(pair, master_nominal, at_nominal, grasp_nominal, o);
  r.qddot_nominal = a.qddot;
  r.status = worst(v.status, a.status);
  if (!usable(r.status)) return r;
  scale_bounds<Scalar, NS>(pair.slave(), scale, r);
  return r;
}

}  // namespace detail

/// Limit-aware time scaling of the master plan at one instant: how fast the master may run its plan here. The master
/// follows a nominal plan q2(tau); real time runs with tau_dot = s, tau_ddot = sdot, and the slave's rates are
///   q1dot = s V,   q1ddot = s^2 A + sdot V,
/// V = slave_velocity and A = slave_acceleration (at slave qdot = V) of the nominal plan (s = 1, sdot = 0). Against
/// the slave's limits v_i (speed) and a_i (acceleration):
///   max_scale = the largest s in [0, 1] with s |V_i| <= v_i and s^2 |A_i| <= a_i (sdot = 0), with the joint and
///   kind (Limit::velocity or Limit::acceleration) that bound it;
///   [sdot_min, sdot_max] = every sdot with |s^2 A_i + sdot V_i| <= a_i for all i, at the given scale s (a joint with
///   V_i = 0 bounds no sdot but empties the interval when s^2 |A_i| > a_i; infinite limits bound nothing: the
///   interval's sides are then +-infinity).
/// The solves use options.damping and the defaults of every other option (no feedback gains, no null-space objective,
/// no limit flags), whatever `options` says: what a controller adds on top of the plain solve is outside these
/// bounds. Position limits are not considered (they do not depend on s at this instant). The answer is local:
/// braking ahead of a faster stretch of the plan needs look-ahead. Why all this holds: docs/math.md, "Limit-aware
/// time scaling". Two factorisations of J_s, O(joints) besides; no allocation for fixed sizes, no exceptions.
/// Eqs 8-13 under the time scaling tau_dot = s. Frames: the constraint is formed in O2 and solved in O1; grasp in T2.
/// \param pair the two chains and the slave base O2_T_O1
/// \param master_nominal master state of the nominal plan: q2, q2' = dq2/dtau, q2'' = d2q2/dtau2 (rates per plan
///        second: rad/s, m/s, rad/s^2, m/s^2 at s = 1), pair.master().size() entries each
/// \param slave slave state: q [rad or m], pair.slave().size() entries (its rates are not read: the scaling forms
///        them)
/// \param grasp_nominal the grasp (r, theta) with r', r'', theta', theta'' w.r.t. plan time tau, in T2
/// \param scale current scale s = dtau/dt [dimensionless], finite and >= 0 (may exceed 1)
/// \param options its damping (of the J_s inversion) is used; it must be valid() as a whole
/// \return V [rad/s or m/s] and A [rad/s^2 or m/s^2] of the slave's size, max_scale and [sdot_min, sdot_max] [1/s],
///         with status ok; damped (usable: the damped solves scale exactly the same way); singular, invalid_input
///         (invalid pair or options, size mismatch, or finite inputs whose demanded twist or acceleration
///         overflows), non_finite_input: from the solves (the worse of the two), with no scale (max_scale = 0,
///         interval empty; V and A as the solves returned them: zeros, or damped values for singular);
///         invalid_input also for a scale that is negative or not finite (V = A = 0). A usable status with an empty
///         interval, or a scale over the speed limits, is reported by feasible / speed_feasible (ok() false), not by
///         the status.
template <typename Scalar, int NM, int NS>
TimeScalingResult<Scalar, NS> slave_time_scaling(const CooperativePair<Scalar, NM, NS>& pair,
                                                 const ArmState<Scalar, NM>& master_nominal,
                                                 const ArmState<Scalar, NS>& slave, const Grasp<Scalar>& grasp_nominal,
                                                 Scalar scale,
                                                 const CooperationOptions<Scalar>& options = {}) noexcept {
  return detail::slave_time_scaling_at(pair, master_nominal, slave.q, grasp_nominal, scale, options);
}

/// The 0.2 form of slave_time_scaling (slave joints as a vector), kept for one release.
/// \param pair, master_nominal, grasp_nominal, scale, options the arguments of slave_time_scaling
/// \param q_slave slave joints (slave.q of slave_time_scaling)
/// \return slave_time_scaling's result and statuses
/// \see slave_time_scaling
template <typename Scalar, int NM, int NS, typename DS>
[[deprecated(
    "0.3: slave_time_scaling(pair, master_nominal, ArmState(q_slave), grasp_nominal, scale, "
    "options)")]] TimeScalingResult<Scalar, NS>
slave_time_scaling(const CooperativePair<Scalar, NM, NS>& pair, const ArmState<Scalar, NM>& master_nominal,
                   const Eigen::MatrixBase<DS>& q_slave, const Grasp<Scalar>& grasp_nominal, Scalar scale,
                   const CooperationOptions<Scalar>& options = {}) noexcept {
  return detail::slave_time_scaling_at(pair, master_nominal, q_slave, grasp_nominal, scale, options);
}

}  // namespace coopkin

// Precompiled instances (coopkin::instances, detail/instances.hpp): declared here, defined in the library.
#if defined(COOPKIN_EXTERN_INSTANCES) && !defined(COOPKIN_DEFINE_INSTANCES)
#include "detail/instances.hpp"
namespace coopkin {
COOPKIN_INSTANCES_FOR_PAIRS(COOPKIN_INSTANCES_TIME_SCALING, extern, double)
COOPKIN_INSTANCES_FOR_PAIRS(COOPKIN_INSTANCES_TIME_SCALING, extern, float)
}  // namespace coopkin
#endif
