// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file pose_error.hpp
/// Pose errors for resolved-rate control (the paper's dX of eq 15) and their change of frame.
///
/// Why not raw Euler-angle differences: the geometric Jacobian maps joint rates to the angular velocity omega, and
/// the error a small joint step dq removes is J dq = (dp; dphi) with dphi a rotation vector (omega dt). Differences of
/// Euler angles (d alpha, d beta, d gamma) are coordinates of a different chart: omega = E(angles) * (angle rates),
/// with E the Euler rate matrix, which is not the identity (and is singular at gimbal lock). Feeding raw Euler
/// differences to J^-1 therefore rotates about the wrong axes and can diverge near beta = +-90 deg. coopkin's error
/// is the rotation vector of R_desired R_current^T; euler_rpy_error_to_rotation_vector maps an Euler-angle error
/// through E for users whose sensor reports angles.

#include "detail/so3.hpp"
#include "chain.hpp"

namespace coopkin {

/// [p_desired - p_current; log(R_desired R_current^T)] (6-vector: m, rad). Both poses and the result are expressed
/// in the same frame F (e.g. the chain base frame for rmrc_step).
/// - Frames: current, desired and the result in one frame F.
/// - Units: m (rows 0-2), rad (rows 3-5).
/// - Sizes: 6-vector.
/// - Pre: finite poses with rotation matrices (an evaluation).
/// - Status: none (an evaluation).
/// - Eq: 14 (the paper's dX, as a rotation vector instead of Euler differences: erratum in docs/math.md).
template <typename Scalar>
Vector6<Scalar> pose_error(const Pose<Scalar>& current, const Pose<Scalar>& desired) noexcept {
  Vector6<Scalar> e;
  e.template head<3>() = desired.translation() - current.translation();
  e.template tail<3>() = detail::log_so3(desired.linear() * current.linear().transpose());
  return e;
}

/// Re-express a pose error (or any [linear; angular] free vector pair) given in frame A in frame B:
/// [B_R_A e_p; B_R_A e_phi]. E.g. the paper measures the master tool relative to the slave tool frame T1 and must
/// express it in the master base O2 before eq 15: e_O2 = express_error(O2_R_T1, e_T1).
/// - Frames: e given in frame A, returned in frame B; R_B_A = B_R_A.
/// - Sizes: 3 x 3 rotation, 6-vectors.
/// - Pre: R_B_A a rotation (an evaluation).
/// - Status: none (an evaluation).
/// - Eq: 14-15 (error measured in T1, expressed in O2 before eq 15).
template <typename Scalar>
Vector6<Scalar> express_error(const Matrix3<Scalar>& R_B_A, const Vector6<Scalar>& error_in_A) noexcept {
  Vector6<Scalar> e;
  e.template head<3>() = R_B_A * error_in_A.template head<3>();
  e.template tail<3>() = R_B_A * error_in_A.template tail<3>();
  return e;
}

/// Euler rate matrix of URDF roll-pitch-yaw (R = Rz(yaw) Ry(pitch) Rx(roll), fixed axes):
/// omega = E(pitch, yaw) * (roll_dot, pitch_dot, yaw_dot), omega in the frame the angles are measured in.
/// Singular at pitch = +-pi/2 (gimbal lock).
/// - Frames: omega in the frame the angles are measured in (fixed axes).
/// - Units: rad; E is dimensionless.
/// - Sizes: 3 x 3.
/// - Pre: finite angles; singular at pitch = +-pi/2.
/// - Status: none (an evaluation).
/// - Eq: none (maps the paper's (alpha, beta, gamma) error of eq 14 to a rotation vector).
template <typename Scalar>
Matrix3<Scalar> euler_rpy_rate_matrix(Scalar pitch, Scalar yaw) noexcept {
  using std::cos;
  using std::sin;
  const Scalar cb = cos(pitch), sb = sin(pitch), cg = cos(yaw), sg = sin(yaw);
  Matrix3<Scalar> E;
  E << cb * cg, -sg, Scalar(0), cb * sg, cg, Scalar(0), -sb, Scalar(0), Scalar(1);
  return E;
}

/// First-order conversion of a small roll-pitch-yaw error (d_roll, d_pitch, d_yaw) measured at angles
/// (roll, pitch, yaw) into a rotation vector usable as the angular part of pose_error: E(pitch, yaw) * d_angles.
/// Accurate to second order in the error size; meaningless near gimbal lock.
/// - Contract: as euler_rpy_rate_matrix (frames).
/// - Units: rad.
/// - Sizes: 3-vectors.
/// - Pre: small errors away from gimbal lock.
/// - Status: none (an evaluation).
/// - Eq: 14 (Euler-angle error of the paper converted for eq 15).
template <typename Scalar>
Vector3<Scalar> euler_rpy_error_to_rotation_vector(const Vector3<Scalar>& rpy, const Vector3<Scalar>& d_rpy) noexcept {
  return euler_rpy_rate_matrix(rpy.y(), rpy.z()) * d_rpy;
}

}  // namespace coopkin
