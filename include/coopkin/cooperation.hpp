// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file cooperation.hpp
/// Master/slave cooperation of two serial chains: pose constraint (eqs 5-7), joint velocity constraint (eqs 8-11)
/// and joint acceleration constraint (eqs 12-13), derived as in docs/math.md (which lists the paper's errata).
///
/// Frames (paper notation): the master base O2 is the reference frame. The slave base O1 sits at
/// B = O2_T_O1 (`slave_base`). T2 is the master tool frame, T1 the slave tool frame. q2 = master joints,
/// q1 = slave joints. The grasp (r, theta) is the pose of T1 in T2: r = origin of T1 in T2 coordinates,
/// R(theta) = eq 7 (T1's z axis opposite T2's, spun by theta about Z_T2). All twists and accelerations below are
/// [linear; angular] with linear parts taken at the tool origins; "classical" accelerations (d/dt of those).

#include <cmath>

#include "chain.hpp"
#include "damping.hpp"
#include "detail/chain_pass.hpp"
#include "detail/dls.hpp"
#include "detail/so3.hpp"
#include "status.hpp"

namespace coopkin {

/// Relative configuration of the slave tool T1 in the master tool T2 and its first two time derivatives.
/// r [m], r_dot [m/s], r_ddot [m/s^2] in T2 coordinates (derivatives taken in T2, i.e. as seen by the master tool);
/// theta [rad] spin about Z_T2 with theta_dot [rad/s], theta_ddot [rad/s^2].
template <typename Scalar>
struct Grasp {
  Eigen::Matrix<Scalar, 3, 1> r{Eigen::Matrix<Scalar, 3, 1>::Zero()};       ///< T1 origin in T2 coordinates [m]
  Eigen::Matrix<Scalar, 3, 1> r_dot{Eigen::Matrix<Scalar, 3, 1>::Zero()};   ///< d/dt of r in T2 [m/s]
  Eigen::Matrix<Scalar, 3, 1> r_ddot{Eigen::Matrix<Scalar, 3, 1>::Zero()};  ///< d2/dt2 of r in T2 [m/s^2]
  Scalar theta{0};       ///< spin of T1 about Z_T2, eq 7 [rad]
  Scalar theta_dot{0};   ///< [rad/s]
  Scalar theta_ddot{0};  ///< [rad/s^2]

  /// The same grasp in another scalar type (e.g. double -> float for firmware).
  template <typename NewScalar>
  Grasp<NewScalar> cast() const noexcept {
    Grasp<NewScalar> g;
    g.r = r.template cast<NewScalar>();
    g.r_dot = r_dot.template cast<NewScalar>();
    g.r_ddot = r_ddot.template cast<NewScalar>();
    g.theta = NewScalar(theta);
    g.theta_dot = NewScalar(theta_dot);
    g.theta_ddot = NewScalar(theta_ddot);
    return g;
  }

  /// True when every field is finite.
  bool finite() const noexcept {
    const Eigen::Matrix<Scalar, 3, 1> t(theta, theta_dot, theta_ddot);
    return detail::all_finite(r) && detail::all_finite(r_dot) && detail::all_finite(r_ddot) && detail::all_finite(t);
  }
};
using Graspd = Grasp<double>;  ///< Grasp in double
using Graspf = Grasp<float>;   ///< Grasp in float

/// Eq 7: rotation of T1 relative to T2, R(theta) = [[-c, -s, 0], [-s, c, 0], [0, 0, -1]] = Rz(theta + pi) Rx(pi).
/// - Frames: T2_R_T1, the slave tool's axes in master tool coordinates.
/// - Units: theta in rad.
/// - Sizes: 3 x 3.
/// - Pre: theta finite (else NaN entries).
/// - Status: none (an evaluation).
/// - Eq: 7.
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 3> relative_rotation(Scalar theta) noexcept {
  using std::cos;
  using std::sin;
  const Scalar c = cos(theta), s = sin(theta);
  Eigen::Matrix<Scalar, 3, 3> R;
  R << -c, -s, Scalar(0), -s, c, Scalar(0), Scalar(0), Scalar(0), Scalar(-1);
  return R;
}

/// Two chains in master/slave mode and the slave base pose O2_T_O1 in the master base frame (the reference frame).
/// Construct as CooperativePair<S, NM, NS>{master, slave, slave_base}.
template <typename Scalar_, int NM, int NS>
class CooperativePair {
 public:
  using Scalar = Scalar_;            ///< the scalar of both chains
  using Master = Chain<Scalar, NM>;  ///< master chain type (base frame O2)
  using Slave = Chain<Scalar, NS>;   ///< slave chain type (base frame O1)
  static_assert(NS == Eigen::Dynamic || NS >= 6, "the slave needs at least 6 joints to follow a 6-D constraint");

  /// Two default chains at a coincident base (valid only for fixed sizes).
  CooperativePair() = default;
  /// master (base O2 = reference frame), slave (base O1), slave_base = O2_T_O1. Check valid() after building.
  CooperativePair(const Master& master, const Slave& slave, const Pose<Scalar>& slave_base)
      : master_(master), slave_(slave), base_rotation_(slave_base.linear()), base_translation_(slave_base.translation()) {
    if (detail::is_rotation(base_rotation_)) base_rotation_ = detail::orthonormalized<Scalar>(base_rotation_);
  }

  /// The master chain (base frame O2).
  const Master& master() const noexcept { return master_; }
  /// The slave chain (base frame O1).
  const Slave& slave() const noexcept { return slave_; }
  /// O2_T_O1: the slave base frame in the master base (reference) frame.
  Pose<Scalar> slave_base() const noexcept {
    Pose<Scalar> T = Pose<Scalar>::Identity();
    T.linear() = base_rotation_;
    T.translation() = base_translation_;
    return T;
  }
  /// O2_R_O1.
  const Eigen::Matrix<Scalar, 3, 3>& slave_base_rotation() const noexcept { return base_rotation_; }
  /// Origin of O1 in O2 [m].
  const Eigen::Matrix<Scalar, 3, 1>& slave_base_translation() const noexcept { return base_translation_; }
  /// Both chains valid, the slave has >= 6 joints, and the base pose is a finite rigid transform.
  bool valid() const noexcept {
    return master_.valid() && slave_.valid() && slave_.size() >= 6 && detail::is_rotation(base_rotation_) &&
           detail::all_finite(base_translation_);
  }

  /// The same pair in another scalar type.
  template <typename NewScalar>
  CooperativePair<NewScalar, NM, NS> cast() const {
    return CooperativePair<NewScalar, NM, NS>(master_.template cast<NewScalar>(), slave_.template cast<NewScalar>(),
                                              slave_base().template cast<NewScalar>());
  }

 private:
  Master master_{};
  Slave slave_{};
  Eigen::Matrix<Scalar, 3, 3> base_rotation_{Eigen::Matrix<Scalar, 3, 3>::Identity()};
  Eigen::Matrix<Scalar, 3, 1> base_translation_{Eigen::Matrix<Scalar, 3, 1>::Zero()};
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
  /// AccelerationResult for what is checked).
  bool check_limits{true};
  /// Look-ahead [s] of the position (and, at acceleration level, speed) limit checks: slave_velocity flags joint i
  /// when q_i + qdot_i * limit_horizon leaves [lower, upper]; slave_acceleration when
  /// q_i + qdot_i h + qddot_i h^2 / 2 does, or |qdot_i + qddot_i h| exceeds the speed limit. 0 checks the current
  /// state only. Set it to the time your controller needs to stop or react (one or a few ticks).
  Scalar limit_horizon{Scalar(0.1)};
  /// Damping valid, the gains finite and >= 0, limit_horizon finite and >= 0 (the solves answer
  /// Status::invalid_input otherwise).
  bool valid() const noexcept {
    using std::isfinite;
    return damping.valid() && isfinite(pose_gain) && isfinite(accel_stiffness) && isfinite(accel_damping) &&
           pose_gain >= Scalar(0) && accel_stiffness >= Scalar(0) && accel_damping >= Scalar(0) &&
           isfinite(limit_horizon) && limit_horizon >= Scalar(0);
  }
};

/// Result of slave_velocity. Two independent facts: `status` says how exact qdot is (ok, damped, or why there is
/// none); `limits` says which joints it would drive over a limit (Limit::velocity: |qdot_i| above the speed limit;
/// Limit::position: q_i + qdot_i * options.limit_horizon outside [lower, upper]). Values are never clamped.
template <typename Scalar, int N>
struct VelocityResult {
  Status status{Status::ok};          ///< numerical outcome, see slave_velocity
  Eigen::Matrix<Scalar, N, 1> qdot;   ///< slave joint velocities [rad/s or m/s]
  JointFlags<N> limits{};             ///< limits the solution breaks, per joint (empty when check_limits is off)
  Diagnostics<Scalar> diagnostics{};  ///< sigma_min, damping, residual
  /// The solution may be commanded as is: usable(status) and no limit flag.
  bool ok() const noexcept { return usable(status) && limits.none(); }
};

/// Result of slave_acceleration: `status` as VelocityResult; `limits` per joint: Limit::acceleration (|qddot_i|
/// above the acceleration limit), Limit::velocity (|qdot_i + qddot_i h| above the speed limit) and Limit::position
/// (q_i + qdot_i h + qddot_i h^2 / 2 outside [lower, upper]), h = options.limit_horizon.
template <typename Scalar, int N>
struct AccelerationResult {
  Status status{Status::ok};          ///< numerical outcome, see slave_acceleration
  Eigen::Matrix<Scalar, N, 1> qddot;  ///< slave joint accelerations [rad/s^2 or m/s^2]
  JointFlags<N> limits{};             ///< limits the solution breaks, per joint (empty when check_limits is off)
  Diagnostics<Scalar> diagnostics{};  ///< sigma_min, damping, residual
  /// The solution may be commanded as is: usable(status) and no limit flag.
  bool ok() const noexcept { return usable(status) && limits.none(); }
};

namespace detail {

template <typename Scalar>
Pose<Scalar> slave_target_in_reference(const Mat3<Scalar>& R2, const Vec3<Scalar>& p2, const Grasp<Scalar>& g) noexcept {
  Pose<Scalar> T = Pose<Scalar>::Identity();
  T.linear().noalias() = R2 * relative_rotation(g.theta);
  T.translation() = p2 + R2 * g.r;
  return T;
}

/// Flags of slave_velocity: speed limits, and position limits looked ahead by h [s].
template <typename Scalar, int N, typename DQ, typename DV>
void flag_velocity_limits(const Chain<Scalar, N>& c, const Eigen::MatrixBase<DQ>& q, const Eigen::MatrixBase<DV>& qd,
                          Scalar h, JointFlags<N>& f) noexcept {
  using std::abs;
  for (int i = 0; i < c.size(); ++i) {
    const JointLimits<Scalar>& l = c.joint(i).limits();
    if (!(abs(qd(i)) <= l.velocity)) f.set(i, Limit::velocity);
    const Scalar x = q(i) + qd(i) * h;
    if (!(x >= l.lower && x <= l.upper)) f.set(i, Limit::position);
  }
}

/// Flags of slave_acceleration: acceleration limits, and speed and position limits looked ahead by h [s].
template <typename Scalar, int N, typename DQ, typename DV, typename DA>
void flag_acceleration_limits(const Chain<Scalar, N>& c, const Eigen::MatrixBase<DQ>& q,
                              const Eigen::MatrixBase<DV>& qd, const Eigen::MatrixBase<DA>& qdd, Scalar h,
                              JointFlags<N>& f) noexcept {
  using std::abs;
  for (int i = 0; i < c.size(); ++i) {
    const JointLimits<Scalar>& l = c.joint(i).limits();
    if (!(abs(qdd(i)) <= l.acceleration)) f.set(i, Limit::acceleration);
    if (!(abs(qd(i) + qdd(i) * h) <= l.velocity)) f.set(i, Limit::velocity);
    const Scalar x = q(i) + (qd(i) + Scalar(0.5) * qdd(i) * h) * h;
    if (!(x >= l.lower && x <= l.upper)) f.set(i, Limit::position);
  }
}

/// [p_target - p_actual; log(R_target R_actual^T)] in the reference frame.
template <typename Scalar>
Vec6<Scalar> pose_difference(const Mat3<Scalar>& R_actual, const Vec3<Scalar>& p_actual, const Mat3<Scalar>& R_target,
                             const Vec3<Scalar>& p_target) noexcept {
  Vec6<Scalar> e;
  e.template head<3>() = p_target - p_actual;
  e.template tail<3>() = log_so3(R_target * R_actual.transpose());
  return e;
}

}  // namespace detail

/// Eqs 5-6: the slave tool pose O1_T_T1 (in the slave base frame) that closes the chain for master joints q_master
/// and grasp (r, theta): O1_T_T1 = B^-1 * FK_master(q2) * [R(theta), r]. An evaluation: inputs are assumed finite.
/// - Frames: returns O1_T_T1 (slave tool in the slave base frame); q_master in the master's joint space; grasp in T2.
/// - Units: m, rad.
/// - Sizes: q_master has pair.master().size() entries.
/// - Pre: pair.valid() and finite inputs (not checked: an evaluation; slave_position checks them).
/// - Status: none (an evaluation).
/// - Eq: 5-6 (with eq 7's R(theta)).
template <typename Scalar, int NM, int NS, typename DM>
Pose<Scalar> slave_target(const CooperativePair<Scalar, NM, NS>& pair, const Eigen::MatrixBase<DM>& q_master,
                          const Grasp<Scalar>& grasp) noexcept {
  detail::PassOut<Scalar, NM> m;
  detail::chain_pass<detail::kPose>(pair.master(), q_master, m);
  const Pose<Scalar> T = detail::slave_target_in_reference(m.R, m.p, grasp);
  Pose<Scalar> out = Pose<Scalar>::Identity();
  out.linear().noalias() = pair.slave_base_rotation().transpose() * T.linear();
  out.translation().noalias() = pair.slave_base_rotation().transpose() * (T.translation() - pair.slave_base_translation());
  return out;
}

/// Closed-chain residual in the reference frame O2 (6-vector): [p_target - p1; log(R_target R1^T)] where
/// (R1, p1) = B * FK_slave(q1) is the actual slave tool and (R_target, p_target) = (R2 R(theta), p2 + R2 r) the
/// tool pose eqs 5-6 demand. Position part [m] is eq 5's left side; orientation part [rad] is the rotation vector
/// taking the actual slave tool to the demanded one (eq 6). Zero when the chain is closed. An evaluation: inputs
/// are assumed finite.
/// - Frames: reference frame O2 axes; position part at the slave tool origin.
/// - Units: m (rows 0-2), rad (rows 3-5).
/// - Sizes: q_master and q_slave have the sizes of the pair's chains; the result is a 6-vector.
/// - Pre: pair.valid() and finite inputs (not checked: an evaluation).
/// - Status: none (an evaluation).
/// - Eq: 5-6 (their residual).
template <typename Scalar, int NM, int NS, typename DM, typename DS>
Eigen::Matrix<Scalar, 6, 1> constraint_residual(const CooperativePair<Scalar, NM, NS>& pair,
                                                const Eigen::MatrixBase<DM>& q_master,
                                                const Eigen::MatrixBase<DS>& q_slave,
                                                const Grasp<Scalar>& grasp) noexcept {
  detail::PassOut<Scalar, NM> m;
  detail::chain_pass<detail::kPose>(pair.master(), q_master, m);
  detail::PassOut<Scalar, NS> s;
  detail::chain_pass<detail::kPose>(pair.slave(), q_slave, s);
  const auto& Rb = pair.slave_base_rotation();
  const detail::Mat3<Scalar> R1 = Rb * s.R;
  const detail::Vec3<Scalar> p1 = Rb * s.p + pair.slave_base_translation();
  const Pose<Scalar> T = detail::slave_target_in_reference(m.R, m.p, grasp);
  return detail::pose_difference<Scalar>(R1, p1, T.linear(), T.translation());
}

/// Eq 11 (with the consistent derivation of docs/math.md, including the +theta_dot sign): slave joint velocities
/// that keep the closed chain closed while the master moves with qdot_master and the grasp changes:
///   J_s(q1) q1dot = [ v2 + omega2 x (R2 r) + R2 r_dot ;  omega2 + theta_dot o ],  o = R2 (0,0,1)^T,
/// with (v2, omega2) = J_m(q2) q2dot the master tool twist, all in O2 (solved in O1 coordinates). With
/// options.pose_gain > 0 the right side gains pose_gain * constraint_residual (drift correction).
/// Diagnostics: sigma_min of J_s, damping, residual_norm = ||J_s qdot - rhs||. No allocation for fixed sizes.
/// - Frames: q, qdot in joint space; grasp in T2 (r, r_dot in T2 coordinates); the constraint is formed in O2 and
/// - solved in O1 coordinates.
/// - Units: q rad/m, qdot rad/s or m/s, r m, r_dot m/s, theta_dot rad/s, pose_gain 1/s.
/// - Sizes: q_master and qdot_master have pair.master().size() entries, q_slave and the result pair.slave().size()
/// - (>= 6; more joints: damped least-squares / minimum-norm solution).
/// - Pre: none enforced by assertion; pair.valid(), options.valid(), matching sizes and finite inputs are checked.
/// - Status: ok; damped (usable, near a singularity); singular (sigma_min below options.damping.singular_threshold,
/// - on every path: finite but dominated by damping); invalid_input (invalid pair or options, size mismatch, or finite inputs so large the demanded twist overflows:
/// - qdot = 0); non_finite_input (NaN/Inf in an input: qdot = 0). Independently of the status, `limits` flags each
/// - joint whose speed limit qdot exceeds or whose position q + qdot * limit_horizon leaves its range (never clamped).
/// - Eq: 8-11 (eq 11 with +theta_dot, docs/math.md erratum).
template <typename Scalar, int NM, int NS, typename DM, typename DMd, typename DS>
VelocityResult<Scalar, NS> slave_velocity(const CooperativePair<Scalar, NM, NS>& pair,
                                          const Eigen::MatrixBase<DM>& q_master,
                                          const Eigen::MatrixBase<DMd>& qdot_master,
                                          const Eigen::MatrixBase<DS>& q_slave, const Grasp<Scalar>& grasp,
                                          const CooperationOptions<Scalar>& options = {}) noexcept {
  using detail::Vec3;
  using detail::Vec6;
  VelocityResult<Scalar, NS> res;
  res.qdot.setZero(pair.slave().size());
  res.limits.reset(pair.slave().size());
  if (!pair.valid() || !options.valid() || q_master.size() != pair.master().size() ||
      qdot_master.size() != pair.master().size() || q_slave.size() != pair.slave().size()) {
    res.status = Status::invalid_input;
    return res;
  }
  if (!detail::all_finite(q_master) || !detail::all_finite(qdot_master) || !detail::all_finite(q_slave) ||
      !grasp.finite()) {
    res.status = Status::non_finite_input;
    return res;
  }
  detail::PassOut<Scalar, NM> m;
  detail::chain_pass<detail::kTwist>(pair.master(), q_master, qdot_master, qdot_master, m);
  detail::PassOut<Scalar, NS> s;
  detail::chain_pass<detail::kJacobian>(pair.slave(), q_slave, s);

  const Vec3<Scalar> w = m.R * grasp.r;
  const Vec3<Scalar> omega2 = m.twist.template tail<3>();
  Vec6<Scalar> b;
  b.template head<3>() = m.twist.template head<3>() + omega2.cross(w) + m.R * grasp.r_dot;
  b.template tail<3>() = omega2 + grasp.theta_dot * m.R.col(2);
  const auto& Rb = pair.slave_base_rotation();
  if (options.pose_gain != Scalar(0)) {
    const detail::Mat3<Scalar> R1 = Rb * s.R;
    const Vec3<Scalar> p1 = Rb * s.p + pair.slave_base_translation();
    b += options.pose_gain *
         detail::pose_difference<Scalar>(R1, p1, m.R * relative_rotation(grasp.theta), m.p + w);
  }
  Vec6<Scalar> b1;  // right side in O1 coordinates, where J_s lives
  b1.template head<3>().noalias() = Rb.transpose() * b.template head<3>();
  b1.template tail<3>().noalias() = Rb.transpose() * b.template tail<3>();
  if (!detail::all_finite(b1) || !detail::all_finite(s.J)) {  // finite inputs so large that the twist overflowed
    res.status = Status::invalid_input;
    return res;
  }

  detail::DampedInverse<Scalar, NS> inv;
  Status st = inv.compute(s.J, options.damping);
  res.qdot.noalias() = inv.solve(b1);
  res.diagnostics.min_singular_value = inv.min_singular_value();
  res.diagnostics.damping = inv.damping();
  res.diagnostics.residual_norm = detail::safe_norm(s.J * res.qdot - b1);
  if (!detail::all_finite(res.qdot)) {
    res.qdot.setZero();
    res.status = Status::singular;
    return res;
  }
  if (options.check_limits) detail::flag_velocity_limits(pair.slave(), q_slave, res.qdot, options.limit_horizon, res.limits);
  res.status = st;
  return res;
}

/// Eqs 12-13, correctly differentiated (docs/math.md; the paper's eq 12 is not a derivative of eq 11): slave joint
/// accelerations for master motion (q2, q2dot, q2ddot), slave state (q1, q1dot) and the grasp with its derivatives:
///   p1ddot    = a2 + alpha2 x w + omega2 x (omega2 x w) + 2 omega2 x (R2 r_dot) + R2 r_ddot,   w = R2 r
///   omega1dot = alpha2 + theta_ddot o + theta_dot (omega2 x o)
///   q1ddot    = J_s^-1 [ (p1ddot; omega1dot) - Jdot_s q1dot ]
/// and, for a redundant slave (N > 6), + (I - J_s^+ J_s) Jdot_s^T J_s^+T q1dot: the time derivative of
/// slave_velocity's minimum-norm solution (docs/math.md), so integrating q1ddot reproduces slave_velocity.
/// (a2, alpha2) = J_m q2ddot + Jdot_m q2dot, classical accelerations in O2. With accel_stiffness/accel_damping > 0
/// a PD correction on the pose and twist residuals is added. Diagnostics as slave_velocity.
/// - Frames: as slave_velocity; accelerations are classical (d/dt of the twists), formed in O2, solved in O1.
/// - Units: qddot rad/s^2 or m/s^2, r_ddot m/s^2, theta_ddot rad/s^2, accel_stiffness 1/s^2, accel_damping 1/s.
/// - Sizes: master vectors pair.master().size(), slave vectors and the result pair.slave().size().
/// - Pre: none enforced by assertion; validity, sizes and finiteness are checked as in slave_velocity.
/// - Status: ok, damped, singular, invalid_input, non_finite_input: as slave_velocity (qddot = 0 when not computed).
/// - `limits` flags acceleration limits, and speed/position limits looked ahead by limit_horizon (AccelerationResult).
/// - Eq: 12-13 (correctly differentiated: docs/math.md errata 7-8).
template <typename Scalar, int NM, int NS, typename DM, typename DMd, typename DMdd, typename DS, typename DSd>
AccelerationResult<Scalar, NS> slave_acceleration(const CooperativePair<Scalar, NM, NS>& pair,
                                                  const Eigen::MatrixBase<DM>& q_master,
                                                  const Eigen::MatrixBase<DMd>& qdot_master,
                                                  const Eigen::MatrixBase<DMdd>& qddot_master,
                                                  const Eigen::MatrixBase<DS>& q_slave,
                                                  const Eigen::MatrixBase<DSd>& qdot_slave, const Grasp<Scalar>& grasp,
                                                  const CooperationOptions<Scalar>& options = {}) noexcept {
  using detail::Vec3;
  using detail::Vec6;
  AccelerationResult<Scalar, NS> res;
  res.qddot.setZero(pair.slave().size());
  res.limits.reset(pair.slave().size());
  const int nm = pair.master().size(), ns = pair.slave().size();
  if (!pair.valid() || !options.valid() || q_master.size() != nm || qdot_master.size() != nm ||
      qddot_master.size() != nm || q_slave.size() != ns || qdot_slave.size() != ns) {
    res.status = Status::invalid_input;
    return res;
  }
  if (!detail::all_finite(q_master) || !detail::all_finite(qdot_master) || !detail::all_finite(qddot_master) ||
      !detail::all_finite(q_slave) || !detail::all_finite(qdot_slave) || !grasp.finite()) {
    res.status = Status::non_finite_input;
    return res;
  }
  detail::PassOut<Scalar, NM> m;
  detail::chain_pass<detail::kBias | detail::kAccel>(pair.master(), q_master, qdot_master, qddot_master, m);
  detail::PassOut<Scalar, NS> s;
  // A redundant slave also needs dJ/dt itself for the null-space term of the consistent acceleration (below).
  constexpr unsigned slave_flags = NS == 6 ? (detail::kJacobian | detail::kBias) : unsigned(detail::kJdot);
  detail::chain_pass<slave_flags>(pair.slave(), q_slave, qdot_slave, qdot_slave, s);

  const Vec3<Scalar> omega2 = m.twist.template tail<3>();
  const Vec3<Scalar> a2 = m.accel.template head<3>() + m.bias.template head<3>();
  const Vec3<Scalar> alpha2 = m.accel.template tail<3>() + m.bias.template tail<3>();
  const Vec3<Scalar> w = m.R * grasp.r;
  const Vec3<Scalar> wd = m.R * grasp.r_dot;
  const Vec3<Scalar> o = m.R.col(2);
  Vec6<Scalar> acc;
  acc.template head<3>() =
      a2 + alpha2.cross(w) + omega2.cross(omega2.cross(w)) + Scalar(2) * omega2.cross(wd) + m.R * grasp.r_ddot;
  acc.template tail<3>() = alpha2 + grasp.theta_ddot * o + grasp.theta_dot * omega2.cross(o);

  const auto& Rb = pair.slave_base_rotation();
  if (options.accel_stiffness != Scalar(0) || options.accel_damping != Scalar(0)) {
    const detail::Mat3<Scalar> R1 = Rb * s.R;
    const Vec3<Scalar> p1 = Rb * s.p + pair.slave_base_translation();
    Vec6<Scalar> demanded_twist;
    demanded_twist.template head<3>() = m.twist.template head<3>() + omega2.cross(w) + wd;
    demanded_twist.template tail<3>() = omega2 + grasp.theta_dot * o;
    const Vec6<Scalar> t1 = s.J * qdot_slave;  // actual slave twist, O1 coordinates
    Vec6<Scalar> actual_twist;
    actual_twist.template head<3>() = Rb * t1.template head<3>();
    actual_twist.template tail<3>() = Rb * t1.template tail<3>();
    acc += options.accel_stiffness *
               detail::pose_difference<Scalar>(R1, p1, m.R * relative_rotation(grasp.theta), m.p + w) +
           options.accel_damping * (demanded_twist - actual_twist);
  }
  Vec6<Scalar> b1;
  b1.template head<3>().noalias() = Rb.transpose() * acc.template head<3>();
  b1.template tail<3>().noalias() = Rb.transpose() * acc.template tail<3>();
  b1 -= s.bias;
  if (!detail::all_finite(b1) || !detail::all_finite(s.J)) {  // finite inputs so large that a term overflowed
    res.status = Status::invalid_input;
    return res;
  }

  detail::DampedInverse<Scalar, NS> inv;
  Status st = inv.compute(s.J, options.damping);
  res.qddot.noalias() = inv.solve(b1);
  if constexpr (NS != 6) {
    // Redundant slave (docs/math.md, "Redundant slaves"): slave_velocity returns qdot = J^+ b with
    // J^+ = J^T (J J^T)^-1, whose time derivative is qddot = J^+ (bdot - Jdot qdot) + (I - J^+ J) Jdot^T y,
    // y = (J J^T)^-1 b = J^+T qdot. The second term lives in the null space of J: without it the accelerations
    // integrate to self-motion that slave_velocity never commands.
    if (ns > 6) {
      const detail::Vec6<Scalar> y = inv.inverse().transpose() * qdot_slave;
      Eigen::Matrix<Scalar, NS, 1> u = s.Jd.transpose() * y;
      // Project onto the null space twice: J^+ goes through (J J^T)^-1, whose rounding (the condition number
      // squared) would otherwise leak a task-space component into this term (float, corpus pairs against KDL:
      // task-part error 8.1e-3 relative after one pass, 2.6e-4 after two, as without the term).
      for (int pass = 0; pass < 2; ++pass) {
        const detail::Vec6<Scalar> Ju = s.J * u;
        u.noalias() -= inv.inverse() * Ju;
      }
      res.qddot += u;
    }
  }
  res.diagnostics.min_singular_value = inv.min_singular_value();
  res.diagnostics.damping = inv.damping();
  res.diagnostics.residual_norm = detail::safe_norm(s.J * res.qddot - b1);
  if (!detail::all_finite(res.qddot)) {
    res.qddot.setZero();
    res.status = Status::singular;
    return res;
  }
  if (options.check_limits)
    detail::flag_acceleration_limits(pair.slave(), q_slave, qdot_slave, res.qddot, options.limit_horizon, res.limits);
  res.status = st;
  return res;
}

}  // namespace coopkin
