// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file grasp.hpp
/// The grasp: the pose of the slave tool T1 in the master tool T2 (eq 7's rotation, a translation r) and its first
/// two time derivatives, as the paper's master/slave formulation uses it.

#include <cmath>

#include "detail/so3.hpp"
#include "types.hpp"

namespace coopkin {

/// Relative configuration of the slave tool T1 in the master tool T2 and its first two time derivatives.
/// r [m], r_dot [m/s], r_ddot [m/s^2] in T2 coordinates (derivatives taken in T2, i.e. as seen by the master tool);
/// theta [rad] spin about Z_T2 with theta_dot [rad/s], theta_ddot [rad/s^2].
template <typename Scalar>
struct Grasp {
  Vector3<Scalar> r{Vector3<Scalar>::Zero()};       ///< T1 origin in T2 coordinates [m]
  Vector3<Scalar> r_dot{Vector3<Scalar>::Zero()};   ///< d/dt of r in T2 [m/s]
  Vector3<Scalar> r_ddot{Vector3<Scalar>::Zero()};  ///< d2/dt2 of r in T2 [m/s^2]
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
    const Vector3<Scalar> t(theta, theta_dot, theta_ddot);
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
Matrix3<Scalar> relative_rotation(Scalar theta) noexcept {
  using std::cos;
  using std::sin;
  const Scalar c = cos(theta), s = sin(theta);
  Matrix3<Scalar> R;
  R << -c, -s, Scalar(0), -s, c, Scalar(0), Scalar(0), Scalar(0), Scalar(-1);
  return R;
}

}  // namespace coopkin
