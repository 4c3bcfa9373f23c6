// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file detail/saturation.hpp
/// Saturation in the Null Space (SNS; Flacco, De Luca and Khatib, IEEE T-RO 31(3) 2015, Algorithm 1) for one task
/// J x = s t + r of M rows (6: the master/slave solves; 12: the symmetric solve) on joint rates x (velocities or
/// accelerations) held in a box lo <= x <= hi: joints that would
/// leave their box are saturated at its side one by one and the task is met with the others; when the search finds
/// no such set, the task part t is scaled by the largest s the best set found allows. With one redundant degree of
/// freedom (M + 1 joints) the search is exact: it scales only where no set exists (test_saturation checks every tick
/// against an exact interval test). With more it is SNS's greedy order with swaps, and can scale where a set exists
/// (a review measured 20 of 3,000 random 8-joint states, 23 of 3,000 9-joint ones). hold_levels() is the one
/// implementation both formulations call: the boxes, the velocity and acceleration levels and their link. Internal;
/// docs/math.md, "Limits held as constraints".

#include <algorithm>
#include <cmath>
#include <limits>

#include "../chain.hpp"
#include "../types.hpp"
#include "dls.hpp"
#include "limits.hpp"

namespace coopkin {
namespace detail {

/// The buffers of saturate(): sized once by reserve() for run-time sizes.
template <typename Scalar, int N, int M = 6>
struct SaturationScratch {
  Eigen::Matrix<Scalar, M, N> Jw;  ///< J with the saturated joints' columns zeroed (J W)
  JointVector<Scalar, N> lo, hi;   ///< the box of each joint's rate
  JointVector<Scalar, N> fixed;    ///< the saturated joints' rates (0 for free joints)
  JointVector<Scalar, N> free;     ///< 1 for a free joint, 0 for a saturated one (the diagonal of W)
  JointVector<Scalar, N> a, c;     ///< x = s a + c: a = (J W)^+ t, c the rest
  JointVector<Scalar, N> best_fixed, best_free;
  JointVector<Scalar, N> released;  ///< 1 for a joint a swap has released (never saturated again by a swap)
  JointVector<Scalar, N> seed_fixed, seed_free;  ///< the set hold() started from
  void reserve(Eigen::Index n) {
    if constexpr (N == Eigen::Dynamic) {
      Jw.resize(M, n);
      for (JointVector<Scalar, N>* v :
           {&lo, &hi, &fixed, &free, &a, &c, &best_fixed, &best_free, &released, &seed_fixed, &seed_free})
        v->resize(n);
    }
  }
  /// Every joint free, none fixed.
  void release_all(Eigen::Index n) {
    free.setOnes(n);
    fixed.setZero(n);
  }
};

/// How a saturated set's J W is inverted: without damping (damping is for speeds near a singularity, and the boxes
/// bound every speed here; an exact solution that leaves a box is handled as any other), refused below
/// sigma_min = sqrt(eps) ||J||_F or the user's singular_threshold if that is lower (kappa eps stays below sqrt(eps),
/// far from where the solve stops being exact).
template <typename Scalar, int N, int M>
DampingOptions<Scalar> saturated_set_damping(const DampingOptions<Scalar>& damping,
                                             const Eigen::Matrix<Scalar, M, N>& J) noexcept {
  DampingOptions<Scalar> exact = damping;
  exact.damping_threshold = Scalar(0);
  exact.singular_threshold = std::min(damping.singular_threshold, std::sqrt(Constants<Scalar>::epsilon()) * J.norm());
  return exact;
}

/// J W into w.Jw.
template <typename Scalar, int N, int M>
void mask_columns(const Eigen::Matrix<Scalar, M, N>& J, SaturationScratch<Scalar, N, M>& w) noexcept {
  w.Jw = J;
  for (Eigen::Index i = 0; i < J.cols(); ++i)
    if (w.free(i) == Scalar(0)) w.Jw.col(i).setZero();
}

/// SNS on x: J x = s t + r with the saturated joints at their w.fixed rates and the free ones solved by the damped
/// inverse of J W (inv, factorised on w.Jw, or on J when every joint is free, by the caller), plus the null-space
/// term null_term(u) adds for the current set (u on entry: 0; it must write only free joints and project with
/// inv). On return x holds the rates, scale the task's s in [0, 1] (1 when the task is met), and the result the
/// status of the last factorisation. Bounded: at most 2 N + 3 factorisations (N - M saturations, at most N swaps).
/// st0 is the factorisation status with every joint free (with `damping`); a saturated set's J W is factorised
/// without damping, and one that is singular (or worse than st0) has lost rank.
template <typename Scalar, int N, int M, typename NullTerm>
Status saturate(const Eigen::Matrix<Scalar, M, N>& J, DampedInverse<Scalar, N, M>& inv, Status st0,
                const DampingOptions<Scalar>& damping, const Eigen::Matrix<Scalar, M, 1>& t,
                const Eigen::Matrix<Scalar, M, 1>& r, NullTerm&& null_term, SaturationScratch<Scalar, N, M>& w,
                JointVector<Scalar, N>& x, Scalar& scale) noexcept {
  using std::abs;
  const Eigen::Index n = J.cols();
  constexpr Scalar kInf = std::numeric_limits<Scalar>::infinity();
  const Scalar eps = Constants<Scalar>::epsilon();
  Status st = st0;
  // a and c of the current set: x = s a + c.
  auto split = [&]() {
    inv.solve(t, w.a);
    const Eigen::Matrix<Scalar, M, 1> rr = r - J.lazyProduct(w.fixed);
    inv.solve(rr, w.c);
    for (Eigen::Index i = 0; i < n; ++i)
      if (w.free(i) == Scalar(0)) w.a(i) = w.c(i) = Scalar(0);
    w.c += w.fixed;
    x.setZero(n);
    null_term(x);
    w.c += x;
  };
  // Rates within rounding of their box are put on it (the flags test the box exactly).
  auto tolerance = [&](Eigen::Index i) {  // of the rate's own size and its finite sides
    auto finite_abs = [](Scalar v) { return std::isfinite(v) ? abs(v) : Scalar(0); };
    return Scalar(64) * eps *
           std::max({Scalar(1), finite_abs(w.a(i)) + finite_abs(w.c(i)), finite_abs(w.lo(i)), finite_abs(w.hi(i))});
  };
  auto finish = [&](Scalar s) {
    x = s * w.a + w.c;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (w.free(i) == Scalar(0)) {  // exactly on its side (a damped J W leaves rounding in its zero columns)
        x(i) = w.fixed(i);
        continue;
      }
      const Scalar tol = tolerance(i);
      if (x(i) > w.hi(i) && x(i) <= w.hi(i) + tol) x(i) = w.hi(i);
      if (x(i) < w.lo(i) && x(i) >= w.lo(i) - tol) x(i) = w.lo(i);
    }
    scale = s;
    return st;
  };
  Scalar best = -1, best_left = kInf;
  Status best_status = st0;
  int free_count = 0;
  for (Eigen::Index i = 0; i < n; ++i) free_count += w.free(i) != Scalar(0) ? 1 : 0;
  w.released.setZero(n);
  Eigen::Index last = -1;  // the joint saturated last in this call (joints seeded by the caller are never released)
  int round = 0;
  const DampingOptions<Scalar> exact = saturated_set_damping(damping, J);
  const int max_rounds = 2 * static_cast<int>(n) + 2;
  for (;;) {
    split();
    // The joint whose box the full task breaks first as s grows (Flacco's most critical joint), the task scale of
    // this set, and whether s = 1 fits.
    Scalar smax = kInf, smin = -kInf, worst_violation = 0;
    Eigen::Index critical = -1, most_violated = -1;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (w.free(i) == Scalar(0)) continue;
      const Scalar ai = w.a(i), ci = w.c(i), xi = ai + ci, tol = tolerance(i);
      const Scalar v = std::max(xi - w.hi(i) - tol, w.lo(i) - tol - xi);
      if (v > worst_violation) worst_violation = v, most_violated = i;
      Scalar up = kInf, dn = -kInf;
      if (ai > Scalar(0)) {  // the exact sides: finish() puts a rate within rounding of one on it
        up = (w.hi(i) - ci) / ai;
        dn = (w.lo(i) - ci) / ai;
      } else if (ai < Scalar(0)) {
        up = (w.lo(i) - ci) / ai;
        dn = (w.hi(i) - ci) / ai;
      } else if (!(ci <= w.hi(i) + tol && ci >= w.lo(i) - tol)) {
        dn = kInf;  // the rest alone leaves the box: no scale mends it
      }
      if (up < smax) smax = up, critical = i;
      smin = std::max(smin, dn);
    }
    if (most_violated < 0) return finish(Scalar(1));  // the whole task fits
    Scalar s = (smin > smax || smax < Scalar(0) || smin > Scalar(1)) ? Scalar(0) : std::min(smax, Scalar(1));
    if (!(s > Scalar(0))) s = Scalar(0);  // +0, also for a -0 from (hi - c) / a
    // What the set leaves broken at its scale (> 0 only when the rest alone leaves a box): between sets of one
    // scale, the one that breaks less is kept.
    Scalar left = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (w.free(i) == Scalar(0)) continue;
      const Scalar xi = s * w.a(i) + w.c(i);
      left = std::max({left, xi - w.hi(i) - tolerance(i), w.lo(i) - tolerance(i) - xi});
    }
    bool best_is_current = false;  // inv and a, c are still the best set's
    if (s > best || (s == best && left < best_left)) {
      best = s;
      best_left = left;
      best_status = st;
      w.best_free = w.free;
      w.best_fixed = w.fixed;
      best_is_current = true;
    }
    const Eigen::Index j = (critical >= 0 && smax < Scalar(1)) ? critical : most_violated;
    const Scalar xj = w.a(j) + w.c(j);
    const Scalar side = xj > w.hi(j) ? w.hi(j) : w.lo(j);
    bool rank_kept = false;
    if (++round <= max_rounds) {
      if (free_count > M) {  // room in the null space: saturate j as well
        w.fixed(j) = side;
        w.free(j) = Scalar(0);
        --free_count;
        last = j;
        rank_kept = true;
      } else if (last >= 0 && w.released(j) == Scalar(0)) {
        // No room: the joint saturated last makes way for j (the set SNS's greedy order misses when two joints
        // compete for one free direction). A released joint is not saturated again by a swap: at most n swaps.
        w.released(last) = Scalar(1);
        w.free(last) = Scalar(1);
        w.fixed(last) = Scalar(0);
        w.fixed(j) = side;
        w.free(j) = Scalar(0);
        last = j;
        rank_kept = true;
      }
    }
    if (rank_kept) {
      mask_columns(J, w);
      st = inv.compute(w.Jw, exact);
      best_is_current = false;
      rank_kept = usable(st) && static_cast<int>(st) <= static_cast<int>(st0);
    }
    if (!rank_kept) {  // back to the best set found, with its scale
      w.free = w.best_free;
      w.fixed = w.best_fixed;
      if (best_is_current) {
        st = best_status;
      } else {
        mask_columns(J, w);
        st = inv.compute(w.Jw, w.best_free.minCoeff() == Scalar(0) ? exact : damping);
        split();
      }
      return finish(best);
    }
  }
}

/// How far x leaves the boxes of w: the largest excess over a side beyond rounding, 0 when every joint is inside.
template <typename Scalar, int N, int M>
Scalar box_excess(const SaturationScratch<Scalar, N, M>& w, const JointVector<Scalar, N>& x) noexcept {
  using std::abs;
  Scalar e = 0;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const Scalar tol = Scalar(64) * Constants<Scalar>::epsilon() * std::max(Scalar(1), abs(x(i)));
    e = std::max({e, x(i) - w.hi(i) - tol, w.lo(i) - tol - x(i)});
  }
  return e;
}

/// saturate(), and when even the task dropped entirely (scale 0) leaves a joint outside its box, once more with the
/// rest r scaled as well (J x = s2 r, s2 the largest the boxes allow): the feedback gives way before a limit does.
/// The returned scale stays 0 (the demanded motion is not delivered). The caller's set (w.free, w.fixed) is the seed
/// of both runs; inv holds the seed's factorisation on entry (st0 its status).
template <typename Scalar, int N, int M, typename NullTerm>
Status hold(const Eigen::Matrix<Scalar, M, N>& J, DampedInverse<Scalar, N, M>& inv, Status st0,
            const DampingOptions<Scalar>& damping, const Eigen::Matrix<Scalar, M, 1>& t,
            const Eigen::Matrix<Scalar, M, 1>& r, NullTerm&& null_term, SaturationScratch<Scalar, N, M>& w,
            JointVector<Scalar, N>& x, Scalar& scale) noexcept {
  w.seed_free = w.free;
  w.seed_fixed = w.fixed;
  Status st = saturate(J, inv, st0, damping, t, r, null_term, w, x, scale);
  if (scale != Scalar(0) || r.isZero(Scalar(0)) || !(box_excess(w, x) > Scalar(0))) return st;
  w.free = w.seed_free;
  w.fixed = w.seed_fixed;
  Status st_seed = st0;
  if (w.free.minCoeff() == Scalar(0)) {
    mask_columns(J, w);
    st_seed = inv.compute(w.Jw, saturated_set_damping(damping, J));
  } else {
    st_seed = inv.compute(J, damping);
  }
  Scalar s2 = 0;
  st = saturate(J, inv, st_seed, damping, r, Eigen::Matrix<Scalar, M, 1>::Zero().eval(), null_term, w, x, s2);
  scale = Scalar(0);
  return st;
}

/// The buffers of hold_levels(): the search's, and the velocity boxes' side rates.
template <typename Scalar, int N, int M = 6>
struct HoldScratch {
  SaturationScratch<Scalar, N, M> sat;
  JointVector<Scalar, N> dlo, dhi;  ///< time derivatives of the velocity boxes' sides (solve coordinates)
  JointVector<Scalar, N> qd, v;     ///< the state's rates in solve coordinates; the consistent term's work vector
  /// Size every buffer for n joints (allocates; a no-op for fixed N).
  void reserve(Eigen::Index n) {
    sat.reserve(n);
    if constexpr (N == Eigen::Dynamic)
      for (JointVector<Scalar, N>* x : {&dlo, &dhi, &qd, &v}) x->resize(n);
  }
};

/// The task of hold_levels(), M rows, in the solve's coordinates y (joint rates x = d y).
template <typename Scalar, int N, int M>
struct HeldTask {
  const Eigen::Matrix<Scalar, M, N>& J;       ///< the task matrix
  const Eigen::Matrix<Scalar, M, N>& Jd;      ///< its time derivative (read by a redundant acceleration level)
  const Eigen::Matrix<Scalar, M, 1>& twist;   ///< the demanded velocity task (the part task_scale scales)
  const Eigen::Matrix<Scalar, M, 1>& rest_v;  ///< the rest of the velocity level's right side (the feedback)
  const Eigen::Matrix<Scalar, M, 1>& a_task;  ///< the demanded acceleration task (the part scaled)
  /// The rest of the acceleration level's right side but the PD damping's feed-forward accel_damping * twist (added
  /// here, scaled as the twist is): the bias -Jdot qdot, the stiffness and -accel_damping * J qdot. The parts are
  /// given apart, not as right sides minus task, so that a tiny task scale keeps the residual exact.
  const Eigen::Matrix<Scalar, M, 1>& rest_a;
};

/// What hold_levels() writes, in the solve's coordinates.
template <typename Scalar, int N>
struct HeldRates {
  JointVector<Scalar, N>& qdot;
  JointVector<Scalar, N>& qddot;
  Scalar& task_scale;               ///< of the velocity level (of the one level solved, alone)
  Scalar& acceleration_task_scale;  ///< of the acceleration level when both are solved
  Scalar& residual_norm;            ///< ||J qdot - (task_scale twist + feedback)|| (of the one level, alone)
  Scalar& acceleration_residual;    ///< of the acceleration level when both are solved
};

/// Limits held as constraints, both levels, for either formulation (docs/math.md "Limits held as constraints"):
/// the boxes of each joint (limits_of(i): its JointLimits, in joint units; d: the column scale x = d y of a
/// weighted solve, nullptr for 1), then SNS on the velocity J y = s twist + rest_v and on the acceleration
/// J y = s (s_v a_task) + rest_a + s_v accel_damping twist, the acceleration seeded with the velocity's saturated
/// joints at their box side's time derivative so that qddot is the time derivative of qdot while the set holds. A
/// redundant task (n > M) adds the null-space velocity z and its rate zd (solve coordinates; has_null) and the
/// consistent acceleration term; when z costs task scale, the velocity is solved again without it and z is kept only if
/// that is no better, and where z still leaves a box it is dropped (has_null says which). st: the factorisation of J
/// with every joint free on entry, the worst level's on return. qd_joint (the state's joint rates) is read by the
/// acceleration level only. False when a solution is not finite (it is then zero). No allocation once ws is reserved.
template <bool Vel, bool Acc, typename Scalar, int N, int M, typename LimitsOf, typename DQ, typename DV,
          typename Project>
bool hold_levels(LimitsOf&& limits_of, const Eigen::MatrixBase<DQ>& q, const Eigen::MatrixBase<DV>& qd_joint,
                 const JointVector<Scalar, N>* d, Scalar h, const DampingOptions<Scalar>& damping, Scalar accel_damping,
                 const HeldTask<Scalar, N, M>& task, DampedInverse<Scalar, N, M>& inv, Status& st, bool& has_null,
                 const JointVector<Scalar, N>& z, const JointVector<Scalar, N>& zd, Project&& project_out,
                 HoldScratch<Scalar, N, M>& ws, HeldRates<Scalar, N> out) noexcept {
  using std::abs;
  using Row = Eigen::Matrix<Scalar, M, 1>;
  const Eigen::Index n = q.size();
  ws.reserve(n);  // the free functions' scratch on the stack (run-time sizes); a no-op once sized (the solvers)
  SaturationScratch<Scalar, N, M>& w = ws.sat;
  auto scale_of = [&](Eigen::Index i) { return d == nullptr ? Scalar(1) : (*d)(i); };
  JointVector<Scalar, N>& qd = ws.qd;  // the state's rates in solve coordinates (read by the acceleration level only)
  if constexpr (Acc)
    for (Eigen::Index i = 0; i < n; ++i) qd(i) = qd_joint(i) / scale_of(i);
  const Status st_all = st;
  bool finite = true;
  [[maybe_unused]] Status st_vel = Status::ok;
  constexpr bool may_be_redundant = N == Eigen::Dynamic || N > M;
  if constexpr (Vel) {
    for (Eigen::Index i = 0; i < n; ++i) {
      const JointLimits<Scalar>& l = limits_of(i);
      const Scalar di = scale_of(i);
      int klo = 0, khi = 0;
      const RateBox<Scalar> b = velocity_box(l, Scalar(q(i)), h, &klo, &khi);
      w.lo(i) = b.lo / di;
      w.hi(i) = b.hi / di;
      if constexpr (Acc) {  // d/dt of each side along qd: the speed 0, the look-ahead -qd/h, braking -a qd/|side|
        const Scalar qdi = qd_joint(i);
        auto rate = [&](int kind, Scalar side) {
          if (kind == 1) return -qdi / h;
          if (kind == 2 && side != Scalar(0)) return -l.acceleration * qdi / abs(side);
          return Scalar(0);
        };
        ws.dlo(i) = b.lo == b.hi ? Scalar(0) : rate(klo, b.lo) / di;
        ws.dhi(i) = b.lo == b.hi ? Scalar(0) : rate(khi, b.hi) / di;
      }
    }
    const Row& rest = task.rest_v;  // the feedback (pose_gain), not scaled
    auto null_velocity = [&](JointVector<Scalar, N>& u) {
      if constexpr (may_be_redundant) {
        if (has_null) {
          u = z.cwiseProduct(w.free);
          project_out(u);
        }
      }
    };
    auto solve_velocity = [&](Status st0) {
      w.release_all(n);
      return hold(task.J, inv, st0, damping, task.twist, rest, null_velocity, w, out.qdot, out.task_scale);
    };
    st_vel = solve_velocity(st_all);
    // The null-space velocity is below the task: when it costs task (its self-motion drives joints into boxes the
    // task then cannot keep), solve again without it, and keep it only if that is no better.
    if (has_null && out.task_scale < Scalar(1)) {
      const Scalar with_null = out.task_scale;
      has_null = false;
      st_vel = solve_velocity(inv.compute(task.J, damping));
      if (!(out.task_scale > with_null)) {
        has_null = true;
        st_vel = solve_velocity(inv.compute(task.J, damping));
      }
    }
    // The limits rank above the objective too: where the null-space velocity still leaves a box (the task given way
    // entirely, s = 0, and z driving a joint out where zero motion fits), it is dropped as well.
    if (has_null && box_excess(w, out.qdot) > Scalar(0)) {
      has_null = false;
      st_vel = solve_velocity(inv.compute(task.J, damping));
    }
    st = st_vel;
    out.residual_norm = safe_norm(task.J.lazyProduct(out.qdot) - (out.task_scale * task.twist + rest));
    if (!all_finite(out.qdot)) {
      out.qdot.setZero();
      finite = false;
    }
  }
  if constexpr (Acc) {
    Scalar sv = Scalar(1);
    if constexpr (Vel) {
      sv = out.task_scale;
      for (Eigen::Index i = 0; i < n; ++i)
        if (w.free(i) == Scalar(0)) w.fixed(i) = w.fixed(i) == w.hi(i) ? ws.dhi(i) : ws.dlo(i);
    } else {
      w.release_all(n);
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      // Both levels: the velocity level holds speed and position each tick, the acceleration its own limit.
      const JointLimits<Scalar>& l = limits_of(i);
      const Scalar di = scale_of(i);
      RateBox<Scalar> b =
          Vel ? RateBox<Scalar>{-l.acceleration, l.acceleration} : acceleration_box(l, Scalar(q(i)), qd_joint(i), h);
      b.lo /= di;
      b.hi /= di;
      if constexpr (Vel) {  // a free joint on a side of its velocity box may not leave it: qddot within that side's
                            // rate
        const Scalar on = Scalar(64) * Constants<Scalar>::epsilon() * std::max(Scalar(1), abs(out.qdot(i)));
        if (w.free(i) != Scalar(0) && out.qdot(i) >= w.hi(i) - on) b.hi = std::max(b.lo, std::min(b.hi, ws.dhi(i)));
        if (w.free(i) != Scalar(0) && out.qdot(i) <= w.lo(i) + on) b.lo = std::min(b.hi, std::max(b.lo, ws.dlo(i)));
      }
      w.lo(i) = b.lo;
      w.hi(i) = b.hi;
      if (w.free(i) == Scalar(0)) w.fixed(i) = std::min(std::max(w.fixed(i), b.lo), b.hi);
    }
    const Row t = sv * task.a_task;
    // The right side a_task + stiffness - bias + damping (twist - J qd): the damping's feed-forward is the scaled
    // twist.
    Row rest = task.rest_a;
    if (accel_damping != Scalar(0)) rest.noalias() += (sv * accel_damping) * task.twist;
    auto null_acceleration = [&](JointVector<Scalar, N>& u) {
      if constexpr (may_be_redundant) {
        if (n > M) {  // the consistent term of the free joints (docs/math.md, "Redundant slaves")
          JointVector<Scalar, N>& v = ws.v;
          v = qd;
          if (has_null) v -= z;
          v.array() *= w.free.array();
          const Row y = inv.solve_transpose(v);
          u.noalias() = task.Jd.transpose().lazyProduct(y);
          if (has_null) u += zd;
          u.array() *= w.free.array();
          project_out(u);
        }
      }
    };
    Scalar& scale = Vel ? out.acceleration_task_scale : out.task_scale;
    Scalar& r = Vel ? out.acceleration_residual : out.residual_norm;
    const Status st_acc = hold(task.J, inv, st_all, damping, t, rest, null_acceleration, w, out.qddot, scale);
    st = Vel ? worst(st_vel, st_acc) : st_acc;
    r = safe_norm(task.J.lazyProduct(out.qddot) - (scale * t + rest));
    if (!all_finite(out.qddot)) {
      out.qddot.setZero();
      finite = false;
    }
  }
  return finite;
}

}  // namespace detail
}  // namespace coopkin
