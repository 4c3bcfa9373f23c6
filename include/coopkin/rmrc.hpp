// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file rmrc.hpp
/// Resolved motion rate control, the paper's position-and-pose adjustment layer (eqs 14-15): dq = J(q)^-1 dX,
/// as a singularity-robust damped least-squares step with a gain, a per-joint step bound and joint-limit clamping,
/// and a loop helper that iterates measure -> step with the history of errors (the paper's L3 in Figs 6-7).

#include <array>
#include <limits>
#include <cmath>
#include <cstdint>
#include <utility>

#include "chain.hpp"
#include "damping.hpp"
#include "detail/chain_pass.hpp"
#include "detail/dls.hpp"
#include "status.hpp"

namespace coopkin {

/// Options of rmrc_step.
template <typename Scalar>
struct RmrcOptions {
  DampingOptions<Scalar> damping{};     ///< singularity handling of the J inversion
  Scalar gain{Scalar(1)};               ///< fraction of the error removed per step (1 = full Newton step)
  Scalar max_joint_step{Scalar(0.05)};  ///< [rad or m] bound on |dq_i|; a longer step is scaled down as a whole
  /// [s] when > 0, joint i's step is also bounded by its speed limit times this period (per-joint bounds that let
  /// the servo finish the step within one period)
  Scalar period{Scalar(0)};
  /// keep q + dq inside the joint limits (each clamp reported; a joint already outside moves back by at most its
  /// step bound per step)
  bool clamp_to_limits{true};
  /// Damping valid, gain finite and >= 0, max_joint_step > 0 (infinite = no bound), period finite and >= 0.
  bool valid() const noexcept {
    using std::isfinite;
    return damping.valid() && isfinite(gain) && gain >= Scalar(0) && max_joint_step > Scalar(0) && isfinite(period) &&
           period >= Scalar(0);
  }
};

namespace detail {
/// Joint i's step bound in rmrc_step [rad or m]: max_joint_step, and speed limit * period when period > 0.
template <typename Scalar, int N>
Scalar rmrc_joint_bound(const Chain<Scalar, N>& chain, int i, const RmrcOptions<Scalar>& options) noexcept {
  Scalar bound = options.max_joint_step;
  if (options.period > Scalar(0)) {
    const Scalar v = chain.joint(i).limits().velocity * options.period;
    if (v < bound) bound = v;
  }
  return bound;
}
}  // namespace detail

/// Result of one RMRC step. dq is the increment actually commanded (after scaling and clamping), q_next = q + dq.
template <typename Scalar, int N>
struct RmrcStepResult {
  Status status{Status::ok};      ///< numerical outcome: ok, damped, singular (no move), invalid/non-finite input
  JointVector<Scalar, N> dq;      ///< commanded increment [rad or m], always finite
  JointVector<Scalar, N> q_next;  ///< q + dq [rad or m], always finite
  /// Per joint, what shaped the step: Limit::step (its unscaled step exceeded max_joint_step), Limit::velocity (it
  /// exceeded speed limit * period), Limit::position (q + dq was clamped onto a position limit).
  JointFlags<N> limits{};
  Diagnostics<Scalar> diagnostics{};  ///< sigma_min, damping, residual
  Scalar step_scale{Scalar(1)};       ///< factor applied to the whole step to respect the step bounds
  /// The step moved as solved: usable(status), no joint clamped at a position limit, and the step bounds left
  /// some motion (step_scale > 0: a joint whose bound is 0, e.g. a speed limit of 0, freezes the whole step). A
  /// step only scaled by the bounds keeps its direction and is ok.
  bool ok() const noexcept { return usable(status) && !limits.any(Limit::position) && step_scale > Scalar(0); }
};

/// The 0.2 name of RmrcStepResult.
template <typename Scalar, int N>
using RmrcStep [[deprecated("renamed RmrcStepResult in 0.3")]] = RmrcStepResult<Scalar, N>;

namespace detail {

/// Every buffer rmrc_solve works in (kept by RmrcSolver, sized once by reserve(): no heap per call).
template <typename Scalar, int N>
struct RmrcScratch {
  PassOut<Scalar, N> pass;
  DampedInverse<Scalar, N> inv;
  JointVector<Scalar, N> dir, dq, qn;
  /// Size every buffer for n joints (allocates; a no-op for fixed sizes).
  void reserve(Eigen::Index n) {
    if constexpr (N == Eigen::Dynamic) {
      pass.J.resize(6, n);
      inv.reserve(n);
      dir.resize(n);
      dq.resize(n);
      qn.resize(n);
    }
  }
};

/// The body of rmrc_step, in the buffers of ws; writes res (its vectors have the chain's size on return).
template <typename Scalar, int N, typename DQ>
Status rmrc_solve(const Chain<Scalar, N>& chain, const Eigen::MatrixBase<DQ>& q, const Vector6<Scalar>& error,
                  const RmrcOptions<Scalar>& options, RmrcStepResult<Scalar, N>& res,
                  RmrcScratch<Scalar, N>& ws) noexcept {
  using std::abs;
  const int n = chain.size();
  res.diagnostics = Diagnostics<Scalar>{};
  res.step_scale = Scalar(1);
  res.dq.setZero(n);
  res.q_next = JointVector<Scalar, N>::Zero(n);
  res.limits.reset(n);
  if (!chain.valid() || !options.valid() || q.size() != n || n < 6) {
    return Status::invalid_input;
  }
  if (!detail::all_finite(q) || !detail::all_finite(error)) {
    if (detail::all_finite(q)) res.q_next = q;
    return Status::non_finite_input;
  }
  detail::PassOut<Scalar, N>& pass = ws.pass;
  detail::chain_pass<detail::kJacobian>(chain, q, pass);
  detail::DampedInverse<Scalar, N>& inv = ws.inv;
  Vector3<Scalar> wrist_offset;  // wrist centre - tool origin, base coordinates (spherical wrists only)
  if (chain.has_spherical_wrist()) wrist_offset.noalias() = pass.R * chain.wrist_center_in_tool();
  Status st = inv.compute(pass.J, options.damping, chain.has_spherical_wrist() ? &wrist_offset : nullptr);
  // The step is solved as direction * magnitude: dq = gain * e_max * J^+ (error / e_max), so that a huge (finite)
  // error cannot overflow before the step bound below shortens it (equal to gain J^+ error up to rounding otherwise).
  using std::isfinite;
  const Scalar e_max = error.cwiseAbs().maxCoeff();
  const Scalar magnitude = e_max > Scalar(1) ? e_max : Scalar(1);
  JointVector<Scalar, N>& dir = ws.dir;
  dir.resize(n);
  Scalar unit_residual{0};
  const bool finite = detail::solve_checked(inv, pass.J, Vector6<Scalar>(error / magnitude), dir, unit_residual);
  res.diagnostics.min_singular_value = inv.min_singular_value();
  res.diagnostics.damping = inv.damping();
  if (!finite || st == Status::singular) {  // singular: hold, whatever path found it
    res.q_next = q;
    return Status::singular;
  }
  const Scalar full = options.gain * magnitude;  // the full step is full * dir (may be huge, is finite)
  res.diagnostics.residual_norm = unit_residual * full;
  if (!isfinite(res.diagnostics.residual_norm)) res.diagnostics.residual_norm = std::numeric_limits<Scalar>::max();
  // Per-joint step bound: scale the whole step (keeps its direction), and say which joints asked for more.
  Scalar scale = Scalar(1);
  for (int i = 0; i < n; ++i) {
    const Scalar a = abs(dir(i));
    if (!(a > Scalar(0))) continue;
    // |full * dir_i| > bound, tested without forming the product
    if (options.max_joint_step / full < a) res.limits.set(i, Limit::step);
    if (options.period > Scalar(0) && chain.joint(i).limits().velocity * options.period / full < a)
      res.limits.set(i, Limit::velocity);
    const Scalar bound = detail::rmrc_joint_bound(chain, i, options);
    if (bound / full < a) {
      const Scalar s = (bound / full) / a;
      if (s < scale) scale = s;
    }
  }
  JointVector<Scalar, N>& dq = ws.dq;
  dq = dir * (full * scale);
  res.step_scale = scale;
  if (!detail::all_finite(dq)) {  // only with an unbounded step (max_joint_step = inf) and a huge error
    res.q_next = q;
    return Status::invalid_input;
  }
  JointVector<Scalar, N>& qn = ws.qn;
  qn = q + dq;
  if (options.clamp_to_limits) {
    for (int i = 0; i < n; ++i) {
      const auto& l = chain.joint(i).limits();
      if (qn(i) < l.lower || qn(i) > l.upper) {
        // Onto the bound, but never further than the joint's step bound: a joint that starts outside its range
        // walks back at most max_joint_step (and speed limit * period) per step instead of jumping.
        Scalar d = (qn(i) < l.lower ? l.lower : l.upper) - q(i);
        const Scalar bound = detail::rmrc_joint_bound(chain, i, options);
        if (d > bound) d = bound;
        if (d < -bound) d = -bound;
        qn(i) = q(i) + d;
        // A joint that started inside stays inside: q + (bound - q) can round past the bound by an ulp.
        if (q(i) >= l.lower && q(i) <= l.upper) qn(i) = qn(i) < l.lower ? l.lower : qn(i) > l.upper ? l.upper : qn(i);
        res.limits.set(i, Limit::position);
      }
    }
  }
  res.q_next = qn;
  res.dq = qn - q;
  return st;
}

}  // namespace detail

/// Eqs 14-15: one RMRC increment dq = J^-1 dX (damped) for a pose error (use pose_error and express_error to build
/// it; dphi is a rotation vector, not Euler differences). The damped inverse is the one of slave_velocity
/// (docs/math.md): exact when well-conditioned, damped near singularities. No allocation for fixed N (RmrcSolver:
/// none for run-time sizes either).
/// Frames: error in the chain's base frame, dp at the tool origin.
/// \param chain the serial chain, chain.size() >= 6
/// \param q joint values [rad or m], chain.size() entries
/// \param error [dp [m]; dphi [rad, a rotation vector]]
/// \param options gain, damping, step bounds (period [s]), clamps
/// \return dq and q_next [rad or m], chain.size() entries, with status ok; damped; singular (the arm holds: dq = 0,
///         q_next = q, on every path); invalid_input (invalid chain or options, a wrong size, or an overflowing
///         unbounded step: dq = 0); non_finite_input (dq = 0, q_next = q if finite). `limits` reports step bounds
///         and position clamps per joint (any number of joints); a clamped step still moves (ok() is false).
template <typename Scalar, int N, typename DQ>
RmrcStepResult<Scalar, N> rmrc_step(const Chain<Scalar, N>& chain, const Eigen::MatrixBase<DQ>& q,
                                    const Vector6<Scalar>& error, const RmrcOptions<Scalar>& options = {}) noexcept {
  RmrcStepResult<Scalar, N> res;
  detail::RmrcScratch<Scalar, N> ws;
  res.status = detail::rmrc_solve(chain, q, error, options, res, ws);
  return res;
}

/// Options of rmrc_loop.
template <typename Scalar>
struct RmrcLoopOptions {
  RmrcOptions<Scalar> step{};               ///< options of every step
  int max_iterations{20};                   ///< bound on the steps (measurements: max_iterations + 1)
  Scalar position_tolerance{Scalar(5e-5)};  ///< [m] stop when |dp| is below this ...
  Scalar rotation_tolerance{Scalar(1e-3)};  ///< [rad] ... and |dphi| below this
  /// Step options valid, max_iterations >= 0, tolerances finite and > 0.
  bool valid() const noexcept {
    using std::isfinite;
    return step.valid() && max_iterations >= 0 && isfinite(position_tolerance) && position_tolerance > Scalar(0) &&
           isfinite(rotation_tolerance) && rotation_tolerance > Scalar(0);
  }
};

/// One entry of the loop history: the measured error before the step of that iteration.
template <typename Scalar>
struct RmrcHistoryEntry {
  Scalar position_error{0};  ///< |dp| [m]
  Scalar rotation_error{0};  ///< |dphi| [rad]
};

/// Result of rmrc_loop. history[0 .. count) holds the error measured before each step, and history[count - 1]
/// the final measurement (Capacity bounds the iterations that are recorded; later ones still run).
template <typename Scalar, int N, int Capacity = 64>
struct RmrcLoopResult {
  Status status{Status::not_converged};  ///< ok (tolerances met), not_converged (bound hit), or the failing step's
  JointVector<Scalar, N> q;              ///< last commanded configuration [rad or m]
  /// iterations = steps taken; sigma_min, damping and residual_norm of the last step solved (the one that ended the
  /// loop when it was not usable; 0 before the first)
  Diagnostics<Scalar> diagnostics{};
  std::array<RmrcHistoryEntry<Scalar>, Capacity> history{};  ///< finite measured errors, oldest first
  int count{0};                                              ///< entries of history in use
  /// usable(status): the tolerances were met (the loop ends ok, or with a step's unusable status).
  bool ok() const noexcept { return usable(status); }
};

/// Iterate measure -> rmrc_step -> command until `converged(e)` says the measured error e is good enough: the loop
/// of rmrc_loop with the caller's stop criterion instead of the tolerances on |dp| and |dphi| (for a criterion that
/// is not a norm of e, such as the bolt/nut misalignment of eq 19 that the measurement callback computes). The
/// options' tolerances do not stop this loop (options.valid() is still checked, as for rmrc_loop); the rest is as
/// rmrc_loop. Eqs 14-15 iterated.
/// \param chain the serial chain
/// \param q0 the first configuration [rad or m], chain.size() entries
/// \param measure measure(q) -> [dp [m]; dphi [rad]] in the chain's base frame, as rmrc_loop's
/// \param converged converged(e) -> bool on that 6-vector, called once per finite measurement, before the step
/// \param options step options and max_iterations (the tolerances are not used)
/// \return q and up to Capacity history entries, with status ok (converged said so); the other statuses as
///         rmrc_loop (not_converged, the failing step's, non_finite_input, invalid_input)
/// \pre converged is callable with a const Vector6<Scalar>& and returns something convertible to bool
template <int Capacity = 64, typename Scalar, int N, typename DQ, typename Measure, typename Converged>
RmrcLoopResult<Scalar, N, Capacity> rmrc_loop_until(const Chain<Scalar, N>& chain, const Eigen::MatrixBase<DQ>& q0,
                                                    Measure&& measure, Converged&& converged,
                                                    const RmrcLoopOptions<Scalar>& options = {}) {
  RmrcLoopResult<Scalar, N, Capacity> res;
  res.q.setZero(chain.size());
  if (!options.valid() || q0.size() != chain.size()) {
    res.status = Status::invalid_input;
    return res;
  }
  res.q = q0;
  if (!detail::all_finite(q0)) {
    res.q.setZero(chain.size());
    res.status = Status::non_finite_input;
    return res;
  }
  for (int it = 0;; ++it) {
    const Vector6<Scalar> e = measure(static_cast<const JointVector<Scalar, N>&>(res.q));
    if (!detail::all_finite(e)) {  // not recorded: the history holds finite measurements only
      res.status = Status::non_finite_input;
      return res;
    }
    const Scalar ep = detail::safe_norm(e.template head<3>()), er = detail::safe_norm(e.template tail<3>());
    if (res.count < Capacity) res.history[static_cast<std::size_t>(res.count++)] = {ep, er};
    if (static_cast<bool>(converged(static_cast<const Vector6<Scalar>&>(e)))) {
      res.status = Status::ok;
      return res;
    }
    if (it >= options.max_iterations) {
      res.status = Status::not_converged;
      return res;
    }
    const auto step = rmrc_step(chain, res.q, e, options.step);
    if (!usable(step.status)) {  // the diagnostics of the step that ended the loop, with the steps taken
      res.status = step.status;
      const int taken = res.diagnostics.iterations;
      res.diagnostics = step.diagnostics;
      res.diagnostics.iterations = taken;
      return res;
    }
    res.q = step.q_next;
    res.diagnostics = step.diagnostics;
    res.diagnostics.iterations = it + 1;
  }
}

/// Iterate measure -> rmrc_step -> command. `measure(q)` returns the pose error [dp; dphi] in the chain base frame
/// after the arm was commanded to q (in a real cell: wait for the servo, read the tracker, convert). Stops at the
/// tolerances, at max_iterations, or when a step is not usable (singular, invalid). A clamped step (Limit::position)
/// still moves and the loop goes on; if it cannot make progress the iteration bound ends it. rmrc_loop_until takes
/// another stop criterion. Eqs 14-15 iterated (the paper's L3 loop, Figs 6-7).
/// \param chain the serial chain
/// \param q0 the first configuration [rad or m], chain.size() entries
/// \param measure measure(q) -> the pose error [dp [m]; dphi [rad]] in the chain's base frame, as rmrc_step's
/// \param options step options, max_iterations, tolerances [m, rad]
/// \return the last commanded q (chain.size() entries) and up to Capacity history entries, with status ok
///         (tolerances met); not_converged (max_iterations steps); the failing step's status (singular,
///         invalid_input, ...); non_finite_input (a measurement or q0 held NaN/Inf; not recorded in history);
///         invalid_input (invalid options or q0 size)
/// \pre measure is callable with a const JointVector<Scalar, N>& and returns a 6-vector
template <int Capacity = 64, typename Scalar, int N, typename DQ, typename Measure>
RmrcLoopResult<Scalar, N, Capacity> rmrc_loop(const Chain<Scalar, N>& chain, const Eigen::MatrixBase<DQ>& q0,
                                              Measure&& measure, const RmrcLoopOptions<Scalar>& options = {}) {
  const auto within = [&](const Vector6<Scalar>& e) {
    return detail::safe_norm(e.template head<3>()) <= options.position_tolerance &&
           detail::safe_norm(e.template tail<3>()) <= options.rotation_tolerance;
  };
  return rmrc_loop_until<Capacity>(chain, q0, std::forward<Measure>(measure), within, options);
}

}  // namespace coopkin

// Precompiled instances (coopkin::instances, detail/instances.hpp): declared here, defined in the library.
#if defined(COOPKIN_EXTERN_INSTANCES) && !defined(COOPKIN_DEFINE_INSTANCES)
#include "detail/instances.hpp"
namespace coopkin {
COOPKIN_INSTANCES_FOR_CHAINS(COOPKIN_INSTANCES_RMRC, extern, double)
COOPKIN_INSTANCES_FOR_CHAINS(COOPKIN_INSTANCES_RMRC, extern, float)
}  // namespace coopkin
#endif
