// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file dual_task.hpp
/// The symmetric formulation (cooperative task space; Chiacchio, Chiaverini & Siciliano 1996): both arms move,
/// commanded by the motion of an absolute frame A and of the relative pose of the two tools. Derivation, the
/// exact omega_a and why the alignment C exists: docs/math.md, "The symmetric formulation".
///
/// Frames: O2 (the master base) is the reference frame, as in cooperation.hpp; "master" and "slave" only name the
/// pair's chains (arm 2 with base O2, arm 1 with base O1). T2, T1 are the tool frames.
/// - Relative pose: T1 in T2 (the grasp of cooperation.hpp). Its twist is [r_dot; omega_rel] in T2 coordinates:
///   r_dot = d/dt of r = R2^T (p1 - p2), omega_rel = R2^T (omega1 - omega2), the angular velocity of
///   T2_R_T1 = R2^T R1 in T2 (for a Grasp: [r_dot; theta_dot a], relative_motion()).
/// - Absolute frame A, in O2: p_a = (p1 + p2) / 2 and R_a = R2 (R2^T R1 C)^(1/2), the rotation midway between T2
///   and T1' = T1 C along the shortest arc; C = T1_R_T1' is the constant `alignment` (set it to the transpose of the
///   nominal T2_R_T1). Twist [p_a dot; omega_a] in O2, omega_a = (omega1 + omega2) / 2 + (omega1 - omega2) x sigma / 2
///   with sigma = tan(phi / 4) k the modified Rodrigues parameters of R1 C R2^T (angle phi, axis k, in O2).
/// Joint vectors of the pair are [master; slave] (size nm + ns).

#include <cmath>

#include "chain.hpp"
#include "cooperation.hpp"
#include "detail/chain_pass.hpp"
#include "detail/dls.hpp"
#include "detail/limits.hpp"
#include "detail/priority.hpp"
#include "detail/saturation.hpp"
#include "detail/so3.hpp"
#include "grasp.hpp"
#include "pair.hpp"
#include "redundancy.hpp"
#include "state.hpp"
#include "status.hpp"
#include "time_scaling.hpp"
#include "types.hpp"

namespace coopkin {

/// Joints of a pair in the symmetric formulation: nm + ns, or Eigen::Dynamic when either chain is run-time sized.
template <int NM, int NS>
constexpr int dual_size = (NM == Eigen::Dynamic || NS == Eigen::Dynamic) ? Eigen::Dynamic : NM + NS;

/// 12 x (nm + ns) Jacobian of the cooperative task space: rows [absolute linear; absolute angular (O2); relative
/// linear; relative angular (T2)], columns [master joints, slave joints].
template <typename Scalar, int NM, int NS>
using DualTaskJacobian = Eigen::Matrix<Scalar, 12, dual_size<NM, NS>>;

/// A frame's pose with its twist and (classical) acceleration, [linear; angular], in the coordinates its owner
/// names (DualTaskMotion: O2 for the absolute frame, T2 for the relative pose).
template <typename Scalar>
struct FrameMotion {
  Pose<Scalar> pose{Pose<Scalar>::Identity()};            ///< the frame's pose [m]
  Vector6<Scalar> twist{Vector6<Scalar>::Zero()};         ///< [linear velocity m/s; angular velocity rad/s]
  Vector6<Scalar> acceleration{Vector6<Scalar>::Zero()};  ///< d/dt of twist [m/s^2; rad/s^2]
  /// Every entry finite.
  bool finite() const noexcept {
    return detail::all_finite(pose.matrix()) && detail::all_finite(twist) && detail::all_finite(acceleration);
  }
};

/// The motion of both tools in the cooperative task space (see the file comment for the frames).
template <typename Scalar>
struct DualTaskMotion {
  /// The absolute frame A in O2: pose O2_T_A, twist [p_a dot; omega_a] and acceleration, O2 coordinates.
  FrameMotion<Scalar> absolute{};
  /// The relative pose T2_T_T1, twist [r_dot; omega_rel] and acceleration [r_ddot; d/dt omega_rel], T2 coordinates
  /// (derivatives as seen from T2, as a Grasp's).
  FrameMotion<Scalar> relative{};
  /// Both finite and both rotations orthonormal (to orthonormal_tolerance).
  bool valid() const noexcept {
    return absolute.finite() && relative.finite() && detail::is_rotation(absolute.pose.linear()) &&
           detail::is_rotation(relative.pose.linear());
  }
};

/// Weights of the damped compromise near a singularity. Task weights multiply the rows of each 3-row block (a
/// heavier block is kept more exactly); the two arm weights scale each arm's joint rates in the norm that damping
/// penalises, sum (w q_dot)^2 (a heavier arm moves less where the solve must give way). Only the ratios count, and
/// away from singularities (status ok) the weights change nothing; uneven weights lower sigma_min of the weighted
/// matrix, so the solve may start to damp (and say so) earlier. Why: docs/math.md, "The symmetric formulation".
template <typename Scalar>
struct DualTaskWeights {
  Scalar absolute_linear{1};   ///< [s/m]: on the absolute velocity rows
  Scalar absolute_angular{1};  ///< [s/rad]: on the absolute angular velocity rows
  Scalar relative_linear{1};   ///< [s/m]: on the relative velocity rows
  Scalar relative_angular{1};  ///< [s/rad]: on the relative angular velocity rows
  Scalar master{1};            ///< on the master's joint rates (the damped compromise)
  Scalar slave{1};             ///< on the slave's joint rates (the damped compromise)
  /// Every weight finite and in [1e-6, 1e6] (the solves answer Status::invalid_input otherwise).
  bool valid() const noexcept {
    using std::isfinite;
    const Scalar w[6] = {absolute_linear, absolute_angular, relative_linear, relative_angular, master, slave};
    for (const Scalar x : w)
      if (!(isfinite(x) && x >= Scalar(1e-6) && x <= Scalar(1e6))) return false;
    return true;
  }
};

/// Which rows the symmetric solve gives way on first where it cannot meet all 12 (DualTaskOptions::priority).
enum class DualTaskPriority : unsigned char {
  /// One damped solve of the 12 rows: near a singularity the absolute and relative rows give way together, traded by
  /// DualTaskWeights.
  weighted,
  /// The relative rows (the grasp: what keeps the held part from being crushed or dropped) strictly above the
  /// absolute ones: the relative task is met exactly whenever it can be, the absolute motion gives way first
  /// (DualTaskRatesResult::relative_status). Where the weighted solve is ok, the answer is its answer. The status,
  /// sigma_min and damping are those of the two 6-row blocks (J_r, and the absolute rows in J_r's null space, Jh):
  /// ok means both are met exactly, which can hold where the weighted solve already damps (sigma_min of the 12 rows
  /// can be lower by up to 1 + ||J_a|| / sigma_min(J_r)); the rates are then at most ||b_r|| / sigma_r +
  /// (||b_a|| + ||J_a|| ||b_r|| / sigma_r) / sigma_h, and the limit flags say which break a limit. docs/math.md.
  relative_first,
};

/// Options of dual_task_rates: those of the master/slave solves (CooperationOptions: damping, the feedback gains on
/// the absolute and relative pose and twist residuals, limit checks, the null-space objective applied to both arms'
/// joints), the weights and the alignment C of the absolute frame.
template <typename Scalar>
struct DualTaskOptions : CooperationOptions<Scalar> {
  DualTaskWeights<Scalar> weights{};  ///< task and joint weights
  /// C = T1_R_T1': the slave tool frame turned so that it faces as T2 does (see the file comment); a rotation.
  Matrix3<Scalar> alignment{Matrix3<Scalar>::Identity()};
  /// Which rows give way first near a singularity (docs/math.md, "The symmetric formulation", task priority).
  DualTaskPriority priority{DualTaskPriority::weighted};
  /// The CooperationOptions part, the weights, the alignment and the priority valid. hold_limits (both arms' joints
  /// held in their boxes, as the master/slave solves hold the slave's: dual_task_rates) is for the weighted
  /// priority: with relative_first it answers Status::invalid_input (limits held under two priority levels are not
  /// implemented), rather than ignore either option.
  bool valid() const noexcept {
    return CooperationOptions<Scalar>::valid() && weights.valid() && detail::is_rotation(alignment) &&
           (priority == DualTaskPriority::weighted ||
            (priority == DualTaskPriority::relative_first && !this->hold_limits));
  }
};

/// One arm's part of a DualTaskRatesResult.
template <typename Scalar, int N>
struct ArmRates {
  JointVector<Scalar, N> qdot;   ///< joint velocities [rad/s or m/s]
  JointVector<Scalar, N> qddot;  ///< joint accelerations [rad/s^2 or m/s^2]
  JointFlags<N> limits{};        ///< limits qdot or qddot break (as SlaveRatesResult::limits; never clamped)
};

/// Result of dual_task_rates: both arms' rates from one factorisation of the 12-row task Jacobian.
template <typename Scalar, int NM, int NS>
struct DualTaskRatesResult {
  Status status{Status::ok};      ///< numerical outcome, see dual_task_rates
  ArmRates<Scalar, NM> master{};  ///< master joint rates
  ArmRates<Scalar, NS> slave{};   ///< slave joint rates
  /// sigma_min (a certified lower bound on the fast paths, Diagnostics) and damping of the weighted task Jacobian;
  /// residual_norm = ||J qdot - (b + k_p e)|| (unweighted) of the velocity solve: b the commanded twists, e the
  /// pose error, k_p = options.pose_gain (docs/math.md, "The symmetric formulation", the solve);
  /// acceleration_residual_norm = ||J qddot - (bdot - Jdot qdot + k_s e + k_d (b - J qdot))|| of the acceleration
  /// solve (k_s, k_d = options.accel_stiffness, accel_damping; qdot the state's rates); the closure. With
  /// options.hold_limits, task_scale s and acceleration_task_scale s_a: the parts of the command delivered (the
  /// residuals are then against s b and s_a s bdot, the damping's feed-forward s k_d b).
  Diagnostics<Scalar> diagnostics{};
  /// Angle phi of the aligned relative rotation R2^T R1 C [rad], in [0, pi] (0 when the inputs were refused before
  /// it was formed). Beyond max_aligned_angle() the solve refuses (invalid_input): re-seat the alignment.
  Scalar aligned_angle{0};
  /// The status of the relative rows alone: ok when J_r qdot meets the relative command to rounding. With
  /// DualTaskPriority::relative_first, ok here beside a damped `status` means the absolute motion gave way and the
  /// relative motion did not; with weighted, the status of the whole solve.
  Status relative_status{Status::ok};
  /// ||J_a qdot - (b_a + k_p e_a)|| and ||J_r qdot - (b_r + k_p e_r)|| [m/s, rad/s]: residual_norm's absolute rows
  /// (0-5) and relative rows (6-11, O2 axes).
  Scalar absolute_residual_norm{0};
  Scalar relative_residual_norm{0};  ///< see absolute_residual_norm
  /// The arms hold the commanded grasp: the relative pose of the given configuration is within
  /// options.closure_tolerance of command.relative.pose (by diagnostics.closure_position and closure_rotation);
  /// false also when the inputs were refused before the tool poses were formed.
  bool closed{false};
  /// Both arms' rates may be commanded as they are: usable(status), no limit flag on either arm, the grasp held
  /// (`closed`) and the whole command delivered (diagnostics.task_scale = acceleration_task_scale = 1; below 1 only
  /// with options.hold_limits).
  bool ok() const noexcept {
    return usable(status) && master.limits.none() && slave.limits.none() && closed &&
           diagnostics.task_scale == Scalar(1) && diagnostics.acceleration_task_scale == Scalar(1);
  }
};

/// The 0.2 name of DualTaskRatesResult.
template <typename Scalar, int NM, int NS>
using DualTaskRates [[deprecated("renamed DualTaskRatesResult in 0.3")]] = DualTaskRatesResult<Scalar, NM, NS>;

/// Largest aligned relative angle the symmetric solves accept: 2 acos(0.05), about 174.3 degrees. The midway
/// rotation R_a is not defined at pi and turns by pi across it (two shortest arcs): a grasp that turns the tools by
/// more than this relative to the alignment C must re-seat C (which moves the absolute frame), or the absolute frame,
/// its feedback and its twist would jump. docs/math.md, "The symmetric formulation" (the absolute frame).
/// \return the angle between T2 and T1 C [rad]
/// \pre Scalar has acos (float, double)
template <typename Scalar>
inline Scalar max_aligned_angle() noexcept {
  using std::acos;
  return Scalar(2) * acos(Scalar(0.05));
}

/// Result of dual_task_time_scaling: the per-arm scalings (TimeScalingResult's fields, for that arm's joints) and their
/// combination: the pair's largest scale is the smaller arm's, its sdot interval the intersection.
template <typename Scalar, int NM, int NS>
struct DualTaskScalingResult {
  Status status{Status::ok};             ///< numerical outcome, see dual_task_time_scaling
  TimeScalingResult<Scalar, NM> master;  ///< the master's V, A and bounds (its status is the pair's)
  TimeScalingResult<Scalar, NS> slave;   ///< the slave's
  Scalar max_scale{0};                   ///< min of the arms' max_scale [dimensionless]; 0 without a usable solve
  bool limited_by_master{false};         ///< the master's limit sets max_scale < 1 (else the slave's, or none)
  Scalar scale{0};                       ///< the scale s the fields below are for [dimensionless]
  Scalar sdot_min{0};                    ///< max of the arms' sdot_min [1/s] (+-infinity and 0 as TimeScalingResult)
  Scalar sdot_max{0};                    ///< min of the arms' sdot_max [1/s]
  bool feasible{false};                  ///< [sdot_min, sdot_max] non-empty (both arms feasible, the intersection too)
  bool speed_feasible{false};            ///< both arms' speeds within their limits at scale s
  /// Scale s may be run as is: usable(status), feasible and speed_feasible.
  bool ok() const noexcept { return usable(status) && feasible && speed_feasible; }
};

/// The 0.2 name of DualTaskScalingResult.
template <typename Scalar, int NM, int NS>
using DualTaskScaling [[deprecated("renamed DualTaskScalingResult in 0.3")]] = DualTaskScalingResult<Scalar, NM, NS>;

namespace detail {

/// [R a; R b] for a 6-vector [a; b] (O1 -> O2 with R = O2_R_O1).
template <typename Scalar>
Vector6<Scalar> to_o2(const Matrix3<Scalar>& R, const Vector6<Scalar>& v) noexcept {
  Vector6<Scalar> out;
  out.template head<3>().noalias() = R * v.template head<3>();
  out.template tail<3>().noalias() = R * v.template tail<3>();
  return out;
}

/// Both tools in O2 and the absolute frame's geometry, from one pass of each chain (Flags as chain_pass).
template <typename Scalar, int NM, int NS>
struct DualGeometry {
  PassOut<Scalar, NM> m;  ///< master pass (O2)
  PassOut<Scalar, NS> s;  ///< slave pass (O1)
  Matrix3<Scalar> R1;     ///< slave tool rotation in O2
  Vector3<Scalar> p1;     ///< slave tool origin in O2
  Vector3<Scalar> sigma;  ///< MRPs of the aligned relative rotation R1 C R2^T (O2 axes)
  Scalar cos_half{1};     ///< cos(phi / 2) >= 0 of that rotation (0 at phi = pi, where A is not defined)
  Scalar sin_half{0};     ///< sin(phi / 2) >= 0 of that rotation
  Matrix3<Scalar> Ra;     ///< absolute rotation R2 (R2^T R1 C)^(1/2)
  Vector3<Scalar> pa;     ///< absolute origin (p1 + p2) / 2
};

template <unsigned Flags, typename Scalar, int NM, int NS, typename DQM, typename DVM, typename DAM, typename DQS,
          typename DVS, typename DAS>
void dual_geometry(const CooperativePair<Scalar, NM, NS>& pair, const Eigen::MatrixBase<DQM>& qm,
                   const Eigen::MatrixBase<DVM>& qdm, const Eigen::MatrixBase<DAM>& qddm,
                   const Eigen::MatrixBase<DQS>& qs, const Eigen::MatrixBase<DVS>& qds,
                   const Eigen::MatrixBase<DAS>& qdds, const Matrix3<Scalar>& C,
                   DualGeometry<Scalar, NM, NS>& g) noexcept {
  chain_pass<Flags>(pair.master(), qm, qdm, qddm, g.m);
  chain_pass<Flags>(pair.slave(), qs, qds, qdds, g.s);
  const auto& Rb = pair.slave_base_rotation();
  g.R1.noalias() = Rb * g.s.R;
  g.p1.noalias() = Rb * g.s.p;
  g.p1 += pair.slave_base_translation();
  g.pa = Scalar(0.5) * (g.p1 + g.m.p);
  // Aligned relative rotation in T2 (R2^T R1 C) as a unit quaternion with w >= 0 (phi <= pi). C is projected onto
  // SO(3) as every accepted rotation is (is_rotation tolerates 1e-6): the quaternion of a matrix that is not a
  // rotation does not turn with its frames, and J would not be the derivative of the reported pose.
  const Matrix3<Scalar> Rrel = g.m.R.transpose() * g.R1 * orthonormalized<Scalar>(C);
  Eigen::Quaternion<Scalar> q(Rrel);
  q.normalize();
  if (q.w() < Scalar(0)) q.coeffs() = -q.coeffs();
  g.cos_half = q.w();
  g.sin_half = q.vec().norm();
  const Vector3<Scalar> sigma_t2 = q.vec() / (Scalar(1) + q.w());  // MRPs tan(phi/4) k, in T2
  g.sigma.noalias() = g.m.R * sigma_t2;
  // Half rotation: the quaternion (1 + w, v) normalised.
  Eigen::Quaternion<Scalar> h(Scalar(1) + q.w(), q.x(), q.y(), q.z());
  h.normalize();
  g.Ra.noalias() = g.m.R * h.toRotationMatrix();
}

/// d/dt of the MRP vector sigma (O2 axes) for tool angular velocities w1, w2 (O2): with Q' = R1 C R2^T the aligned
/// relative rotation and w_Q = w1 - Q' w2 its angular velocity (O2),
/// sigma_dot = ((1 - |sigma|^2) I - 2 [sigma]x + 2 sigma sigma^T) w_Q / 4.
template <typename Scalar, int NM, int NS>
Vector3<Scalar> sigma_rate(const DualGeometry<Scalar, NM, NS>& g, const Vector3<Scalar>& w1,
                           const Vector3<Scalar>& w2) noexcept {
  // Q' w2 with Q' formed from its MRPs s (O2 axes): Q' = I + (8 [s]x^2 + 4 (1 - |s|^2) [s]x) / (1 + |s|^2)^2.
  const Vector3<Scalar>& s = g.sigma;
  const Scalar s2 = s.squaredNorm();
  const Vector3<Scalar> sxw = s.cross(w2), sxsxw = s.cross(sxw);
  const Scalar d = (Scalar(1) + s2) * (Scalar(1) + s2);
  const Vector3<Scalar> Qw2 = w2 + (Scalar(8) * sxsxw + Scalar(4) * (Scalar(1) - s2) * sxw) / d;
  const Vector3<Scalar> wq = w1 - Qw2;
  return Scalar(0.25) * ((Scalar(1) - s2) * wq - Scalar(2) * s.cross(wq) + Scalar(2) * s * s.dot(wq));
}

/// The 12 x n task Jacobian in O2 (relative rows in O2 axes, not T2): [J_a; J_r], and with want_dot its time
/// derivative along the passes' rates (the passes must hold kJdot).
template <typename Scalar, int NM, int NS>
void dual_jacobian_o2(const CooperativePair<Scalar, NM, NS>& pair, const DualGeometry<Scalar, NM, NS>& g,
                      DualTaskJacobian<Scalar, NM, NS>& J, DualTaskJacobian<Scalar, NM, NS>* Jd) noexcept {
  const Eigen::Index nm = pair.master().size(), ns = pair.slave().size();
  const auto& Rb = pair.slave_base_rotation();
  const Matrix3<Scalar> I = Matrix3<Scalar>::Identity();
  const Matrix3<Scalar> S = skew<Scalar>(g.sigma);
  const Matrix3<Scalar> P = skew<Scalar>(Vector3<Scalar>(g.p1 - g.m.p));
  const Matrix3<Scalar> Ap = Scalar(0.5) * (I + S), Am = Scalar(0.5) * (I - S);
  J.resize(12, nm + ns);
  auto master_cols = [&](DualTaskJacobian<Scalar, NM, NS>& out, const JacobianMatrix<Scalar, NM>& Jm) {
    auto c = out.leftCols(nm);
    c.template middleRows<3>(0) = Scalar(0.5) * Jm.template topRows<3>();
    c.template middleRows<3>(3).noalias() = Ap * Jm.template bottomRows<3>();
    c.template middleRows<3>(6) = -Jm.template topRows<3>();
    c.template middleRows<3>(6).noalias() += P * Jm.template bottomRows<3>();
    c.template middleRows<3>(9) = -Jm.template bottomRows<3>();
  };
  auto slave_cols = [&](DualTaskJacobian<Scalar, NM, NS>& out, const JacobianMatrix<Scalar, NS>& Js) {
    auto c = out.rightCols(ns);
    c.template middleRows<3>(6).noalias() = Rb * Js.template topRows<3>();
    c.template middleRows<3>(9).noalias() = Rb * Js.template bottomRows<3>();
    c.template middleRows<3>(0) = Scalar(0.5) * c.template middleRows<3>(6);
    c.template middleRows<3>(3).noalias() = Am * c.template middleRows<3>(9);
  };
  master_cols(J, g.m.J);
  slave_cols(J, g.s.J);
  if (Jd == nullptr) return;
  // d/dt: the blocks' rates plus the rates of S (sigma_dot) and P (p1dot - p2dot), with the passes' twists.
  Jd->resize(12, nm + ns);
  master_cols(*Jd, g.m.Jd);
  slave_cols(*Jd, g.s.Jd);
  const Vector3<Scalar> w1 = Rb * g.s.twist.template tail<3>(), w2 = g.m.twist.template tail<3>();
  const Vector3<Scalar> v12 = Rb * g.s.twist.template head<3>() - g.m.twist.template head<3>();
  const Vector3<Scalar> sdot = sigma_rate<Scalar>(g, w1, w2);
  const Matrix3<Scalar> Sd = Scalar(0.5) * skew<Scalar>(sdot);
  Jd->leftCols(nm).template middleRows<3>(3).noalias() += Sd * g.m.J.template bottomRows<3>();
  Jd->rightCols(ns).template middleRows<3>(3).noalias() -= Sd * J.rightCols(ns).template middleRows<3>(9);
  Jd->leftCols(nm).template middleRows<3>(6).noalias() += skew<Scalar>(v12) * g.m.J.template bottomRows<3>();
}

}  // namespace detail

namespace detail {

/// The absolute and relative twists of both tools' motion (O2 axes for both): [p_a dot; omega_a; v_r; omega_r] with
/// v_r = v1 - v2 - omega2 x (p1 - p2), omega_r = omega1 - omega2, from the tool twists t2 (O2) and t1 (O2).
template <typename Scalar>
Eigen::Matrix<Scalar, 12, 1> dual_twist_o2(const Vector6<Scalar>& t2, const Vector6<Scalar>& t1,
                                           const Vector3<Scalar>& p12, const Vector3<Scalar>& sigma) noexcept {
  Eigen::Matrix<Scalar, 12, 1> x;
  const Vector3<Scalar> w2 = t2.template tail<3>(), w1 = t1.template tail<3>(), wr = w1 - w2;
  x.template segment<3>(0) = Scalar(0.5) * (t1.template head<3>() + t2.template head<3>());
  x.template segment<3>(3) = Scalar(0.5) * (w1 + w2) + Scalar(0.5) * wr.cross(sigma);
  x.template segment<3>(6) = t1.template head<3>() - t2.template head<3>() - w2.cross(p12);
  x.template segment<3>(9) = wr;
  return x;
}

/// The relative rows 6-11 of x turned by R2: into O2 (to_o2, R2 times them) or into T2 (R2^T times them).
template <typename Scalar>
void rotate_relative_rows(const Matrix3<Scalar>& R2, Eigen::Matrix<Scalar, 12, 1>& x, bool to_o2) noexcept {
  for (int k = 6; k < 12; k += 3) {
    const Vector3<Scalar> v = x.template segment<3>(k);
    if (to_o2)
      x.template segment<3>(k).noalias() = R2 * v;
    else
      x.template segment<3>(k).noalias() = R2.transpose() * v;
  }
}

}  // namespace detail

/// The relative motion a Grasp describes (cooperation.hpp's grasp: T1 in T2), as the relative part of a
/// DualTaskMotion: pose = grasp.pose(), twist = [r_dot; theta_dot a], acceleration = [r_ddot; theta_ddot a], a the
/// unit spin axis. An evaluation. Eq 7 and its rates (the relative motion of eqs 8-13).
/// \param grasp the slave tool in the master tool frame T2, with its rates
/// \return the relative motion in T2 coordinates [m, m/s, m/s^2; rad/s, rad/s^2]
/// \pre grasp.valid() (not checked)
template <typename Scalar>
FrameMotion<Scalar> relative_motion(const Grasp<Scalar>& grasp) noexcept {
  FrameMotion<Scalar> f;
  f.pose = grasp.pose();
  const Vector3<Scalar> a = grasp.unit_spin_axis();
  f.twist << grasp.r_dot, grasp.theta_dot * a;
  f.acceleration << grasp.r_ddot, grasp.theta_ddot * a;
  return f;
}

/// Forward map of the cooperative task space: the absolute frame's and the relative pose's motion for the two arms'
/// states (the file comment defines the frames): the pose of eqs 5-6 and its rates, in absolute and relative
/// coordinates. An evaluation.
/// Frames: the absolute frame in O2, the relative pose in T2 (DualTaskMotion).
/// \param pair the two chains and the slave base O2_T_O1
/// \param master master state (q, qdot, qddot), pair.master().size() entries each
/// \param slave slave state (q, qdot, qddot), pair.slave().size() entries each
/// \param options only options.alignment is read
/// \return both motions [m, rad and their rates]
/// \pre pair.valid(), finite inputs, options.alignment a rotation, the aligned relative angle below pi (not
///      checked; dual_task_rates checks them)
template <typename Scalar, int NM, int NS>
DualTaskMotion<Scalar> dual_task_motion(const CooperativePair<Scalar, NM, NS>& pair, const ArmState<Scalar, NM>& master,
                                        const ArmState<Scalar, NS>& slave,
                                        const DualTaskOptions<Scalar>& options = {}) noexcept {
  using namespace detail;
  const Matrix3<Scalar>& alignment = options.alignment;
  DualGeometry<Scalar, NM, NS> g;
  dual_geometry<kBias | kAccel>(pair, master.q, master.qdot, master.qddot, slave.q, slave.qdot, slave.qddot, alignment,
                                g);
  const auto& Rb = pair.slave_base_rotation();
  const Vector6<Scalar> t2 = g.m.twist, t1 = to_o2(Rb, g.s.twist);
  const Vector6<Scalar> a2 = g.m.accel + g.m.bias, a1 = to_o2(Rb, Vector6<Scalar>(g.s.accel + g.s.bias));
  const Vector3<Scalar> p12 = g.p1 - g.m.p;
  Eigen::Matrix<Scalar, 12, 1> x = dual_twist_o2<Scalar>(t2, t1, p12, g.sigma);
  // Accelerations (O2): d/dt of each row of dual_twist_o2.
  const Vector3<Scalar> w1 = t1.template tail<3>(), w2 = t2.template tail<3>(), wr = w1 - w2;
  const Vector3<Scalar> al1 = a1.template tail<3>(), al2 = a2.template tail<3>();
  const Vector3<Scalar> v12 = t1.template head<3>() - t2.template head<3>();
  const Vector3<Scalar> sdot = sigma_rate<Scalar>(g, w1, w2);
  Eigen::Matrix<Scalar, 12, 1> xd;
  xd.template segment<3>(0) = Scalar(0.5) * (a1.template head<3>() + a2.template head<3>());
  xd.template segment<3>(3) =
      Scalar(0.5) * (al1 + al2) + Scalar(0.5) * (al1 - al2).cross(g.sigma) + Scalar(0.5) * wr.cross(sdot);
  xd.template segment<3>(6) = a1.template head<3>() - a2.template head<3>() - al2.cross(p12) - w2.cross(v12);
  xd.template segment<3>(9) = al1 - al2;
  DualTaskMotion<Scalar> out;
  out.absolute.pose.linear() = g.Ra;
  out.absolute.pose.translation() = g.pa;
  out.absolute.twist = x.template head<6>();
  out.absolute.acceleration = xd.template head<6>();
  // Relative, T2 coordinates: r = R2^T p12, r_dot = R2^T v_r, r_ddot = R2^T (v_r dot - w2 x v_r); likewise omega.
  const Matrix3<Scalar> R2t = g.m.R.transpose();
  out.relative.pose.linear().noalias() = R2t * g.R1;
  out.relative.pose.translation().noalias() = R2t * p12;
  for (int k = 0; k < 6; k += 3) {
    const Vector3<Scalar> v = x.template segment<3>(6 + k), vd = xd.template segment<3>(6 + k);
    out.relative.twist.template segment<3>(k).noalias() = R2t * v;
    out.relative.acceleration.template segment<3>(k).noalias() = R2t * Vector3<Scalar>(vd - w2.cross(v));
  }
  return out;
}

namespace detail {
template <typename Scalar, int NM, int NS, typename DM, typename DS>
DualTaskJacobian<Scalar, NM, NS> dual_task_jacobian_at(const CooperativePair<Scalar, NM, NS>& pair,
                                                       const Eigen::MatrixBase<DM>& q_master,
                                                       const Eigen::MatrixBase<DS>& q_slave,
                                                       const Matrix3<Scalar>& alignment) noexcept {
  DualGeometry<Scalar, NM, NS> g;
  dual_geometry<kJacobian>(pair, q_master, q_master, q_master, q_slave, q_slave, q_slave, alignment, g);
  DualTaskJacobian<Scalar, NM, NS> J;
  dual_jacobian_o2<Scalar, NM, NS>(pair, g, J, nullptr);
  const Matrix3<Scalar> R2t = g.m.R.transpose();
  for (int k = 6; k < 12; k += 3) {
    const Eigen::Matrix<Scalar, 3, dual_size<NM, NS>> rows = J.template middleRows<3>(k);
    J.template middleRows<3>(k).noalias() = R2t * rows;
  }
  return J;
}
}  // namespace detail

/// The 12 x (nm + ns) Jacobian of the cooperative task space: J [q_master_dot; q_slave_dot] = [absolute twist (O2);
/// relative twist (T2)] of dual_task_motion: the Jacobians of eqs 8-9 in absolute and relative coordinates.
/// Columns: master joints, then slave joints. An evaluation.
/// Frames: rows 0-5 in O2 (absolute frame A), rows 6-11 in T2 (relative pose).
/// \param pair the two chains and the slave base O2_T_O1
/// \param master master joints q, pair.master().size() entries (the rates are not read)
/// \param slave slave joints q, pair.slave().size() entries (the rates are not read)
/// \param options only options.alignment is read
/// \return the 12 x (nm + ns) Jacobian; linear rows m/rad or m/m, angular rows rad/rad or 0 (as jacobian())
/// \pre those of dual_task_motion (not checked)
template <typename Scalar, int NM, int NS>
DualTaskJacobian<Scalar, NM, NS> dual_task_jacobian(const CooperativePair<Scalar, NM, NS>& pair,
                                                    const ArmState<Scalar, NM>& master,
                                                    const ArmState<Scalar, NS>& slave,
                                                    const DualTaskOptions<Scalar>& options = {}) noexcept {
  return detail::dual_task_jacobian_at(pair, master.q, slave.q, options.alignment);
}

/// The 0.2 form of dual_task_motion (the alignment as an argument), kept for one release.
/// \param pair, master, slave the arguments of dual_task_motion
/// \param alignment C = T1_R_T1' (options.alignment of dual_task_motion)
/// \return both motions, absolute in O2 and relative in T2
/// \see dual_task_motion
template <typename Scalar, int NM, int NS, typename DC>
[[deprecated("0.3: dual_task_motion(pair, master, slave, options) with options.alignment = C")]] DualTaskMotion<Scalar>
dual_task_motion(const CooperativePair<Scalar, NM, NS>& pair, const ArmState<Scalar, NM>& master,
                 const ArmState<Scalar, NS>& slave, const Eigen::MatrixBase<DC>& alignment) noexcept {
  DualTaskOptions<Scalar> o{};
  o.alignment = alignment;
  return dual_task_motion(pair, master, slave, o);
}

/// The 0.2 form of dual_task_jacobian (joint vectors, the alignment as an argument), kept for one release.
/// \param pair the two chains and the slave base O2_T_O1
/// \param q_master, q_slave the arms' joints (master.q and slave.q of dual_task_jacobian)
/// \param alignment C = T1_R_T1' (options.alignment of dual_task_jacobian)
/// \return the 12 x (nm + ns) task Jacobian, rows 0-5 in O2 and 6-11 in T2
/// \see dual_task_jacobian
template <typename Scalar, int NM, int NS, typename DM, typename DS>
[[deprecated(
    "0.3: dual_task_jacobian(pair, ArmState(q_master), ArmState(q_slave), options) with options.alignment = "
    "C")]] DualTaskJacobian<Scalar, NM, NS>
dual_task_jacobian(const CooperativePair<Scalar, NM, NS>& pair, const Eigen::MatrixBase<DM>& q_master,
                   const Eigen::MatrixBase<DS>& q_slave,
                   const typename Pose<Scalar>::LinearMatrixType& alignment = Matrix3<Scalar>::Identity()) noexcept {
  return detail::dual_task_jacobian_at(pair, q_master, q_slave, alignment);
}

namespace detail {

/// Every buffer dual_task_solve works in. Built on the stack by dual_task_rates; kept by DualTaskSolver, sized once
/// by reserve(), so that run-time sizes allocate nothing per call.
template <typename Scalar, int NM, int NS>
struct DualScratch {
  static constexpr int N = dual_size<NM, NS>;
  DualGeometry<Scalar, NM, NS> g;
  DualTaskJacobian<Scalar, NM, NS> J, Jd, Jw, Jdw;  ///< the task Jacobian (O2), its rate, both weighted
  DampedInverse<Scalar, N, 12> inv;
  HoldScratch<Scalar, N, 12> hold;  ///< options.hold_limits
  JointVector<Scalar, N> qs;        ///< hold_limits: the state's joints [master; slave]
  PriorityInverse<Scalar, N> prio;  ///< DualTaskPriority::relative_first's inverse
  JointVector<Scalar, N> xs, dcol, y, ydd, z, zd, u, v, Pu, x, xdd;  ///< [master; slave] vectors
  JointVector<Scalar, NM> zm, zdm;                                   ///< the master's null-space objective
  JointVector<Scalar, NS> zs, zds;                                   ///< the slave's
  /// Size every buffer for nm master and ns slave joints (allocates; a no-op for fixed sizes).
  void reserve(Eigen::Index nm, Eigen::Index ns) {
    if constexpr (NM == Eigen::Dynamic) {
      g.m.J.resize(6, nm);
      g.m.Jd.resize(6, nm);
      zm.resize(nm);
      zdm.resize(nm);
    }
    if constexpr (NS == Eigen::Dynamic) {
      g.s.J.resize(6, ns);
      g.s.Jd.resize(6, ns);
      zs.resize(ns);
      zds.resize(ns);
    }
    if constexpr (N == Eigen::Dynamic) {
      for (DualTaskJacobian<Scalar, NM, NS>* A : {&J, &Jd, &Jw, &Jdw}) A->resize(12, nm + ns);
      inv.reserve(nm + ns);
      hold.reserve(nm + ns);
      qs.resize(nm + ns);
      prio.reserve(nm + ns);
      for (JointVector<Scalar, N>* w : {&xs, &dcol, &y, &ydd, &z, &zd, &u, &v, &Pu, &x, &xdd}) w->resize(nm + ns);
    }
  }
};

template <typename Scalar, int NM, int NS>
Status dual_task_solve(const CooperativePair<Scalar, NM, NS>& pair, const ArmState<Scalar, NM>& master,
                       const ArmState<Scalar, NS>& slave, const DualTaskMotion<Scalar>& command,
                       const DualTaskOptions<Scalar>& options, DualTaskRatesResult<Scalar, NM, NS>& res,
                       DualScratch<Scalar, NM, NS>& ws) noexcept;

}  // namespace detail

/// The symmetric solve, one tick: both arms' joint velocities for a commanded absolute and relative motion, and
/// their accelerations at the arms' state (q, qdot), from one factorisation of the weighted 12 x n task Jacobian
/// (both arms >= 6 joints). With J the O2 task Jacobian and b the commanded twists (relative ones turned into O2),
///   qdot = D (W J D)^+ W (b + pose_gain e) [+ null space],
///   qddot = D (W J D)^+ W (bdot - Jdot qdot + accel_stiffness e + accel_damping (b - J qdot)) [+ null space],
/// W the task weights, D = diag(1/master, 1/slave) the joint weights, ^+ the damped inverse of DampingOptions, and
/// e = [absolute pose error; relative pose error] (O2: p_target - p, log(R_target R^T)). With options.priority =
/// relative_first, ^+ is the two-level inverse that meets the relative rows first (detail/priority.hpp; the same
/// answer where the weighted solve is ok, and relative_status says whether the relative rows were met). For n > 12 the
/// minimum-norm solution (in the weighted norm) gains options.null_space's objective, applied to each arm's joints
/// and projected into the null space, and the acceleration is the velocity's time derivative (as slave_rates;
/// docs/math.md, "Redundant slaves"). Master/slave is the special case in which the master's rates are given: the
/// rates of slave_rates with the master's, turned into a command by dual_task_motion, are this solve's answer
/// (uniquely for n = 12; for a 6-joint master and a redundant slave too: docs/math.md, "The symmetric formulation").
/// With options.hold_limits (weighted priority) both arms' joints are held in the boxes of the master/slave solves
/// (Saturation in the Null Space on the n joints and 12 rows: docs/math.md, "Limits held as constraints"), and where
/// no joint set meets the command its demanded part is scaled (diagnostics.task_scale, acceleration_task_scale).
/// No allocation for fixed sizes; run-time sizes allocate their work vectors on every call (DualTaskSolver sizes
/// them once: no allocation per call). Eqs 8-13 in the cooperative task space.
/// Frames: the command as DualTaskMotion (absolute in O2, relative in T2); the solve in O2.
/// \param pair the two chains and the slave base O2_T_O1
/// \param master master state (q, qdot; qddot is not read), pair.master().size() entries each (>= 6)
/// \param slave slave state (q, qdot; qddot is not read), pair.slave().size() entries each (>= 6)
/// \param command commanded absolute and relative motion
/// \param options damping, gains (as CooperationOptions), limit checks, null-space objective, weights, alignment
/// \return each arm's qdot [rad/s or m/s] and qddot [rad/s^2 or m/s^2], of its chain's size, with status ok; damped
///         (usable, near a singularity of the weighted task Jacobian); singular (sigma_min below
///         options.damping.singular_threshold: the rates are finite but dominated by damping, or with max_damping =
///         0 as large as the singular inverse makes them; or a solution that is not finite: rates zero);
///         invalid_input (invalid pair or options, a wrong size, an arm with fewer than 6 joints (the 12-row task
///         would be rank deficient on every tick), a command whose rotations are not orthonormal, an aligned
///         relative angle beyond max_aligned_angle() (`aligned_angle` says how far it is), or finite inputs so large
///         a term overflows: rates zero); non_finite_input (NaN/Inf in an input: rates zero). Independently, each
///         arm's `limits` flags its joints as SlaveRatesResult does (never clamped; with hold_limits held instead,
///         the task scaled below 1 where no joint set meets it).
template <typename Scalar, int NM, int NS>
DualTaskRatesResult<Scalar, NM, NS> dual_task_rates(const CooperativePair<Scalar, NM, NS>& pair,
                                                    const ArmState<Scalar, NM>& master,
                                                    const ArmState<Scalar, NS>& slave,
                                                    const DualTaskMotion<Scalar>& command,
                                                    const DualTaskOptions<Scalar>& options = {}) noexcept {
  DualTaskRatesResult<Scalar, NM, NS> res;
  detail::DualScratch<Scalar, NM, NS> ws;
  res.status = detail::dual_task_solve(pair, master, slave, command, options, res, ws);
  return res;
}

namespace detail {

/// The limits of joint i of the pair's joint vector [master; slave].
template <typename Scalar, int NM, int NS>
const JointLimits<Scalar>& pair_joint_limits(const CooperativePair<Scalar, NM, NS>& pair, Eigen::Index i) noexcept {
  const Eigen::Index nm = pair.master().size();
  return i < nm ? pair.master().joint(static_cast<int>(i)).limits()
                : pair.slave().joint(static_cast<int>(i - nm)).limits();
}

/// A redundant pair's (n > 12) null-space velocity z and its rate zd for each arm (options.null_space), in the
/// weighted coordinates y = D^-1 qdot (z_y = D^-1 z) into ws.z and ws.zd; reads ws.dcol. True when either is not 0.
template <typename Scalar, int NM, int NS>
bool dual_null_velocity(const CooperativePair<Scalar, NM, NS>& pair, const ArmState<Scalar, NM>& master,
                        const ArmState<Scalar, NS>& slave, const DualTaskOptions<Scalar>& options,
                        DualScratch<Scalar, NM, NS>& ws) noexcept {
  const Eigen::Index nm = pair.master().size(), ns = pair.slave().size(), n = nm + ns;
  ws.zm.setZero(nm);
  ws.zdm.setZero(nm);
  ws.zs.setZero(ns);
  ws.zds.setZero(ns);
  add_null_space_objective(pair.master(), options.null_space, master.q, master.qdot, ws.zm, ws.zdm);
  add_null_space_objective(pair.slave(), options.null_space, slave.q, slave.qdot, ws.zs, ws.zds);
  ws.z.resize(n);
  ws.zd.resize(n);
  ws.z << ws.zm, ws.zs;
  ws.zd << ws.zdm, ws.zds;
  ws.z.array() /= ws.dcol.array();
  ws.zd.array() /= ws.dcol.array();
  return !ws.z.isZero(0) || !ws.zd.isZero(0);
}

/// The solve of dual_task_rates in the weighted coordinates y = D^-1 qdot: factorises J_w = W J D with inv
/// (DampedInverse<S, N, 12>, or PriorityInverse for DualTaskPriority::relative_first), then ws.y = J_w^+ b_w and
/// ws.ydd = J_w^+ a_w, and for a redundant pair (n > 12) the null-space objective and the derivative-consistent
/// acceleration term (docs/math.md, "Redundant slaves"). Reads ws.Jw, ws.Jd, ws.dcol and ws.xs; returns inv's status.
template <typename Scalar, int NM, int NS, typename Inverse>
Status dual_weighted_solve(const CooperativePair<Scalar, NM, NS>& pair, const ArmState<Scalar, NM>& master,
                           const ArmState<Scalar, NS>& slave, const DualTaskOptions<Scalar>& options,
                           const Eigen::Matrix<Scalar, 12, 1>& wrow, const Eigen::Matrix<Scalar, 12, 1>& bvw,
                           const Eigen::Matrix<Scalar, 12, 1>& baw, Inverse& inv,
                           DualScratch<Scalar, NM, NS>& ws) noexcept {
  constexpr int N = dual_size<NM, NS>;
  using Vec12 = Eigen::Matrix<Scalar, 12, 1>;
  const Eigen::Index nm = pair.master().size(), ns = pair.slave().size(), n = nm + ns;
  const DualTaskJacobian<Scalar, NM, NS>& Jw = ws.Jw;
  const DualTaskJacobian<Scalar, NM, NS>& Jd = ws.Jd;
  const JointVector<Scalar, N>& dcol = ws.dcol;
  const JointVector<Scalar, N>& xs = ws.xs;
  const Status st = inv.compute(Jw, options.damping);
  JointVector<Scalar, N>& y = ws.y;
  JointVector<Scalar, N>& ydd = ws.ydd;
  y.resize(n);
  ydd.resize(n);
  inv.solve(bvw, y);
  inv.solve(baw, ydd);
  // A redundant pair (n > 12): the objective's z, projected twice (as solve_slave: the rounding of (J J^T)^-1 would
  // otherwise leak into the task).
  if constexpr (N == Eigen::Dynamic || N > 12) {
    if (n > 12) {
      const bool has_null = dual_null_velocity(pair, master, slave, options, ws);
      const JointVector<Scalar, N>& z = ws.z;
      const JointVector<Scalar, N>& zd = ws.zd;
      auto project_out = [&](JointVector<Scalar, N>& u) { project_out_twice(Jw, inv, u, ws.Pu); };
      JointVector<Scalar, N>& u = ws.u;
      if (has_null) {
        u = z;
        project_out(u);
        y += u;
      }
      // qddot = J^+ (bdot - Jdot qdot) + N (Jdot^T J^+T (qdot - z) + zdot), in y coordinates (Jdot_w = W Jdot D).
      JointVector<Scalar, N>& v = ws.v;
      v = xs.cwiseQuotient(dcol);
      if (has_null) v -= z;
      const Vec12 t = inv.solve_transpose(v);
      ws.Pu.noalias() = Jd.transpose().lazyProduct(wrow.cwiseProduct(t));  // (Pu is free until project_out)
      u = dcol.cwiseProduct(ws.Pu);
      if (has_null) u += zd;
      project_out(u);
      ydd += u;
    }
  }
  return st;
}

/// options.hold_limits (the weighted priority): both levels of the weighted solve by Saturation in the Null Space on
/// all n joints of the pair (detail/saturation.hpp hold_levels, in the weighted coordinates y = D^-1 qdot, each
/// joint's boxes divided by its column weight d_i): velocity J_w y = s W b + W k_p e, acceleration
/// J_w y = s_a (s W bdot) + rest, with the null-space objective and the consistent term of a redundant pair. b, bd:
/// the commanded twists and their rate (O2); rest_v, rest_a: the rest of the velocity and acceleration right sides
/// (the feedback k_p e; k_s e - Jdot qdot - k_d J qdot, the damping's feed-forward k_d b added scaled). Writes ws.y,
/// ws.ydd and res.diagnostics' task scales, sigma_min and damping (of J_w with every joint free); returns the worst
/// factorisation status, and finite = false when a solution is not finite. Reads ws.Jw, ws.Jd, ws.dcol and ws.xs.
template <typename Scalar, int NM, int NS>
Status dual_held_solve(const CooperativePair<Scalar, NM, NS>& pair, const ArmState<Scalar, NM>& master,
                       const ArmState<Scalar, NS>& slave, const DualTaskOptions<Scalar>& options,
                       const Eigen::Matrix<Scalar, 12, 1>& wrow, const Eigen::Matrix<Scalar, 12, 1>& b,
                       const Eigen::Matrix<Scalar, 12, 1>& bd, const Eigen::Matrix<Scalar, 12, 1>& rest_v,
                       const Eigen::Matrix<Scalar, 12, 1>& rest_a, DualTaskRatesResult<Scalar, NM, NS>& res,
                       DualScratch<Scalar, NM, NS>& ws, bool& finite) noexcept {
  constexpr int N = dual_size<NM, NS>;
  using Vec12 = Eigen::Matrix<Scalar, 12, 1>;
  const Eigen::Index nm = pair.master().size(), ns = pair.slave().size(), n = nm + ns;
  Status st = ws.inv.compute(ws.Jw, options.damping);
  res.diagnostics.min_singular_value = ws.inv.min_singular_value();
  res.diagnostics.damping = ws.inv.damping();
  ws.Jdw.noalias() = wrow.asDiagonal() * ws.Jd * ws.dcol.asDiagonal();
  ws.qs.resize(n);
  ws.qs << master.q, slave.q;
  bool has_null = false;
  if constexpr (N == Eigen::Dynamic || N > 12) {
    if (n > 12) has_null = dual_null_velocity(pair, master, slave, options, ws);
  }
  const Vec12 tw = wrow.cwiseProduct(b), aw = wrow.cwiseProduct(bd);
  const Vec12 rvw = wrow.cwiseProduct(rest_v), raw = wrow.cwiseProduct(rest_a);
  const HeldTask<Scalar, N, 12> task{ws.Jw, ws.Jdw, tw, rvw, aw, raw};
  auto limits_of = [&](Eigen::Index i) -> const JointLimits<Scalar>& { return pair_joint_limits(pair, i); };
  auto project_out = [&](JointVector<Scalar, N>& u) { project_out_twice(ws.Jw, ws.inv, u, ws.Pu); };
  ws.y.resize(n);
  ws.ydd.resize(n);
  Scalar residual_w = 0, acceleration_residual_w = 0;  // in weighted rows; the caller forms the unweighted ones
  finite = hold_levels<true, true>(
      limits_of, ws.qs, ws.xs, &ws.dcol, options.limit_horizon, options.damping, options.accel_damping, task, ws.inv,
      st, has_null, ws.z, ws.zd, project_out, ws.hold,
      HeldRates<Scalar, N>{ws.y, ws.ydd, res.diagnostics.task_scale, res.diagnostics.acceleration_task_scale,
                           residual_w, acceleration_residual_w});
  return st;
}

/// x = d y for the held solve, each rate within rounding beyond its box's side (velocity_box, and |qddot| <= a: the
/// boxes hold_levels held in y, divided by d_i) put on it, so that the flags' own tests pass on a held rate.
template <typename Scalar, int NM, int NS>
void dual_held_rates(const CooperativePair<Scalar, NM, NS>& pair, const DualTaskOptions<Scalar>& options,
                     DualScratch<Scalar, NM, NS>& ws) noexcept {
  using std::abs;
  for (Eigen::Index i = 0; i < ws.x.size(); ++i) {
    const JointLimits<Scalar>& l = pair_joint_limits(pair, i);
    auto snap = [](Scalar& x, Scalar lo, Scalar hi) {
      const Scalar tol = Scalar(64) * Constants<Scalar>::epsilon() * std::max(Scalar(1), abs(x));
      if (x > hi && x <= hi + tol) x = hi;
      if (x < lo && x >= lo - tol) x = lo;
    };
    const RateBox<Scalar> v = velocity_box(l, ws.qs(i), options.limit_horizon);
    snap(ws.x(i), v.lo, v.hi);
    snap(ws.xdd(i), -l.acceleration, l.acceleration);
  }
}

/// The body of dual_task_rates, in the buffers of ws; writes res (its vectors have the arms' sizes on return).
template <typename Scalar, int NM, int NS>
Status dual_task_solve(const CooperativePair<Scalar, NM, NS>& pair, const ArmState<Scalar, NM>& master,
                       const ArmState<Scalar, NS>& slave, const DualTaskMotion<Scalar>& command,
                       const DualTaskOptions<Scalar>& options, DualTaskRatesResult<Scalar, NM, NS>& res,
                       DualScratch<Scalar, NM, NS>& ws) noexcept {
  constexpr int N = dual_size<NM, NS>;
  using Vec12 = Eigen::Matrix<Scalar, 12, 1>;
  const Eigen::Index nm = pair.master().size(), ns = pair.slave().size(), n = nm + ns;
  res.diagnostics = Diagnostics<Scalar>{};
  res.diagnostics.acceleration_residual_norm = Scalar(0);
  res.aligned_angle = Scalar(0);
  res.relative_status = Status::ok;  // a refusal below sets it to the status it returns
  res.absolute_residual_norm = res.relative_residual_norm = Scalar(0);
  res.closed = false;
  res.master.qdot.setZero(nm);
  res.master.qddot.setZero(nm);
  res.master.limits.reset(static_cast<int>(nm));
  res.slave.qdot.setZero(ns);
  res.slave.qddot.setZero(ns);
  res.slave.limits.reset(static_cast<int>(ns));
  if (!pair.valid() || !options.valid() || nm < 6 || ns < 6 || master.q.size() != nm || master.qdot.size() != nm ||
      slave.q.size() != ns || slave.qdot.size() != ns)
    return res.relative_status = Status::invalid_input;
  if (!all_finite_each(master.q, master.qdot, slave.q, slave.qdot) || !command.absolute.finite() ||
      !command.relative.finite())
    return res.relative_status = Status::non_finite_input;
  if (!command.valid()) return res.relative_status = Status::invalid_input;

  DualGeometry<Scalar, NM, NS>& g = ws.g;
  dual_geometry<kJdot>(pair, master.q, master.qdot, master.qdot, slave.q, slave.qdot, slave.qdot, options.alignment, g);
  {
    using std::atan2;  // well conditioned at every angle (acos of cos(phi/2) loses half the digits near 0)
    res.aligned_angle = Scalar(2) * atan2(g.sin_half, g.cos_half);
  }
  if (!(g.cos_half >= Scalar(0.05))) return res.relative_status = Status::invalid_input;  // max_aligned_angle()
  DualTaskJacobian<Scalar, NM, NS>& J = ws.J;
  DualTaskJacobian<Scalar, NM, NS>& Jd = ws.Jd;
  dual_jacobian_o2<Scalar, NM, NS>(pair, g, J, &Jd);
  JointVector<Scalar, N>& xs = ws.xs;  // the state's rates [master; slave]
  xs.resize(n);
  xs << master.qdot, slave.qdot;

  // Commanded twist b and its rate bdot, O2 (the relative rows turned from T2: d/dt (R2 u) = w2 x R2 u + R2 u_dot).
  const Matrix3<Scalar>& R2 = g.m.R;
  const Vector3<Scalar> w2 = g.m.twist.template tail<3>();
  Vec12 b, bd;
  b << command.absolute.twist, command.relative.twist;
  bd << command.absolute.acceleration, command.relative.acceleration;
  rotate_relative_rows<Scalar>(R2, b, true);
  rotate_relative_rows<Scalar>(R2, bd, true);
  for (int k = 6; k < 12; k += 3) bd.template segment<3>(k) += w2.cross(Vector3<Scalar>(b.template segment<3>(k)));
  Vec12 e = Vec12::Zero();
  {
    // The closure: the slave tool against the pose the commanded relative pose (the grasp) puts it at, in O2.
    const Pose<Scalar>& G = command.relative.pose;
    const Matrix3<Scalar> R_target = R2 * G.linear();
    const Vector3<Scalar> p_target = g.m.p + R2 * G.translation();
    res.diagnostics.closure_position = safe_norm(p_target - g.p1);
    res.diagnostics.closure_rotation = rotation_angle_between<Scalar>(g.R1, R_target);
    res.closed = options.closure_tolerance.holds(res.diagnostics.closure_position, res.diagnostics.closure_rotation);
    if (options.pose_gain != Scalar(0) || options.accel_stiffness != Scalar(0)) {
      const Pose<Scalar>& A = command.absolute.pose;
      e.template head<6>() = pose_difference<Scalar>(g.Ra, g.pa, A.linear(), A.translation());
      e.template tail<6>() = pose_difference<Scalar>(g.R1, g.p1, R_target, p_target);
    }
  }
  const Vec12 bv = b + options.pose_gain * e;
  Vec12 ba = bd - Jd.lazyProduct(xs) + options.accel_stiffness * e;
  if (options.accel_damping != Scalar(0)) ba += options.accel_damping * (b - J.lazyProduct(xs));
  // The parts of bv and ba beside the command, for hold_limits (which scales the command alone).
  Vec12 rest_v = Vec12::Zero(), rest_a = Vec12::Zero();
  if (options.hold_limits) {
    rest_v = options.pose_gain * e;
    rest_a = options.accel_stiffness * e - Jd.lazyProduct(xs);
    if (options.accel_damping != Scalar(0)) rest_a.noalias() -= options.accel_damping * J.lazyProduct(xs);
  }

  // Weights: J_w = W J D, b_w = W b; y = J_w^+ b_w (+ null space), x = D y.
  const DualTaskWeights<Scalar>& wt = options.weights;
  Vec12 wrow;
  wrow << Vector3<Scalar>::Constant(wt.absolute_linear), Vector3<Scalar>::Constant(wt.absolute_angular),
      Vector3<Scalar>::Constant(wt.relative_linear), Vector3<Scalar>::Constant(wt.relative_angular);
  JointVector<Scalar, N>& dcol = ws.dcol;
  dcol.resize(n);
  // Only the ratios count (DualTaskWeights): the largest task weight and the smallest arm weight become 1.
  wrow /= wrow.maxCoeff();
  const Scalar w_min = wt.master < wt.slave ? wt.master : wt.slave;
  dcol << JointVector<Scalar, NM>::Constant(nm, w_min / wt.master),
      JointVector<Scalar, NS>::Constant(ns, w_min / wt.slave);
  DualTaskJacobian<Scalar, NM, NS>& Jw = ws.Jw;
  Jw.noalias() = wrow.asDiagonal() * J * dcol.asDiagonal();
  const Vec12 bvw = wrow.cwiseProduct(bv), baw = wrow.cwiseProduct(ba);
  if (!all_finite(bvw) || !all_finite(baw) || !all_finite(Jw) || !all_finite(Jd))
    return res.relative_status = Status::invalid_input;

  // The factorisation of J_w (DualTaskOptions::priority) and its solves.
  Status st;
  bool finite = true;
  if (options.hold_limits) {
    st = dual_held_solve(pair, master, slave, options, wrow, b, bd, rest_v, rest_a, res, ws, finite);
    res.relative_status = st;
  } else if (options.priority == DualTaskPriority::relative_first) {
    st = dual_weighted_solve(pair, master, slave, options, wrow, bvw, baw, ws.prio, ws);
    res.relative_status = ws.prio.relative_status();
    res.diagnostics.min_singular_value = ws.prio.min_singular_value();
    res.diagnostics.damping = ws.prio.damping();
  } else {
    st = dual_weighted_solve(pair, master, slave, options, wrow, bvw, baw, ws.inv, ws);
    res.relative_status = st;
    res.diagnostics.min_singular_value = ws.inv.min_singular_value();
    res.diagnostics.damping = ws.inv.damping();
  }
  JointVector<Scalar, N>& x = ws.x;
  JointVector<Scalar, N>& xdd = ws.xdd;
  x = dcol.cwiseProduct(ws.y);
  xdd = dcol.cwiseProduct(ws.ydd);
  if (options.hold_limits) dual_held_rates(pair, options, ws);
  // The residuals against what was solved for: with hold_limits the commanded parts scaled by the task scales s_v
  // and s_a (the velocity's s_v b, the acceleration's s_a s_v bdot and the damping's feed-forward s_v k_d b).
  const Scalar sv = res.diagnostics.task_scale, sa = res.diagnostics.acceleration_task_scale;
  Vec12 tv = bv, ta = ba;
  if (options.hold_limits) {  // from the parts: a tiny scale would cancel in bv - (1 - s) b
    tv = sv * b + rest_v;
    ta = (sa * sv) * bd + rest_a + (sv * options.accel_damping) * b;
  }
  const Vec12 r = J.lazyProduct(x) - tv;
  res.diagnostics.residual_norm = safe_norm(r);
  res.absolute_residual_norm = safe_norm(Vector6<Scalar>(r.template head<6>()));
  res.relative_residual_norm = safe_norm(Vector6<Scalar>(r.template tail<6>()));
  res.diagnostics.acceleration_residual_norm = safe_norm(J.lazyProduct(xdd) - ta);
  if (!finite || !all_finite(x) || !all_finite(xdd)) return res.relative_status = Status::singular;
  res.master.qdot = x.head(nm);
  res.slave.qdot = x.tail(ns);
  res.master.qddot = xdd.head(nm);
  res.slave.qddot = xdd.tail(ns);
  if (options.check_limits) {
    const Scalar h = options.limit_horizon;
    // Holding limits, speed and position are held (and flagged) on qdot, so qddot's look-ahead is 0 (as slave_rates).
    const Scalar ha = options.hold_limits ? Scalar(0) : h;
    flag_velocity_limits(pair.master(), master.q, res.master.qdot, h, res.master.limits);
    flag_acceleration_limits(pair.master(), master.q, master.qdot, res.master.qddot, ha, res.master.limits);
    flag_velocity_limits(pair.slave(), slave.q, res.slave.qdot, h, res.slave.limits);
    flag_acceleration_limits(pair.slave(), slave.q, slave.qdot, res.slave.qddot, ha, res.slave.limits);
  }
  return st;
}

}  // namespace detail

namespace detail {

/// The body of dual_task_time_scaling, on joint vectors.
template <typename Scalar, int NM, int NS, typename DM, typename DS>
DualTaskScalingResult<Scalar, NM, NS> dual_task_time_scaling_at(const CooperativePair<Scalar, NM, NS>& pair,
                                                                const Eigen::MatrixBase<DM>& q_master,
                                                                const Eigen::MatrixBase<DS>& q_slave,
                                                                const DualTaskMotion<Scalar>& command_nominal,
                                                                Scalar scale,
                                                                const DualTaskOptions<Scalar>& options) noexcept {
  using std::isfinite;
  const Eigen::Index nm = pair.master().size(), ns = pair.slave().size();
  DualTaskScalingResult<Scalar, NM, NS> r;
  r.master.qdot_nominal.setZero(nm);
  r.master.qddot_nominal.setZero(nm);
  r.slave.qdot_nominal.setZero(ns);
  r.slave.qddot_nominal.setZero(ns);
  r.scale = isfinite(scale) ? scale : Scalar(0);
  r.master.scale = r.slave.scale = r.scale;
  auto fail = [&](Status st) {
    r.status = r.master.status = r.slave.status = st;
    return r;
  };
  if (!(isfinite(scale) && scale >= Scalar(0)) || !options.valid() || q_master.size() != nm || q_slave.size() != ns)
    return fail(Status::invalid_input);
  DualTaskOptions<Scalar> o{};
  o.damping = options.damping;
  o.weights = options.weights;
  o.alignment = options.alignment;
  o.check_limits = false;
  const ArmState<Scalar, NM> m0(q_master, JointVector<Scalar, NM>::Zero(nm));
  const ArmState<Scalar, NS> s0(q_slave, JointVector<Scalar, NS>::Zero(ns));
  const DualTaskRatesResult<Scalar, NM, NS> v = dual_task_rates(pair, m0, s0, command_nominal, o);
  r.master.qdot_nominal = v.master.qdot;
  r.slave.qdot_nominal = v.slave.qdot;
  r.master.diagnostics = r.slave.diagnostics = v.diagnostics;
  if (!usable(v.status)) return fail(v.status);
  const ArmState<Scalar, NM> m1(q_master, v.master.qdot);
  const ArmState<Scalar, NS> s1(q_slave, v.slave.qdot);
  const DualTaskRatesResult<Scalar, NM, NS> a = dual_task_rates(pair, m1, s1, command_nominal, o);
  r.master.qddot_nominal = a.master.qddot;
  r.slave.qddot_nominal = a.slave.qddot;
  const Status st = worst(v.status, a.status);
  if (!usable(st)) return fail(st);
  r.status = r.master.status = r.slave.status = st;
  scale_bounds<Scalar, NM>(pair.master(), r.scale, r.master);
  scale_bounds<Scalar, NS>(pair.slave(), r.scale, r.slave);
  r.max_scale = r.master.max_scale < r.slave.max_scale ? r.master.max_scale : r.slave.max_scale;
  r.limited_by_master = r.master.max_scale < Scalar(1) && r.master.max_scale <= r.slave.max_scale;
  r.speed_feasible = r.master.speed_feasible && r.slave.speed_feasible;
  const Scalar lo = r.master.sdot_min > r.slave.sdot_min ? r.master.sdot_min : r.slave.sdot_min;
  const Scalar hi = r.master.sdot_max < r.slave.sdot_max ? r.master.sdot_max : r.slave.sdot_max;
  r.feasible = r.master.feasible && r.slave.feasible && lo <= hi;
  r.sdot_min = r.feasible ? lo : Scalar(0);
  r.sdot_max = r.feasible ? hi : Scalar(0);
  return r;
}

}  // namespace detail

/// Limit-aware time scaling of a symmetric plan at one instant (as slave_time_scaling, for both arms): with the
/// command's twists and accelerations taken with respect to plan time tau (tau_dot = s, tau_ddot = sdot), both arms'
/// rates are q_dot = s V and q_ddot = s^2 A + sdot V, V = dual_task_rates' velocity of the nominal plan and A its
/// acceleration at the state q_dot = V (the task twist is linear in the rates, its rate quadratic in the rates plus
/// linear in the accelerations, and the weighted damped solve linear in its right side). Each arm's limits give its
/// bounds (TimeScalingResult's rules); the pair's are the tighter ones. Feedback, the null-space objective and limit
/// flags are not part of the scaling: the solves use options' damping, weights and alignment only. Eqs 8-13 in the
/// cooperative task space under tau_dot = s (docs/math.md, "Limit-aware time scaling").
/// \param pair the two chains and the slave base O2_T_O1
/// \param master master state: q, pair.master().size() entries (its rates are not read: the scaling forms the
///        nominal ones)
/// \param slave slave state: q, pair.slave().size() entries (likewise)
/// \param command_nominal the plan's absolute (O2) and relative (T2) motion, rates per plan second
/// \param scale current scale s = dtau/dt [dimensionless], finite and >= 0
/// \param options those of dual_task_rates (only damping, weights and alignment are used; valid() as a whole)
/// \return per arm V [rad/s or m/s] and A [rad/s^2 or m/s^2] per plan second, of its chain's size, and the pair's
///         bounds (sdot [1/s]), with the worse status of the two solves (dual_task_rates' statuses); invalid_input
///         also for a scale that is negative or not finite. With a status that is not usable there is no scale
///         (max_scale = 0, interval empty).
template <typename Scalar, int NM, int NS>
DualTaskScalingResult<Scalar, NM, NS> dual_task_time_scaling(
    const CooperativePair<Scalar, NM, NS>& pair, const ArmState<Scalar, NM>& master, const ArmState<Scalar, NS>& slave,
    const DualTaskMotion<Scalar>& command_nominal, Scalar scale, const DualTaskOptions<Scalar>& options = {}) noexcept {
  return detail::dual_task_time_scaling_at(pair, master.q, slave.q, command_nominal, scale, options);
}

/// The 0.2 form of dual_task_time_scaling (joint vectors), kept for one release.
/// \param pair, command_nominal, scale, options the arguments of dual_task_time_scaling
/// \param q_master, q_slave the arms' joints (master.q and slave.q of dual_task_time_scaling)
/// \return dual_task_time_scaling's result and statuses
/// \see dual_task_time_scaling
template <typename Scalar, int NM, int NS, typename DM, typename DS>
[[deprecated(
    "0.3: dual_task_time_scaling(pair, ArmState(q_master), ArmState(q_slave), command_nominal, scale, "
    "options)")]] DualTaskScalingResult<Scalar, NM, NS>
dual_task_time_scaling(const CooperativePair<Scalar, NM, NS>& pair, const Eigen::MatrixBase<DM>& q_master,
                       const Eigen::MatrixBase<DS>& q_slave, const DualTaskMotion<Scalar>& command_nominal,
                       Scalar scale, const DualTaskOptions<Scalar>& options = {}) noexcept {
  return detail::dual_task_time_scaling_at(pair, q_master, q_slave, command_nominal, scale, options);
}

}  // namespace coopkin

// Precompiled instances (coopkin::instances, detail/instances.hpp): declared here, defined in the library.
#if defined(COOPKIN_EXTERN_INSTANCES) && !defined(COOPKIN_DEFINE_INSTANCES)
#include "detail/instances.hpp"
namespace coopkin {
COOPKIN_INSTANCES_FOR_PAIRS(COOPKIN_INSTANCES_DUAL_TASK, extern, double)
COOPKIN_INSTANCES_FOR_PAIRS(COOPKIN_INSTANCES_DUAL_TASK, extern, float)
}  // namespace coopkin
#endif
