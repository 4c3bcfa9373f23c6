// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file detail/so3.hpp
/// Small SO(3) helpers: the rotation-vector log map and input checks. Internal.

#include <cmath>
#include <limits>

#include "../config.hpp"
#include "../constants.hpp"
#include "../types.hpp"

namespace coopkin {
namespace detail {

/// [v]x, the cross-product matrix: [v]x u = v x u.
template <typename Scalar>
Matrix3<Scalar> skew(const Vector3<Scalar>& v) noexcept {
  Matrix3<Scalar> S;
  S << Scalar(0), -v.z(), v.y(), v.z(), Scalar(0), -v.x(), -v.y(), v.x(), Scalar(0);
  return S;
}

/// Rotation vector phi (axis * angle, angle in [0, pi]) with exp([phi]x) = R. Robust at 0 and pi: goes through
/// Eigen's Shepperd quaternion conversion.
template <typename Derived>
Vector3<typename Derived::Scalar> log_so3(const Eigen::MatrixBase<Derived>& R) noexcept {
  using Scalar = typename Derived::Scalar;
  using std::atan2;
  const Matrix3<Scalar> Rm = R;
  Eigen::Quaternion<Scalar> q(Rm);
  Scalar w = q.w();
  Vector3<Scalar> v = q.vec();
  if (w < Scalar(0)) {
    w = -w;
    v = -v;
  }
  const Scalar n = v.norm();
  Scalar scale;
  if (n > Constants<Scalar>::small_angle()) {
    scale = Scalar(2) * atan2(n, w) / n;
  } else {
    // angle/n = 2 atan(n/w)/n = (2/w)(1 - n^2/(3 w^2) + ...); w ~ 1 here.
    scale = Scalar(2) / w * (Scalar(1) - n * n / (Scalar(3) * w * w));
  }
  return scale * v;
}

/// True when every coefficient is finite (no NaN, no Inf). Not valid under -ffast-math. One branch-free pass: x * 0
/// is 0 for finite x and NaN for NaN and +-Inf, so the sum is 0 exactly when all are finite (autodiff scalars too).
template <typename Derived>
bool all_finite(const Eigen::DenseBase<Derived>& m) noexcept {
  using Scalar = typename Derived::Scalar;
  if (m.size() == 0) return true;
  return Scalar((m.derived().array() * Scalar(0)).sum()) == Scalar(0);
}

/// Euclidean norm that does not overflow for finite entries: the plain norm, and only when that overflowed the
/// norm rescaled by the largest magnitude. Never NaN; the largest finite value at worst (non-finite entries).
template <typename Derived>
typename Derived::Scalar safe_norm(const Eigen::MatrixBase<Derived>& v) noexcept {
  using Scalar = typename Derived::Scalar;
  using std::isfinite;
  const Scalar n = v.norm();
  if (isfinite(n)) return n;
  if (!all_finite(v)) return std::numeric_limits<Scalar>::max();
  const Scalar m = v.cwiseAbs().maxCoeff();
  const Scalar r = m * (v / m).norm();
  return isfinite(r) ? r : std::numeric_limits<Scalar>::max();
}

/// Unit vector along v, normalised after scaling by the largest magnitude, so that finite vectors of any size
/// (|v| up to the largest finite value, or denormal) neither overflow to a zero vector nor underflow. Returns false
/// (and u = 0) when v is zero or not finite.
template <typename Derived>
bool unit_vector(const Eigen::MatrixBase<Derived>& v,
                 Eigen::Matrix<typename Derived::Scalar, Derived::RowsAtCompileTime, 1>& u) noexcept {
  using Scalar = typename Derived::Scalar;
  u.setZero(v.rows());
  if (!all_finite(v)) return false;
  const Scalar m = v.cwiseAbs().maxCoeff();
  if (!(m > Scalar(0))) return false;
  const Eigen::Matrix<Scalar, Derived::RowsAtCompileTime, 1> s = v / m;  // largest entry +-1: norm in [1, sqrt(n)]
  u = s / s.norm();
  return true;
}

/// True when R is a proper rotation to the scalar's orthonormality tolerance.
template <typename Derived>
bool is_rotation(const Eigen::MatrixBase<Derived>& R) noexcept {
  using Scalar = typename Derived::Scalar;
  using std::abs;
  if (!all_finite(R)) return false;
  const Matrix3<Scalar> E = R.transpose() * R - Matrix3<Scalar>::Identity();
  const Scalar tol = Constants<Scalar>::orthonormal_tolerance();
  return E.cwiseAbs().maxCoeff() <= tol && abs(R.determinant() - Scalar(1)) <= tol;
}

/// A rotation accepted by is_rotation (orthonormal to orthonormal_tolerance, e.g. written with 6 digits) projected
/// onto SO(3), so that products of many such rotations stay rigid. Exactly orthonormal input (to 8 eps) is returned
/// unchanged, bit for bit.
template <typename Scalar>
Matrix3<Scalar> orthonormalized(const Matrix3<Scalar>& R) noexcept {
  const Matrix3<Scalar> E = R.transpose() * R - Matrix3<Scalar>::Identity();
  if (!(E.cwiseAbs().maxCoeff() > Scalar(8) * Constants<Scalar>::epsilon())) return R;
  Eigen::Quaternion<Scalar> q(R);
  q.normalize();
  return q.toRotationMatrix();
}

/// [p_target - p_actual; log(R_target R_actual^T)] in the reference frame.
template <typename Scalar>
Vector6<Scalar> pose_difference(const Matrix3<Scalar>& R_actual, const Vector3<Scalar>& p_actual,
                                const Matrix3<Scalar>& R_target, const Vector3<Scalar>& p_target) noexcept {
  Vector6<Scalar> e;
  e.template head<3>() = p_target - p_actual;
  e.template tail<3>() = log_so3(R_target * R_actual.transpose());
  return e;
}

/// Angle [rad] in [0, pi] of the rotation taking R_a to R_b (of R_b R_a^T): atan2 of its sine and cosine, well
/// conditioned at every angle.
template <typename Scalar>
Scalar rotation_angle_between(const Matrix3<Scalar>& R_a, const Matrix3<Scalar>& R_b) noexcept {
  using std::atan2;
  const Matrix3<Scalar> M = R_b * R_a.transpose();
  const Vector3<Scalar> v(M(2, 1) - M(1, 2), M(0, 2) - M(2, 0), M(1, 0) - M(0, 1));  // 2 sin(phi) k
  return atan2(safe_norm(v), M.trace() - Scalar(1));                                 // atan2(2 sin, 2 cos)
}

}  // namespace detail
}  // namespace coopkin
