// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file constants.hpp
/// Per-scalar tolerances and defaults in one place (no bare 1e-9 in the algorithms). Specialise
/// coopkin::Constants for another scalar type to use coopkin with it.

#include <limits>

namespace coopkin {

template <typename Scalar>
struct Constants;  // defined below for double and float; other scalars (autodiff) use double's values

/// \cond COOPKIN_SPECIALISATIONS (documented once, on the generic template below)
template <>
struct Constants<double> {
  static constexpr double epsilon() noexcept { return std::numeric_limits<double>::epsilon(); }
  /// IK convergence: position error [m] and rotation error [rad] below which a pose counts as reached.
  static constexpr double ik_position_tolerance() noexcept { return 1e-12; }
  static constexpr double ik_rotation_tolerance() noexcept { return 1e-12; }
  /// Tolerance for "is this a rotation matrix" checks on input poses (||R^T R - I||_max).
  static constexpr double orthonormal_tolerance() noexcept { return 1e-6; }
  /// Below this distance a unit vector is treated as equal to a coordinate axis (fast joint path).
  static constexpr double axis_snap() noexcept { return 1e-15; }
  /// Smallest angle treated as non-zero in the SO(3) log/exp series switch.
  static constexpr double small_angle() noexcept { return 1e-8; }
  /// Closed-form IK: |sin| of a wrist/elbow angle, or a shoulder-axis distance [m], below which the pose counts as
  /// singular (one joint pair no longer determined).
  static constexpr double analytic_singular() noexcept { return 1e-9; }
};

template <>
struct Constants<float> {
  static constexpr float epsilon() noexcept { return std::numeric_limits<float>::epsilon(); }
  static constexpr float ik_position_tolerance() noexcept { return 1e-5f; }
  static constexpr float ik_rotation_tolerance() noexcept { return 1e-5f; }
  static constexpr float orthonormal_tolerance() noexcept { return 1e-4f; }
  static constexpr float axis_snap() noexcept { return 1e-7f; }
  static constexpr float small_angle() noexcept { return 1e-4f; }
  static constexpr float analytic_singular() noexcept { return 1e-5f; }
};
/// \endcond

/// Per-scalar tolerances. Specialised for double (values below in parentheses) and float [in brackets]; any other
/// scalar type (e.g. Eigen::AutoDiffScalar, ceres::Jet) gets double's values, converted.
template <typename Scalar>
struct Constants {
  /// Machine epsilon of the scalar.
  static Scalar epsilon() noexcept { return Scalar(Constants<double>::epsilon()); }
  /// IK convergence on the position error [m] (1e-12) [1e-5].
  static Scalar ik_position_tolerance() noexcept { return Scalar(Constants<double>::ik_position_tolerance()); }
  /// IK convergence on the rotation error [rad] (1e-12) [1e-5].
  static Scalar ik_rotation_tolerance() noexcept { return Scalar(Constants<double>::ik_rotation_tolerance()); }
  /// "Is this a rotation" check on input poses, on ||R^T R - I||_max and |det R - 1| (1e-6) [1e-4].
  static Scalar orthonormal_tolerance() noexcept { return Scalar(Constants<double>::orthonormal_tolerance()); }
  /// A unit axis this close to a coordinate axis takes the coordinate fast path (1e-15) [1e-7].
  static Scalar axis_snap() noexcept { return Scalar(Constants<double>::axis_snap()); }
  /// Series switch of the SO(3) log/exp [rad] (1e-8) [1e-4].
  static Scalar small_angle() noexcept { return Scalar(Constants<double>::small_angle()); }
  /// Closed-form IK singularity threshold on |sin| or a distance [m] (1e-9) [1e-5].
  static Scalar analytic_singular() noexcept { return Scalar(Constants<double>::analytic_singular()); }
};

}  // namespace coopkin
