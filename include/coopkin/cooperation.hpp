// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file cooperation.hpp
/// Master/slave cooperation of two serial chains: pose constraint (eqs 5-7), joint velocity constraint (eqs 8-11)
/// and joint acceleration constraint (eqs 12-13), derived as in docs/math.md (which lists the paper's errata).
/// slave_rates is the one-tick call (velocity and acceleration from one factorisation); slave_velocity and
/// slave_acceleration are the same solve at one level.
///
/// Frames (paper notation): the master base O2 is the reference frame. The slave base O1 sits at
/// B = O2_T_O1 (`slave_base`). T2 is the master tool frame, T1 the slave tool frame. q2 = master joints,
/// q1 = slave joints. The grasp is the pose of T1 in T2: r = origin of T1 in T2 coordinates, R(theta) =
/// Rot(a, theta) R_off (grasp.hpp; the default is eq 7: T1's z axis opposite T2's, spun by theta about a = Z_T2),
/// o = R2 a the spin axis in O2. All twists and accelerations below are
/// [linear; angular] with linear parts taken at the tool origins; "classical" accelerations (d/dt of those).

#include <cmath>

#include "chain.hpp"
#include "damping.hpp"
#include "detail/chain_pass.hpp"
#include "detail/dls.hpp"
#include "detail/limits.hpp"
#include "detail/saturation.hpp"
#include "detail/so3.hpp"
#include "grasp.hpp"
#include "ik.hpp"
#include "pair.hpp"
#include "redundancy.hpp"
#include "state.hpp"
#include "status.hpp"
#include "types.hpp"

namespace coopkin {

/// How far a configuration may be from closing the chain before a rate solve's result is not ok() (`closed` false).
/// The default suits a controller: drift and measurement noise stay far below it, a failed slave_position or a
/// wrong grasp far above. +infinity turns the check off; 0 accepts rounding only at exactly zero.
template <typename Scalar>
struct ClosureTolerance {
  Scalar position{Scalar(5e-4)};  ///< [m] on |p_target - p1| (Diagnostics::closure_position)
  Scalar rotation{Scalar(5e-3)};  ///< [rad] on the angle between the two tool orientations (closure_rotation)
  /// Both >= 0 (+infinity allowed), neither NaN.
  bool valid() const noexcept { return position >= Scalar(0) && rotation >= Scalar(0); }
  /// True when a measured closure error is within both bounds.
  bool holds(Scalar position_error, Scalar rotation_error) const noexcept {
    return position_error <= position && rotation_error <= rotation;
  }
};

/// Options of the constraint solves.
template <typename Scalar>
struct CooperationOptions {
  DampingOptions<Scalar> damping{};  ///< singularity handling of the J_s inversion (damping.hpp)
  /// Closed-loop correction of the velocity solve [1/s]: adds pose_gain * constraint_residual to the demanded slave
  /// twist, so integration drift and measurement offsets decay as exp(-pose_gain t). 0 = pure eq 11.
  Scalar pose_gain{0};
  /// Closed-loop correction of the acceleration solve: stiffness [1/s^2] on the pose residual and damping [1/s] on
  /// the twist residual (demanded minus actual slave tool twist). 0 = pure eqs 12-13.
  Scalar accel_stiffness{0};  ///< [1/s^2] on the pose residual
  Scalar accel_damping{0};    ///< [1/s] on the twist residual
  /// Report (never clamp) the joint limits a result breaks, in its `limits` flags (see VelocityResult and
  /// AccelerationResult for what is checked). To hold them instead, see hold_limits.
  bool check_limits{true};
  /// Look-ahead [s] of the position (and, at acceleration level, speed) limit checks: slave_velocity flags joint i
  /// when q_i + qdot_i * limit_horizon leaves [lower, upper]; slave_acceleration when
  /// q_i + qdot_i h + qddot_i h^2 / 2 does, or |qdot_i + qddot_i h| exceeds the speed limit. 0 checks the current
  /// state only. Set it to the time your controller needs to stop or react (one or a few ticks).
  Scalar limit_horizon{Scalar(0.1)};
  /// Hold the limits as constraints (Saturation in the Null Space, docs/math.md "Limits held as constraints"):
  /// a slave joint whose rate would break a limit the flags test is saturated on it, and the task is met with the
  /// other joints; when no set of joints meets it, the demanded tool motion is scaled down, and
  /// diagnostics.task_scale (acceleration_task_scale) says by how much (the result is then not ok(): run the plan
  /// that much slower, time_scaling.hpp). Velocity boxes: the speed limit, q + qdot limit_horizon in range, and the
  /// braking distance qdot^2 / (2 acceleration) to either limit; acceleration boxes: the acceleration flags' tests.
  /// In slave_rates the acceleration keeps the velocity's saturated joints (it is the time derivative of that
  /// velocity solution) and saturates more only where an acceleration box needs it. A 6-joint slave has no
  /// freedom: the task is scaled. Off (the default): limits are only reported.
  bool hold_limits{false};
  /// Secondary objective of a redundant slave (N > 6), in the null space of J_s (redundancy.hpp): the task is
  /// unchanged, velocity and acceleration stay consistent. Ignored for 6-joint slaves (no null space).
  NullSpaceOptions<Scalar> null_space{};
  /// How far from closed the given configuration may be for the result to be ok() (the results' `closed`).
  ClosureTolerance<Scalar> closure_tolerance{};
  /// Damping, null_space and closure_tolerance valid, the gains finite and >= 0, limit_horizon finite and >= 0 (the
  /// solves answer Status::invalid_input otherwise).
  bool valid() const noexcept {
    using std::isfinite;
    return damping.valid() && null_space.valid() && closure_tolerance.valid() && isfinite(pose_gain) &&
           isfinite(accel_stiffness) && isfinite(accel_damping) && pose_gain >= Scalar(0) &&
           accel_stiffness >= Scalar(0) && accel_damping >= Scalar(0) && isfinite(limit_horizon) &&
           limit_horizon >= Scalar(0);
  }
};

/// Result of slave_velocity. Two independent facts: `status` says how exact qdot is (ok, damped, or why there is
/// none); `limits` says which joints it would drive over a limit (Limit::velocity: |qdot_i| above the speed limit;
/// Limit::position: q_i + qdot_i * options.limit_horizon outside [lower, upper]). Values are never clamped; with
/// options.hold_limits the solve saturates joints on these limits itself and solves the task with the others.
template <typename Scalar, int N>
struct VelocityResult {
  Status status{Status::ok};          ///< numerical outcome, see slave_velocity
  JointVector<Scalar, N> qdot;        ///< slave joint velocities [rad/s or m/s]
  JointFlags<N> limits{};             ///< limits the solution breaks, per joint (empty when check_limits is off)
  Diagnostics<Scalar> diagnostics{};  ///< sigma_min, damping, residual
  /// The configuration closes the chain within options.closure_tolerance (by diagnostics.closure_position and
  /// closure_rotation); false also when the inputs were refused before the tool poses were formed.
  bool closed{false};
  /// The solution may be commanded as is: usable(status), no limit flag, the chain closed, and the whole task
  /// (diagnostics.task_scale = 1; below 1 only with options.hold_limits).
  bool ok() const noexcept { return usable(status) && limits.none() && closed && diagnostics.task_scale == Scalar(1); }
};

/// Result of slave_acceleration: `status` as VelocityResult; `limits` per joint: Limit::acceleration (|qddot_i|
/// above the acceleration limit), Limit::velocity (|qdot_i + qddot_i h| above the speed limit) and Limit::position
/// (q_i + qdot_i h + qddot_i h^2 / 2 outside [lower, upper]), h = options.limit_horizon.
template <typename Scalar, int N>
struct AccelerationResult {
  Status status{Status::ok};          ///< numerical outcome, see slave_acceleration
  JointVector<Scalar, N> qddot;       ///< slave joint accelerations [rad/s^2 or m/s^2]
  JointFlags<N> limits{};             ///< limits the solution breaks, per joint (empty when check_limits is off)
  Diagnostics<Scalar> diagnostics{};  ///< sigma_min, damping, residual
  /// The configuration closes the chain within options.closure_tolerance (by diagnostics.closure_position and
  /// closure_rotation); false also when the inputs were refused before the tool poses were formed.
  bool closed{false};
  /// The solution may be commanded as is: usable(status), no limit flag, the chain closed, and the whole task
  /// (diagnostics.task_scale = 1; below 1 only with options.hold_limits).
  bool ok() const noexcept { return usable(status) && limits.none() && closed && diagnostics.task_scale == Scalar(1); }
};

/// Result of slave_rates: this tick's slave velocity and acceleration from one factorisation of J_s.
/// `status` is the solve's numerical outcome (both levels share it); `limits` is the union of slave_velocity's
/// flags on qdot and slave_acceleration's flags on qddot (see VelocityResult, AccelerationResult).
template <typename Scalar, int N>
struct SlaveRatesResult {
  Status status{Status::ok};     ///< numerical outcome, see slave_rates
  JointVector<Scalar, N> qdot;   ///< slave joint velocities [rad/s or m/s] (eq 11)
  JointVector<Scalar, N> qddot;  ///< slave joint accelerations [rad/s^2 or m/s^2] (eq 13)
  JointFlags<N> limits{};        ///< limits qdot or qddot break, per joint (empty when check_limits is off)
  /// sigma_min, damping, the closure; residual_norm of the velocity solve, acceleration_residual_norm of the
  /// acceleration solve
  Diagnostics<Scalar> diagnostics{};
  /// The configuration closes the chain within options.closure_tolerance (by diagnostics.closure_position and
  /// closure_rotation); false also when the inputs were refused before the tool poses were formed.
  bool closed{false};
  /// Both rates may be commanded as they are: usable(status), no limit flag, the chain closed, and both levels'
  /// whole task (diagnostics.task_scale = acceleration_task_scale = 1; below 1 only with options.hold_limits).
  bool ok() const noexcept {
    return usable(status) && limits.none() && closed && diagnostics.task_scale == Scalar(1) &&
           diagnostics.acceleration_task_scale == Scalar(1);
  }
};

/// The 0.2 name of SlaveRatesResult.
template <typename Scalar, int N>
using SlaveRates [[deprecated("renamed SlaveRatesResult in 0.3")]] = SlaveRatesResult<Scalar, N>;

namespace detail {

template <typename Scalar>
Pose<Scalar> slave_target_in_reference(const Matrix3<Scalar>& R2, const Vector3<Scalar>& p2,
                                       const Grasp<Scalar>& g) noexcept {
  Pose<Scalar> T = Pose<Scalar>::Identity();
  T.linear().noalias() = R2 * g.rotation();
  T.translation() = p2 + R2 * g.r;
  return T;
}

/// Sizes of the vectors in one call, for the shared validation.
template <typename... V>
bool sizes_are(Eigen::Index n, const V&... v) noexcept {
  return ((v.size() == n) && ...);
}
template <typename... V>
bool all_finite_each(const V&... v) noexcept {
  return (all_finite(v) && ...);
}

/// [Rb^T a; Rb^T b] for a = v.head, b = v.tail: a 6-vector from O2 into O1 coordinates.
template <typename Scalar>
Vector6<Scalar> to_slave_base(const Matrix3<Scalar>& Rb, const Vector6<Scalar>& v) noexcept {
  Vector6<Scalar> out;
  out.template head<3>().noalias() = Rb.transpose() * v.template head<3>();
  out.template tail<3>().noalias() = Rb.transpose() * v.template tail<3>();
  return out;
}

/// Levels of solve_slave: the velocity solve (eq 11), the acceleration solve (eqs 12-13), or both.
enum SlaveLevels : unsigned { kVelocityLevel = 1u, kAccelerationLevel = 2u };

/// A user-given null-space joint velocity z and its rate zdot (redundant slaves; nullptr = none), added to the
/// objective's.
template <typename Scalar, int NS>
struct NullSpaceInput {
  const JointVector<Scalar, NS>* velocity{nullptr};
  const JointVector<Scalar, NS>* acceleration{nullptr};
};

/// Outputs of solve_slave besides the status; each vector has the slave's size on return.
template <typename Scalar, int NS>
struct SlaveOutputs {
  JointVector<Scalar, NS>& qdot;
  JointVector<Scalar, NS>& qddot;
  JointFlags<NS>& limits;
  Diagnostics<Scalar>& diagnostics;  ///< sigma_min, damping, closure; residual_norm of the first level solved
  Scalar& acceleration_residual;
  bool& closed;  ///< the configuration closes the chain within options.closure_tolerance
};

/// Every buffer solve_slave works in: both passes, the factorisation, the null-space vectors. Built on the stack
/// by the free functions; kept by SlaveSolver, sized once by reserve(), so that run-time sizes allocate nothing
/// per call.
template <typename Scalar, int NM, int NS>
struct SlaveScratch {
  PassOut<Scalar, NM> m;
  PassOut<Scalar, NS> s;
  DampedInverse<Scalar, NS> inv;
  JointVector<Scalar, NS> z, zd, u, v, Pu;  ///< null-space velocity, its rate, and work vectors (N > 6)
  HoldScratch<Scalar, NS> hold;             ///< options.hold_limits
  /// Size every buffer for nm master and ns slave joints (allocates; a no-op for fixed sizes).
  void reserve(Eigen::Index nm, Eigen::Index ns) {
    hold.reserve(ns);
    if constexpr (NM == Eigen::Dynamic) {
      m.J.resize(6, nm);
      m.Jd.resize(6, nm);
    }
    if constexpr (NS == Eigen::Dynamic) {
      s.J.resize(6, ns);
      s.Jd.resize(6, ns);
      inv.reserve(ns);
      for (JointVector<Scalar, NS>* x : {&z, &zd, &u, &v, &Pu}) x->resize(ns);
    }
  }
};

/// The one implementation of eqs 11-13 behind slave_velocity, slave_acceleration and slave_rates: one validation,
/// one master pass, one slave pass, one factorisation of J_s, the frame change into O1 and the overflow checks.
/// Inputs: master (q2, q2dot, q2ddot), slave (q1, q1dot: the state the acceleration is taken at). Vectors a level
/// does not use are not read.
template <unsigned Levels, typename Scalar, int NM, int NS>
Status solve_slave(const CooperativePair<Scalar, NM, NS>& pair, const Eigen::Ref<const JointVector<Scalar, NM>>& qm,
                   const Eigen::Ref<const JointVector<Scalar, NM>>& qdm,
                   const Eigen::Ref<const JointVector<Scalar, NM>>& qddm,
                   const Eigen::Ref<const JointVector<Scalar, NS>>& qs,
                   const Eigen::Ref<const JointVector<Scalar, NS>>& qds, const Grasp<Scalar>& g,
                   const CooperationOptions<Scalar>& o, SlaveOutputs<Scalar, NS> out, SlaveScratch<Scalar, NM, NS>& ws,
                   NullSpaceInput<Scalar, NS> null_in = {}) noexcept {
  constexpr bool vel = (Levels & kVelocityLevel) != 0u;
  constexpr bool acc = (Levels & kAccelerationLevel) != 0u;
  const Eigen::Index nm = pair.master().size(), ns = pair.slave().size();
  out.closed = false;
  if constexpr (vel) out.qdot.setZero(ns);
  if constexpr (acc) out.qddot.setZero(ns);
  out.limits.reset(static_cast<int>(ns));
  if (!pair.valid() || !o.valid() || !sizes_are(nm, qm, qdm) || qs.size() != ns ||
      (acc && (qddm.size() != nm || qds.size() != ns)) ||
      (null_in.velocity != nullptr && null_in.velocity->size() != ns) ||
      (null_in.acceleration != nullptr && null_in.acceleration->size() != ns))
    return Status::invalid_input;
  if (!all_finite_each(qm, qdm, qs) || !g.finite() || (acc && !all_finite_each(qddm, qds)) ||
      (null_in.velocity != nullptr && !all_finite(*null_in.velocity)) ||
      (null_in.acceleration != nullptr && !all_finite(*null_in.acceleration)))
    return Status::non_finite_input;
  if (!g.valid()) return Status::invalid_input;

  PassOut<Scalar, NM>& m = ws.m;
  PassOut<Scalar, NS>& s = ws.s;
  if constexpr (acc) {
    chain_pass<kBias | kAccel>(pair.master(), qm, qdm, qddm, m);
    // A redundant slave also needs dJ/dt itself for the null-space term of the consistent acceleration (below).
    constexpr unsigned slave_flags = NS == 6 ? (kJacobian | kBias) : unsigned(kJdot);
    chain_pass<slave_flags>(pair.slave(), qs, qds, qds, s);
  } else {
    chain_pass<kTwist>(pair.master(), qm, qdm, qdm, m);
    chain_pass<kJacobian>(pair.slave(), qs, s);
  }

  // The slave tool motion the closed chain demands, in O2 (docs/math.md, eqs 8-13).
  const Vector3<Scalar> omega2 = m.twist.template tail<3>();
  const Vector3<Scalar> w = m.R * g.r;
  const Vector3<Scalar> wd = m.R * g.r_dot;
  const Vector3<Scalar> o2 = m.R * g.unit_spin_axis();  // the spin axis in O2
  Vector6<Scalar> twist;
  twist.template head<3>() = m.twist.template head<3>() + omega2.cross(w) + wd;
  twist.template tail<3>() = omega2 + g.theta_dot * o2;
  const auto& Rb = pair.slave_base_rotation();
  const bool want_residual = (vel && o.pose_gain != Scalar(0)) || (acc && o.accel_stiffness != Scalar(0));
  Vector6<Scalar> e = Vector6<Scalar>::Zero();
  {
    // The closure of the given configuration (eqs 5-6): the slave tool (R1, p1) against the pose the grasp demands.
    const Matrix3<Scalar> R1 = Rb * s.R;
    const Vector3<Scalar> p1 = Rb * s.p + pair.slave_base_translation();
    const Matrix3<Scalar> R_target = m.R * g.rotation();
    const Vector3<Scalar> p_target = m.p + w;
    out.diagnostics.closure_position = safe_norm(p_target - p1);
    out.diagnostics.closure_rotation = rotation_angle_between<Scalar>(R1, R_target);
    out.closed = o.closure_tolerance.holds(out.diagnostics.closure_position, out.diagnostics.closure_rotation);
    if (want_residual) e = pose_difference<Scalar>(R1, p1, R_target, p_target);
  }
  const Vector6<Scalar> twist1 = to_slave_base<Scalar>(Rb, twist);  // demanded slave twist, O1 coordinates
  Vector6<Scalar> bv = twist1, ba = Vector6<Scalar>::Zero(), a_task = Vector6<Scalar>::Zero();
  if constexpr (vel) {
    if (o.pose_gain != Scalar(0)) bv += o.pose_gain * to_slave_base<Scalar>(Rb, e);
  }
  if constexpr (acc) {
    const Vector3<Scalar> a2 = m.accel.template head<3>() + m.bias.template head<3>();
    const Vector3<Scalar> alpha2 = m.accel.template tail<3>() + m.bias.template tail<3>();
    Vector6<Scalar> a;
    a.template head<3>() =
        a2 + alpha2.cross(w) + omega2.cross(omega2.cross(w)) + Scalar(2) * omega2.cross(wd) + m.R * g.r_ddot;
    a.template tail<3>() = alpha2 + g.theta_ddot * o2 + g.theta_dot * omega2.cross(o2);
    if (o.hold_limits) a_task = to_slave_base<Scalar>(Rb, a);  // the demanded tool acceleration alone
    if (o.accel_stiffness != Scalar(0)) a += o.accel_stiffness * e;
    ba = to_slave_base<Scalar>(Rb, a) - s.bias;
    // PD damping on the twist residual: demanded minus actual slave tool twist (J_s q1dot), O1 coordinates.
    if (o.accel_damping != Scalar(0)) ba += o.accel_damping * (twist1 - s.J * qds);
  }
  if (!all_finite(bv) || !all_finite(ba) || !all_finite(s.J))  // finite inputs so large that a term overflowed
    return Status::invalid_input;

  DampedInverse<Scalar, NS>& inv = ws.inv;
  Vector3<Scalar> wrist_offset;  // wrist centre - tool origin, O1 coordinates (spherical wrists only)
  if (pair.slave().has_spherical_wrist()) wrist_offset.noalias() = s.R * pair.slave().wrist_center_in_tool();
  Status st = inv.compute(s.J, o.damping, pair.slave().has_spherical_wrist() ? &wrist_offset : nullptr);
  out.diagnostics.min_singular_value = inv.min_singular_value();
  out.diagnostics.damping = inv.damping();
  bool finite = true;
  // The null-space velocity z (and its rate zdot along qds) of a redundant slave: the objective's plus the user's.
  [[maybe_unused]] bool has_null = false;
  JointVector<Scalar, NS>& z = ws.z;
  JointVector<Scalar, NS>& zd = ws.zd;
  [[maybe_unused]] auto project_out = [&](JointVector<Scalar, NS>& u) { project_out_twice(s.J, inv, u, ws.Pu); };
  if constexpr (NS != 6) {
    if (ns > 6) {
      z.setZero(ns);
      zd.setZero(ns);
      if (null_in.velocity != nullptr) z = *null_in.velocity;
      if (null_in.acceleration != nullptr) zd = *null_in.acceleration;
      add_null_space_objective(pair.slave(), o.null_space, qs, qds, z, zd);
      has_null = null_in.velocity != nullptr || null_in.acceleration != nullptr ||
                 (o.null_space.objective != NullSpaceObjective::none && o.null_space.gain != Scalar(0));
    }
  }
  if constexpr (vel) out.diagnostics.task_scale = Scalar(1);
  if constexpr (acc) (vel ? out.diagnostics.acceleration_task_scale : out.diagnostics.task_scale) = Scalar(1);
  if (o.hold_limits) {
    // Saturation in the Null Space on the slave's joints (detail/saturation.hpp, docs/math.md "Limits held as
    // constraints"): velocity J x = s twist1 + feedback, acceleration J x = s (s_v a_task) + rest.
    const Chain<Scalar, NS>& chain = pair.slave();
    auto limits_of = [&](Eigen::Index i) -> const JointLimits<Scalar>& {
      return chain.joint(static_cast<int>(i)).limits();
    };
    Vector6<Scalar> rest_v = Vector6<Scalar>::Zero(), rest_a = Vector6<Scalar>::Zero();  // bv, ba but the task
    if constexpr (vel) {
      if (o.pose_gain != Scalar(0)) rest_v = o.pose_gain * to_slave_base<Scalar>(Rb, e);
    }
    if constexpr (acc) {
      rest_a = -s.bias;
      if (o.accel_stiffness != Scalar(0)) rest_a += o.accel_stiffness * to_slave_base<Scalar>(Rb, e);
      if (o.accel_damping != Scalar(0)) rest_a.noalias() -= o.accel_damping * s.J.lazyProduct(qds);
    }
    const HeldTask<Scalar, NS, 6> task{s.J, s.Jd, twist1, rest_v, a_task, rest_a};
    finite = hold_levels<vel, acc>(
        limits_of, qs, qds, static_cast<const JointVector<Scalar, NS>*>(nullptr), o.limit_horizon, o.damping,
        o.accel_damping, task, inv, st, has_null, z, zd, project_out, ws.hold,
        HeldRates<Scalar, NS>{out.qdot, out.qddot, out.diagnostics.task_scale, out.diagnostics.acceleration_task_scale,
                              out.diagnostics.residual_norm, out.acceleration_residual});
  } else {
    if constexpr (vel) {
      finite = solve_checked(inv, s.J, bv, out.qdot, out.diagnostics.residual_norm);
      if constexpr (NS != 6) {
        if (has_null && finite) {
          JointVector<Scalar, NS>& u = ws.u;
          u = z;
          project_out(u);
          out.qdot += u;
          out.diagnostics.residual_norm = safe_norm(s.J.lazyProduct(out.qdot) - bv);
          if (!all_finite(out.qdot)) {
            out.qdot.setZero();
            finite = false;
          }
        }
      }
    }
    if constexpr (acc) {
      Scalar& r = vel ? out.acceleration_residual : out.diagnostics.residual_norm;
      inv.solve(ba, out.qddot);
      if constexpr (NS != 6) {
        // Redundant slave (docs/math.md, "Redundant slaves"): slave_velocity returns qdot = J^+ b + N z with
        // J^+ = J^T (J J^T)^-1, N = I - J^+ J and z the null-space velocity (0 by default), whose time derivative is
        //   qddot = J^+ (bdot - Jdot qdot) + N (Jdot^T J^+T (qdot - z) + zdot).
        // The second term lives in the null space of J: without it the accelerations integrate to self-motion that
        // slave_velocity never commands.
        if (ns > 6) {
          JointVector<Scalar, NS>& v = ws.v;
          v = qds;
          if (has_null) v -= z;
          const Vector6<Scalar> y = inv.solve_transpose(v);
          JointVector<Scalar, NS>& u = ws.u;
          u.noalias() = s.Jd.transpose().lazyProduct(y);
          if (has_null) u += zd;
          project_out(u);
          out.qddot += u;
        }
      }
      r = safe_norm(s.J.lazyProduct(out.qddot) - ba);
      if (!all_finite(out.qddot)) {
        out.qddot.setZero();
        finite = false;
      }
    }
  }
  if (!finite) {
    if constexpr (vel) out.qdot.setZero();
    return Status::singular;
  }
  if (o.check_limits) {
    if constexpr (vel) flag_velocity_limits(pair.slave(), qs, out.qdot, o.limit_horizon, out.limits);
    // slave_rates holding limits: speed and position are held (and flagged) on qdot, so qddot's look-ahead is 0.
    if constexpr (acc)
      flag_acceleration_limits(pair.slave(), qs, qds, out.qddot, vel && o.hold_limits ? Scalar(0) : o.limit_horizon,
                               out.limits);
  }
  return st;
}

}  // namespace detail

namespace detail {

/// Bodies of the evaluations below, on joint vectors (the public forms take ArmState).
template <typename Scalar, int NM, int NS, typename DM>
Pose<Scalar> slave_target_at(const CooperativePair<Scalar, NM, NS>& pair, const Eigen::MatrixBase<DM>& q_master,
                             const Grasp<Scalar>& grasp) noexcept {
  PassOut<Scalar, NM> m;
  chain_pass<kPose>(pair.master(), q_master, m);
  const Pose<Scalar> T = slave_target_in_reference(m.R, m.p, grasp);
  Pose<Scalar> out = Pose<Scalar>::Identity();
  out.linear().noalias() = pair.slave_base_rotation().transpose() * T.linear();
  out.translation().noalias() =
      pair.slave_base_rotation().transpose() * (T.translation() - pair.slave_base_translation());
  return out;
}

template <typename Scalar, int NM, int NS, typename DM, typename DS>
Grasp<Scalar> closing_grasp_at(const CooperativePair<Scalar, NM, NS>& pair, const Eigen::MatrixBase<DM>& q_master,
                               const Eigen::MatrixBase<DS>& q_slave, const Vector3<Scalar>& spin_axis) noexcept {
  PassOut<Scalar, NM> m;
  chain_pass<kPose>(pair.master(), q_master, m);
  PassOut<Scalar, NS> s;
  chain_pass<kPose>(pair.slave(), q_slave, s);
  Pose<Scalar> T2 = Pose<Scalar>::Identity(), T1 = Pose<Scalar>::Identity();
  T2.linear() = m.R;
  T2.translation() = m.p;
  T1.linear().noalias() = pair.slave_base_rotation() * s.R;
  T1.translation() = pair.slave_base_rotation() * s.p + pair.slave_base_translation();
  return grasp_from_tool_poses(T2, T1, spin_axis);
}

template <typename Scalar, int NM, int NS, typename DM, typename DS>
Vector6<Scalar> constraint_residual_at(const CooperativePair<Scalar, NM, NS>& pair,
                                       const Eigen::MatrixBase<DM>& q_master, const Eigen::MatrixBase<DS>& q_slave,
                                       const Grasp<Scalar>& grasp) noexcept {
  PassOut<Scalar, NM> m;
  chain_pass<kPose>(pair.master(), q_master, m);
  PassOut<Scalar, NS> s;
  chain_pass<kPose>(pair.slave(), q_slave, s);
  const auto& Rb = pair.slave_base_rotation();
  const Matrix3<Scalar> R1 = Rb * s.R;
  const Vector3<Scalar> p1 = Rb * s.p + pair.slave_base_translation();
  const Pose<Scalar> T = slave_target_in_reference(m.R, m.p, grasp);
  return pose_difference<Scalar>(R1, p1, T.linear(), T.translation());
}

/// The velocity-level solve on vectors, with the size check a vector form needs before it binds fixed-size views.
template <typename Scalar, int NM, int NS, typename DM, typename DMd, typename DS>
VelocityResult<Scalar, NS> slave_velocity_at(const CooperativePair<Scalar, NM, NS>& pair,
                                             const Eigen::MatrixBase<DM>& q_master,
                                             const Eigen::MatrixBase<DMd>& qdot_master,
                                             const Eigen::MatrixBase<DS>& q_slave, const Grasp<Scalar>& grasp,
                                             const CooperationOptions<Scalar>& options,
                                             NullSpaceInput<Scalar, NS> z) noexcept {
  VelocityResult<Scalar, NS> res;
  JointVector<Scalar, NS> unused;
  Scalar unused_residual{0};
  if (!sizes_are(pair.master().size(), q_master, qdot_master) || q_slave.size() != pair.slave().size()) {
    res.qdot.setZero(pair.slave().size());
    res.limits.reset(pair.slave().size());
    res.status = Status::invalid_input;
    return res;
  }
  SlaveScratch<Scalar, NM, NS> ws;
  res.status = solve_slave<kVelocityLevel, Scalar, NM, NS>(
      pair, q_master, qdot_master, qdot_master, q_slave, q_slave, grasp, options,
      SlaveOutputs<Scalar, NS>{res.qdot, unused, res.limits, res.diagnostics, unused_residual, res.closed}, ws, z);
  return res;
}

}  // namespace detail

/// Eqs 5-6: the slave tool pose that closes the chain for the master's joints and the grasp,
/// O1_T_T1 = B^-1 FK_master(q2) [R(theta), r] with R(theta) = grasp.rotation() (eq 7 by default). An evaluation.
/// Frames: the result in the slave base O1, the grasp in the master tool T2.
/// \param pair the two chains and the slave base B = O2_T_O1
/// \param master master joints q [rad or m], pair.master().size() entries (the rates are not read)
/// \param grasp slave tool in master tool coordinates (r [m], theta [rad])
/// \return O1_T_T1 [m]
/// \pre pair.valid(), grasp.valid() and finite inputs (not checked; slave_position checks them)
template <typename Scalar, int NM, int NS>
Pose<Scalar> slave_target(const CooperativePair<Scalar, NM, NS>& pair, const ArmState<Scalar, NM>& master,
                          const Grasp<Scalar>& grasp) noexcept {
  return detail::slave_target_at(pair, master.q, grasp);
}

/// The grasp that satisfies eqs 5-7 at the two arms' joints: r and rotation_offset are the slave tool pose in the
/// master tool frame there (grasp_from_tool_poses), theta = 0, rates zero, the spin about spin_axis.
/// constraint_residual(pair, master, slave, closing_grasp(pair, master, slave)) is zero to rounding.
/// \param pair the two chains and the slave base O2_T_O1
/// \param master master joints q, pair.master().size() entries (the rates are not read)
/// \param slave slave joints q, pair.slave().size() entries (the rates are not read)
/// \param spin_axis unit spin axis a in T2 coordinates
/// \return the grasp, in the master tool frame T2 [m, rad]
/// \pre pair.valid(), finite inputs, a unit spin_axis (not checked: the result's valid() tells)
template <typename Scalar, int NM, int NS>
Grasp<Scalar> closing_grasp(const CooperativePair<Scalar, NM, NS>& pair, const ArmState<Scalar, NM>& master,
                            const ArmState<Scalar, NS>& slave,
                            const typename Pose<Scalar>::VectorType& spin_axis = Vector3<Scalar>::UnitZ()) noexcept {
  return detail::closing_grasp_at(pair, master.q, slave.q, spin_axis);
}

/// The residual of eqs 5-6: [p_target - p1; log(R_target R1^T)], where (R1, p1) = B FK_slave(q1) is the actual
/// slave tool and (R_target, p_target) = (R2 R(theta), p2 + R2 r) the pose eqs 5-6 demand. The position part is
/// eq 5's left side, the orientation part the rotation vector taking the actual slave tool to the demanded one
/// (eq 6). Zero when the chain is closed. An evaluation.
/// Frames: O2 axes, the position part at the slave tool origin.
/// \param pair the two chains and the slave base O2_T_O1
/// \param master master joints q, pair.master().size() entries (the rates are not read)
/// \param slave slave joints q, pair.slave().size() entries (the rates are not read)
/// \param grasp slave tool in master tool coordinates
/// \return the 6-vector [m (rows 0-2); rad (rows 3-5)]
/// \pre pair.valid() and finite inputs (not checked)
template <typename Scalar, int NM, int NS>
Vector6<Scalar> constraint_residual(const CooperativePair<Scalar, NM, NS>& pair, const ArmState<Scalar, NM>& master,
                                    const ArmState<Scalar, NS>& slave, const Grasp<Scalar>& grasp) noexcept {
  return detail::constraint_residual_at(pair, master.q, slave.q, grasp);
}

/// Eqs 8-11 (eq 11 with the +theta_dot sign of the docs/math.md erratum): slave joint velocities
/// that keep the closed chain closed while the master moves with qdot_master and the grasp changes:
///   J_s(q1) q1dot = [ v2 + omega2 x (R2 r) + R2 r_dot ;  omega2 + theta_dot o ],  o = R2 a (a = spin_axis),
/// with (v2, omega2) = J_m(q2) q2dot the master tool twist, all in O2 (solved in O1 coordinates). With
/// options.pose_gain > 0 the right side gains pose_gain * constraint_residual (drift correction).
/// Diagnostics: sigma_min of J_s, damping, residual_norm = ||J_s qdot - rhs||, the closure. No allocation for fixed
/// sizes (SlaveSolver: none for run-time sizes either).
/// Frames: the constraint is formed in O2 and solved in O1 coordinates; the grasp (r, r_dot) in T2.
/// \param pair the two chains and the slave base O2_T_O1
/// \param master master state (q, qdot used) [rad or m, rad/s or m/s], pair.master().size() entries each
/// \param slave slave state (q used) [rad or m], pair.slave().size() entries (>= 6; more: minimum norm +
///        options.null_space)
/// \param grasp slave tool in master tool coordinates (r [m], theta, offset, spin axis) and derivatives
///        (r_dot [m/s], theta_dot [rad/s])
/// \param options damping, feedback gains (pose_gain [1/s]), limit checks, closure tolerance
/// \return qdot [rad/s or m/s], the slave's size, with status ok; damped (usable, near a singularity); singular
///         (sigma_min below options.damping.singular_threshold, on every path: finite but dominated by damping);
///         invalid_input (invalid pair, options or grasp (Grasp::valid), a size mismatch, or finite inputs so large
///         the demanded twist overflows: qdot = 0); non_finite_input (NaN/Inf in an input: qdot = 0).
///         Independently, `limits` flags each joint whose speed limit qdot exceeds or whose q + qdot *
///         limit_horizon leaves its range (never clamped; with options.hold_limits held instead,
///         diagnostics.task_scale < 1 where the task gave way).
template <typename Scalar, int NM, int NS>
VelocityResult<Scalar, NS> slave_velocity(const CooperativePair<Scalar, NM, NS>& pair,
                                          const ArmState<Scalar, NM>& master, const ArmState<Scalar, NS>& slave,
                                          const Grasp<Scalar>& grasp,
                                          const CooperationOptions<Scalar>& options = {}) noexcept {
  return detail::slave_velocity_at(pair, master.q, master.qdot, slave.q, grasp, options, {});
}

/// slave_velocity for a redundant slave with a secondary joint velocity z in the null space of J_s (eqs 8-11 with
/// the null-space term): qdot = J^+ b + (I - J^+ J) z (plus options.null_space's objective). No effect for a
/// 6-joint slave. The options have no default here, so that `slave_velocity(pair, master, slave, grasp, {})` means
/// the options.
/// \param pair, master, slave, grasp, options the arguments of slave_velocity, with the same frames and units
/// \param z secondary joint velocity [rad/s or m/s], pair.slave().size() entries
/// \return slave_velocity's result and statuses; also invalid_input for a z of the wrong size, non_finite_input for
///         NaN/Inf in it
/// \see slave_velocity
template <typename Scalar, int NM, int NS>
VelocityResult<Scalar, NS> slave_velocity(const CooperativePair<Scalar, NM, NS>& pair,
                                          const ArmState<Scalar, NM>& master, const ArmState<Scalar, NS>& slave,
                                          const Grasp<Scalar>& grasp, const JointVector<Scalar, NS>& z,
                                          const CooperationOptions<Scalar>& options) noexcept {
  return detail::slave_velocity_at(pair, master.q, master.qdot, slave.q, grasp, options,
                                   detail::NullSpaceInput<Scalar, NS>{&z, nullptr});
}

/// Eqs 12-13, correctly differentiated (docs/math.md errata 7-8: the paper's eq 12 is not a derivative of eq 11):
/// slave joint accelerations for master motion (q2, q2dot, q2ddot), slave state (q1, q1dot) and the grasp with its
/// derivatives:
///   p1ddot    = a2 + alpha2 x w + omega2 x (omega2 x w) + 2 omega2 x (R2 r_dot) + R2 r_ddot,   w = R2 r
///   omega1dot = alpha2 + theta_ddot o + theta_dot (omega2 x o)
///   q1ddot    = J_s^-1 [ (p1ddot; omega1dot) - Jdot_s q1dot ]
/// and, for a redundant slave (N > 6), + (I - J_s^+ J_s) (Jdot_s^T J_s^+T (q1dot - z) + zdot), z and zdot the
/// null-space velocity of options.null_space (0 by default) and its rate: the time derivative of slave_velocity's
/// solution (docs/math.md), so integrating q1ddot reproduces slave_velocity.
/// (a2, alpha2) = J_m q2ddot + Jdot_m q2dot, classical accelerations in O2. With accel_stiffness/accel_damping > 0
/// a PD correction on the pose and twist residuals is added. Diagnostics as slave_velocity.
/// Frames: classical accelerations (d/dt of the twists), formed in O2 and solved in O1 coordinates; grasp in T2.
/// \param pair the two chains and the slave base O2_T_O1
/// \param master master state (q, qdot, qddot), pair.master().size() entries each
/// \param slave slave state (q, qdot; qddot is not read), pair.slave().size() entries each
/// \param grasp slave tool in master tool coordinates and derivatives (r_ddot [m/s^2], theta_ddot [rad/s^2])
/// \param options damping, feedback gains (accel_stiffness [1/s^2], accel_damping [1/s]), limit checks
/// \return qddot [rad/s^2 or m/s^2], the slave's size, with the statuses of slave_velocity (ok, damped, singular,
///         invalid_input, non_finite_input; qddot = 0 when not computed); `limits` flags acceleration limits, and
///         speed and position limits looked ahead by limit_horizon
template <typename Scalar, int NM, int NS>
AccelerationResult<Scalar, NS> slave_acceleration(const CooperativePair<Scalar, NM, NS>& pair,
                                                  const ArmState<Scalar, NM>& master, const ArmState<Scalar, NS>& slave,
                                                  const Grasp<Scalar>& grasp,
                                                  const CooperationOptions<Scalar>& options = {}) noexcept {
  AccelerationResult<Scalar, NS> res;
  JointVector<Scalar, NS> unused;
  Scalar unused_residual{0};
  detail::SlaveScratch<Scalar, NM, NS> ws;
  res.status = detail::solve_slave<detail::kAccelerationLevel, Scalar, NM, NS>(
      pair, master.q, master.qdot, master.qddot, slave.q, slave.qdot, grasp, options,
      detail::SlaveOutputs<Scalar, NS>{unused, res.qddot, res.limits, res.diagnostics, unused_residual, res.closed},
      ws);
  return res;
}

/// One cooperation tick: slave_velocity and slave_acceleration in one call, from one master pass, one slave pass
/// and one factorisation of J_s. qdot is eq 11's solution (with pose_gain feedback), qddot eqs 12-13's at the
/// slave state (q1, q1dot) (with the PD feedback); both equal what the two separate calls return whenever both
/// succeed, at about half the work. One status for the tick: an input that overflows either level makes it
/// invalid_input (qdot = qddot = 0). Typical use: slave.qdot = last tick's commanded qdot (or the measured one).
/// Eqs 8-13. Frames: the constraint is formed in O2 and solved in O1 coordinates; grasp in T2.
/// \param pair the two chains and the slave base O2_T_O1
/// \param master master state (q, qdot, qddot), pair.master().size() entries each
/// \param slave slave state (q, qdot; qddot is not read), pair.slave().size() entries each
/// \param grasp slave tool in master tool coordinates (r, theta, offset, spin axis) and derivatives
/// \param options damping, feedback gains, limit checks (CooperationOptions)
/// \return qdot [rad/s or m/s] and qddot [rad/s^2 or m/s^2], the slave's size, with one status for both levels
///         (they share the factorisation): those of slave_velocity (ok, damped, singular, invalid_input,
///         non_finite_input), and singular with qdot = qddot = 0 when either solution is not finite; `limits` =
///         slave_velocity's flags on qdot | slave_acceleration's on qddot
template <typename Scalar, int NM, int NS>
SlaveRatesResult<Scalar, NS> slave_rates(const CooperativePair<Scalar, NM, NS>& pair,
                                         const ArmState<Scalar, NM>& master, const ArmState<Scalar, NS>& slave,
                                         const Grasp<Scalar>& grasp,
                                         const CooperationOptions<Scalar>& options = {}) noexcept {
  SlaveRatesResult<Scalar, NS> res;
  detail::SlaveScratch<Scalar, NM, NS> ws;
  res.status = detail::solve_slave<detail::kVelocityLevel | detail::kAccelerationLevel, Scalar, NM, NS>(
      pair, master.q, master.qdot, master.qddot, slave.q, slave.qdot, grasp, options,
      detail::SlaveOutputs<Scalar, NS>{res.qdot, res.qddot, res.limits, res.diagnostics,
                                       res.diagnostics.acceleration_residual_norm, res.closed},
      ws);
  return res;
}

/// slave_rates for a redundant slave (N > 6) with a user-given secondary joint velocity z [rad/s or m/s] and its
/// rate z_dot [rad/s^2 or m/s^2] in the null space of J_s (added to options.null_space's objective, if any):
///   qdot = J^+ b + N z,   qddot = J^+ (bdot - Jdot qdot) + N (Jdot^T J^+T (qdot - z) + z_dot),   N = I - J^+ J,
/// the second the time derivative of the first when slave.qdot is last tick's qdot. J_s qdot and J_s qddot are those
/// of slave_rates (the task is unchanged; near a singularity, status damped, N is not an exact projection and part
/// of z reaches the task). For a 6-joint slave z and z_dot have no effect (no null space).
/// Eqs 8-13 with the null-space term (docs/math.md, "Redundant slaves").
/// \param pair, master, slave, grasp, options the arguments of slave_rates, with the same frames and units
/// \param z secondary joint velocity [rad/s or m/s], in the slave's joint space, pair.slave().size() entries
/// \param z_dot its time derivative along the motion [rad/s^2 or m/s^2], pair.slave().size() entries (zero for a
///        constant z)
/// \return slave_rates' result and statuses; also invalid_input for a z or z_dot of the wrong size,
///         non_finite_input for NaN/Inf in them
/// \see slave_rates
template <typename Scalar, int NM, int NS>
SlaveRatesResult<Scalar, NS> slave_rates(const CooperativePair<Scalar, NM, NS>& pair,
                                         const ArmState<Scalar, NM>& master, const ArmState<Scalar, NS>& slave,
                                         const Grasp<Scalar>& grasp, const JointVector<Scalar, NS>& z,
                                         const JointVector<Scalar, NS>& z_dot,
                                         const CooperationOptions<Scalar>& options = {}) noexcept {
  SlaveRatesResult<Scalar, NS> res;
  detail::SlaveScratch<Scalar, NM, NS> ws;
  res.status = detail::solve_slave<detail::kVelocityLevel | detail::kAccelerationLevel, Scalar, NM, NS>(
      pair, master.q, master.qdot, master.qddot, slave.q, slave.qdot, grasp, options,
      detail::SlaveOutputs<Scalar, NS>{res.qdot, res.qddot, res.limits, res.diagnostics,
                                       res.diagnostics.acceleration_residual_norm, res.closed},
      ws, detail::NullSpaceInput<Scalar, NS>{&z, &z_dot});
  return res;
}

/// Slave joint values closing the chain for the master's joints and the grasp (eqs 5-6 solved by
/// inverse_kinematics on the slave, from slave.q as the seed), with inverse_kinematics' diagnostics.
/// In a control tick pass options.max_restarts = 0: restarts are bounded only by max_total_iterations, and a
/// restart's answer may lie far from the seed.
/// Frames: the slave target is formed in O2 and solved in O1; the grasp in T2.
/// \param pair the two chains and the slave base O2_T_O1
/// \param master master joints q [rad or m], pair.master().size() entries (the rates are not read)
/// \param slave the seed: slave joints q, pair.slave().size() entries (the rates are not read)
/// \param grasp slave tool in master tool coordinates [m, rad]
/// \param options IK tolerances, iteration and restart bounds (IkOptions)
/// \return the slave joints q (pair.slave().size() entries) with the statuses of inverse_kinematics (ok,
///         not_converged, unreachable, invalid_input, non_finite_input); invalid_input also for an invalid pair or
///         grasp or a size mismatch, non_finite_input for NaN/Inf in master.q or the grasp
/// \see inverse_kinematics
template <typename Scalar, int NM, int NS>
IkResult<Scalar, NS> slave_position(const CooperativePair<Scalar, NM, NS>& pair, const ArmState<Scalar, NM>& master,
                                    const ArmState<Scalar, NS>& slave, const Grasp<Scalar>& grasp,
                                    const IkOptions<Scalar>& options = {}) noexcept {
  const bool structure_ok =
      pair.valid() && master.q.size() == pair.master().size() && slave.q.size() == pair.slave().size();
  if (!structure_ok || !detail::all_finite(master.q) || !grasp.finite() || !grasp.valid()) {
    IkResult<Scalar, NS> res;
    res.q.setZero(pair.slave().size());
    res.limits.reset(pair.slave().size());
    res.at_limit.reset(pair.slave().size());
    res.status = structure_ok && (!detail::all_finite(master.q) || !grasp.finite()) ? Status::non_finite_input
                                                                                    : Status::invalid_input;
    return res;
  }
  return inverse_kinematics(pair.slave(), slave.q, detail::slave_target_at(pair, master.q, grasp), options);
}

// ---- The 0.2 forms, kept for one release (CHANGELOG 0.3.0 "BREAKING" gives each one's replacement). -------------

/// 0.2 form of slave_target: the master joints as a vector.
/// \param pair, grasp the arguments of slave_target
/// \param q_master master joints (master.q of slave_target)
/// \return O1_T_T1, the slave tool in the slave base frame [m]
/// \see slave_target
template <typename Scalar, int NM, int NS, typename DM>
[[deprecated("0.3: slave_target(pair, ArmState(q_master), grasp)")]] Pose<Scalar> slave_target(
    const CooperativePair<Scalar, NM, NS>& pair, const Eigen::MatrixBase<DM>& q_master,
    const Grasp<Scalar>& grasp) noexcept {
  return detail::slave_target_at(pair, q_master, grasp);
}

/// 0.2 form of closing_grasp: the joints as vectors.
/// \param pair, spin_axis the arguments of closing_grasp
/// \param q_master, q_slave master and slave joints (master.q and slave.q of closing_grasp)
/// \return the closing grasp, in the master tool frame T2
/// \see closing_grasp
template <typename Scalar, int NM, int NS, typename DM, typename DS>
[[deprecated("0.3: closing_grasp(pair, ArmState(q_master), ArmState(q_slave)[, spin_axis])")]] Grasp<Scalar>
closing_grasp(const CooperativePair<Scalar, NM, NS>& pair, const Eigen::MatrixBase<DM>& q_master,
              const Eigen::MatrixBase<DS>& q_slave,
              const typename Pose<Scalar>::VectorType& spin_axis = Vector3<Scalar>::UnitZ()) noexcept {
  return detail::closing_grasp_at(pair, q_master, q_slave, spin_axis);
}

/// 0.2 form of constraint_residual: the joints as vectors.
/// \param pair, grasp the arguments of constraint_residual
/// \param q_master, q_slave master and slave joints (master.q and slave.q of constraint_residual)
/// \return the 6-vector residual in O2 [m; rad]
/// \see constraint_residual
template <typename Scalar, int NM, int NS, typename DM, typename DS>
[[deprecated("0.3: constraint_residual(pair, ArmState(q_master), ArmState(q_slave), grasp)")]] Vector6<Scalar>
constraint_residual(const CooperativePair<Scalar, NM, NS>& pair, const Eigen::MatrixBase<DM>& q_master,
                    const Eigen::MatrixBase<DS>& q_slave, const Grasp<Scalar>& grasp) noexcept {
  return detail::constraint_residual_at(pair, q_master, q_slave, grasp);
}

/// 0.2 form of slave_velocity: the slave joints as a vector.
/// \param pair, master, grasp, options the arguments of slave_velocity
/// \param q_slave slave joints (slave.q of slave_velocity)
/// \return slave_velocity's result and statuses
/// \see slave_velocity
template <typename Scalar, int NM, int NS, typename DS>
[[deprecated("0.3: slave_velocity(pair, master, ArmState(q_slave), grasp, options)")]] VelocityResult<Scalar, NS>
slave_velocity(const CooperativePair<Scalar, NM, NS>& pair, const ArmState<Scalar, NM>& master,
               const Eigen::MatrixBase<DS>& q_slave, const Grasp<Scalar>& grasp,
               const CooperationOptions<Scalar>& options = {}) noexcept {
  return detail::slave_velocity_at(pair, master.q, master.qdot, q_slave, grasp, options, {});
}

/// 0.2 form of slave_velocity: the states as three vectors.
/// \param pair, grasp, options the arguments of slave_velocity
/// \param q_master, qdot_master master joints and rates (master.q, master.qdot of slave_velocity)
/// \param q_slave slave joints (slave.q of slave_velocity)
/// \return slave_velocity's result and statuses
/// \see slave_velocity
template <typename Scalar, int NM, int NS, typename DM, typename DMd, typename DS>
[[deprecated(
    "0.3: slave_velocity(pair, ArmState(q_m, qdot_m), ArmState(q_s), grasp, options)")]] VelocityResult<Scalar, NS>
slave_velocity(const CooperativePair<Scalar, NM, NS>& pair, const Eigen::MatrixBase<DM>& q_master,
               const Eigen::MatrixBase<DMd>& qdot_master, const Eigen::MatrixBase<DS>& q_slave,
               const Grasp<Scalar>& grasp, const CooperationOptions<Scalar>& options = {}) noexcept {
  return detail::slave_velocity_at(pair, q_master, qdot_master, q_slave, grasp, options, {});
}

/// 0.2 form of slave_velocity with z: the slave joints as a vector, z after the options.
/// \param pair, master, grasp, options, z the arguments of slave_velocity with z
/// \param q_slave slave joints (slave.q of slave_velocity)
/// \return slave_velocity's result and statuses
/// \see slave_velocity
template <typename Scalar, int NM, int NS, typename DS>
[[deprecated("0.3: slave_velocity(pair, master, ArmState(q_slave), grasp, z, options)")]] VelocityResult<Scalar, NS>
slave_velocity(const CooperativePair<Scalar, NM, NS>& pair, const ArmState<Scalar, NM>& master,
               const Eigen::MatrixBase<DS>& q_slave, const Grasp<Scalar>& grasp,
               const CooperationOptions<Scalar>& options, const JointVector<Scalar, NS>& z) noexcept {
  return detail::slave_velocity_at(pair, master.q, master.qdot, q_slave, grasp, options,
                                   detail::NullSpaceInput<Scalar, NS>{&z, nullptr});
}

/// 0.2 form of slave_acceleration: the states as five vectors.
/// \param pair, grasp, options the arguments of slave_acceleration
/// \param q_master, qdot_master, qddot_master master joints, rates and accelerations (master.q, .qdot, .qddot)
/// \param q_slave, qdot_slave slave joints and rates (slave.q, slave.qdot)
/// \return slave_acceleration's result and statuses; invalid_input also for a vector of the wrong size
/// \see slave_acceleration
template <typename Scalar, int NM, int NS, typename DM, typename DMd, typename DMdd, typename DS, typename DSd>
[[deprecated(
    "0.3: slave_acceleration(pair, ArmState(q_master, qdot_master, qddot_master), ArmState(q_slave, qdot_slave), "
    "grasp, options)")]] AccelerationResult<Scalar, NS>
slave_acceleration(const CooperativePair<Scalar, NM, NS>& pair, const Eigen::MatrixBase<DM>& q_master,
                   const Eigen::MatrixBase<DMd>& qdot_master, const Eigen::MatrixBase<DMdd>& qddot_master,
                   const Eigen::MatrixBase<DS>& q_slave, const Eigen::MatrixBase<DSd>& qdot_slave,
                   const Grasp<Scalar>& grasp, const CooperationOptions<Scalar>& options = {}) noexcept {
  AccelerationResult<Scalar, NS> res;
  JointVector<Scalar, NS> unused;
  Scalar unused_residual{0};
  if (!detail::sizes_are(pair.master().size(), q_master, qdot_master, qddot_master) ||
      !detail::sizes_are(pair.slave().size(), q_slave, qdot_slave)) {
    res.qddot.setZero(pair.slave().size());
    res.limits.reset(pair.slave().size());
    res.status = Status::invalid_input;
    return res;
  }
  detail::SlaveScratch<Scalar, NM, NS> ws;
  res.status = detail::solve_slave<detail::kAccelerationLevel, Scalar, NM, NS>(
      pair, q_master, qdot_master, qddot_master, q_slave, qdot_slave, grasp, options,
      detail::SlaveOutputs<Scalar, NS>{unused, res.qddot, res.limits, res.diagnostics, unused_residual, res.closed},
      ws);
  return res;
}

/// 0.2 form of slave_rates with z: z and z_dot after the options.
/// \param pair, master, slave, grasp, options, z, z_dot the arguments of slave_rates with z
/// \return slave_rates' result and statuses
/// \see slave_rates
template <typename Scalar, int NM, int NS>
[[deprecated("0.3: slave_rates(pair, master, slave, grasp, z, z_dot, options)")]] SlaveRatesResult<Scalar, NS>
slave_rates(const CooperativePair<Scalar, NM, NS>& pair, const ArmState<Scalar, NM>& master,
            const ArmState<Scalar, NS>& slave, const Grasp<Scalar>& grasp, const CooperationOptions<Scalar>& options,
            const JointVector<Scalar, NS>& z, const JointVector<Scalar, NS>& z_dot) noexcept {
  return slave_rates(pair, master, slave, grasp, z, z_dot, options);
}

/// 0.2 form of slave_position: the master joints and the seed as vectors, the grasp before the seed.
/// \param pair, grasp, options the arguments of slave_position
/// \param q_master master joints (master.q of slave_position)
/// \param seed slave joints to start from (slave.q of slave_position)
/// \return slave_position's result and statuses; invalid_input also for a vector of the wrong size
/// \see slave_position
template <typename Scalar, int NM, int NS, typename DM, typename DSeed>
[[deprecated("0.3: slave_position(pair, ArmState(q_master), ArmState(seed), grasp, options)")]] IkResult<Scalar, NS>
slave_position(const CooperativePair<Scalar, NM, NS>& pair, const Eigen::MatrixBase<DM>& q_master,
               const Grasp<Scalar>& grasp, const Eigen::MatrixBase<DSeed>& seed,
               const IkOptions<Scalar>& options = {}) noexcept {
  if (q_master.size() != pair.master().size() || seed.size() != pair.slave().size()) {
    IkResult<Scalar, NS> res;
    res.q.setZero(pair.slave().size());
    res.limits.reset(pair.slave().size());
    res.at_limit.reset(pair.slave().size());
    res.status = Status::invalid_input;
    return res;
  }
  return slave_position(pair, ArmState<Scalar, NM>(q_master), ArmState<Scalar, NS>(seed), grasp, options);
}

}  // namespace coopkin

// Precompiled instances (coopkin::instances, detail/instances.hpp): declared here, defined in the library.
#if defined(COOPKIN_EXTERN_INSTANCES) && !defined(COOPKIN_DEFINE_INSTANCES)
#include "detail/instances.hpp"
namespace coopkin {
COOPKIN_INSTANCES_FOR_PAIRS(COOPKIN_INSTANCES_COOPERATION, extern, double)
COOPKIN_INSTANCES_FOR_PAIRS(COOPKIN_INSTANCES_COOPERATION, extern, float)
}  // namespace coopkin
#endif
