// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file pose_error.hpp
/// Pose errors for resolved-rate control (the paper's dX of eq 15) and their change of frame. The angular part is a
/// rotation vector, not Euler differences: docs/math.md, "Pose errors: rotation vectors, not Euler differences".

#include "detail/so3.hpp"
#include "chain.hpp"

namespace coopkin {

/// [p_desired - p_current; log(R_desired R_current^T)] (6-vector: m, rad). Both poses and the result are expressed
/// in the same frame F (e.g. the chain base frame for rmrc_step). Eq 14, the paper's dX (as a rotation vector
/// instead of Euler differences: erratum 9 of docs/math.md).
/// \param current the pose now, in F
/// \param desired the pose wanted, in F
/// \return the 6-vector in F [m (rows 0-2); rad (rows 3-5)]
/// \pre finite poses with rotation matrices (not checked)
template <typename Scalar>
Vector6<Scalar> pose_error(const Pose<Scalar>& current, const Pose<Scalar>& desired) noexcept {
  Vector6<Scalar> e;
  e.template head<3>() = desired.translation() - current.translation();
  e.template tail<3>() = detail::log_so3(desired.linear() * current.linear().transpose());
  return e;
}

/// Re-express a pose error (or any [linear; angular] free vector pair) given in frame A in frame B:
/// [B_R_A e_p; B_R_A e_phi]. E.g. the paper measures the master tool relative to the slave tool frame T1 and must
/// express it in the master base O2 before eq 15: e_O2 = express_error(O2_R_T1, e_T1) (eqs 14-15).
/// \param R_B_A B_R_A, the rotation from A to B coordinates
/// \param error_in_A the 6-vector error in A
/// \return the same error in B (units unchanged)
/// \pre R_B_A a rotation (not checked)
template <typename Scalar>
Vector6<Scalar> express_error(const Matrix3<Scalar>& R_B_A, const Vector6<Scalar>& error_in_A) noexcept {
  Vector6<Scalar> e;
  e.template head<3>() = R_B_A * error_in_A.template head<3>();
  e.template tail<3>() = R_B_A * error_in_A.template tail<3>();
  return e;
}

/// Euler rate matrix of URDF roll-pitch-yaw (R = Rz(yaw) Ry(pitch) Rx(roll), fixed axes):
/// omega = E(pitch, yaw) * (roll_dot, pitch_dot, yaw_dot), omega in the frame the angles are measured in.
/// Singular at pitch = +-pi/2 (gimbal lock). Maps the paper's (alpha, beta, gamma) error of eq 14 to a rotation
/// vector.
/// \param pitch, yaw the angles the rates are taken at [rad], finite
/// \return E, 3 x 3, dimensionless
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
/// Accurate to second order in the error size; meaningless near gimbal lock. Eq 14's Euler-angle error converted
/// for eq 15. Frames: as euler_rpy_rate_matrix (the frame the angles are measured in).
/// \param rpy the angles (roll, pitch, yaw) the error is measured at [rad]
/// \param d_rpy the error (d_roll, d_pitch, d_yaw) [rad]
/// \return the rotation vector [rad]
/// \pre a small error, away from gimbal lock
/// \see euler_rpy_rate_matrix
template <typename Scalar>
Vector3<Scalar> euler_rpy_error_to_rotation_vector(const Vector3<Scalar>& rpy, const Vector3<Scalar>& d_rpy) noexcept {
  return euler_rpy_rate_matrix(rpy.y(), rpy.z()) * d_rpy;
}

}  // namespace coopkin
