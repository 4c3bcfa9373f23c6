// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file grasp.hpp
/// The grasp: the pose of the slave tool T1 in the master tool T2 and its first two time derivatives. The general
/// grasp is a constant rotation offset, a spin theta(t) about a unit axis fixed in T2, and a translation r(t);
/// its defaults are the paper's special case (eq 7: T1's z axis opposite T2's, spun about Z_T2).

#include <cmath>

#include "detail/so3.hpp"
#include "types.hpp"

namespace coopkin {

/// Eq 7: rotation of T1 relative to T2, R(theta) = [[-c, -s, 0], [-s, c, 0], [0, 0, -1]] = Rz(theta + pi) Rx(pi).
/// \param theta the spin [rad], finite (else NaN entries)
/// \return T2_R_T1, the slave tool's axes in master tool coordinates
template <typename Scalar>
Matrix3<Scalar> relative_rotation(Scalar theta) noexcept {
  using std::cos;
  using std::sin;
  const Scalar c = cos(theta), s = sin(theta);
  Matrix3<Scalar> R;
  R << -c, -s, Scalar(0), -s, c, Scalar(0), Scalar(0), Scalar(0), Scalar(-1);
  return R;
}

/// Rotation by angle theta about the unit axis a (Rodrigues): I + sin(theta) [a]x + (1 - cos(theta)) [a]x^2. Eq 7's
/// spin, about any axis.
/// \param a the unit axis
/// \param theta the angle [rad], finite
/// \return the 3 x 3 rotation, in a's frame (it maps that frame's vectors to their rotated images)
/// \pre |a| = 1 (not checked; Grasp::valid() checks spin_axis)
template <typename Scalar>
Matrix3<Scalar> axis_angle_rotation(const Vector3<Scalar>& a, Scalar theta) noexcept {
  using std::cos;
  using std::sin;
  const Matrix3<Scalar> K = detail::skew<Scalar>(a);
  const Scalar s = sin(theta), v = Scalar(1) - cos(theta);
  Matrix3<Scalar> R = Matrix3<Scalar>::Identity() + s * K;
  R.noalias() += v * (K * K);
  return R;
}

/// Relative configuration of the slave tool T1 in the master tool T2 and its first two time derivatives:
///   T2_R_T1(theta) = Rot(spin_axis, theta) * rotation_offset,   T2_p_T1 = r,
/// so T1 spins by theta about spin_axis (a unit vector fixed in T2, through T1's origin) and its origin follows r.
/// r [m], r_dot [m/s], r_ddot [m/s^2] in T2 coordinates (derivatives taken in T2, i.e. as seen by the master tool);
/// theta [rad] with theta_dot [rad/s], theta_ddot [rad/s^2]. The defaults (rotation_offset = diag(-1, 1, -1),
/// spin_axis = Z_T2) are eq 7: T2_R_T1 = relative_rotation(theta). closing_grasp (pair.hpp's companion in
/// cooperation.hpp) builds the grasp that closes the chain at given configurations.
template <typename Scalar>
struct Grasp {
  Vector3<Scalar> r{Vector3<Scalar>::Zero()};       ///< T1 origin in T2 coordinates [m]
  Vector3<Scalar> r_dot{Vector3<Scalar>::Zero()};   ///< d/dt of r in T2 [m/s]
  Vector3<Scalar> r_ddot{Vector3<Scalar>::Zero()};  ///< d2/dt2 of r in T2 [m/s^2]
  Scalar theta{0};                                  ///< spin of T1 about spin_axis (Z_T2 in eq 7) [rad]
  Scalar theta_dot{0};                              ///< [rad/s]
  Scalar theta_ddot{0};                             ///< [rad/s^2]
  /// T2_R_T1 at theta = 0 (any rotation; default diag(-1, 1, -1): eq 7's R(0), T1's z opposite T2's).
  Matrix3<Scalar> rotation_offset{Vector3<Scalar>(Scalar(-1), Scalar(1), Scalar(-1)).asDiagonal()};
  /// Unit spin axis in T2 coordinates (default Z_T2, eq 7). theta_dot * spin_axis is T1's angular velocity in T2.
  Vector3<Scalar> spin_axis{Vector3<Scalar>::UnitZ()};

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
    g.rotation_offset = rotation_offset.template cast<NewScalar>();
    g.spin_axis = spin_axis.template cast<NewScalar>();
    return g;
  }

  /// True when every field is finite.
  bool finite() const noexcept {
    const Vector3<Scalar> t(theta, theta_dot, theta_ddot);
    return detail::all_finite(r) && detail::all_finite(r_dot) && detail::all_finite(r_ddot) && detail::all_finite(t) &&
           detail::all_finite(rotation_offset) && detail::all_finite(spin_axis);
  }
  /// True when the grasp is finite, rotation_offset is a rotation and spin_axis a unit vector (to the scalar's
  /// orthonormality tolerance). The solves answer Status::invalid_input (non_finite_input for NaN/Inf) otherwise.
  bool valid() const noexcept {
    using std::abs;
    return finite() && detail::is_rotation(rotation_offset) &&
           abs(spin_axis.squaredNorm() - Scalar(1)) <= Constants<Scalar>::orthonormal_tolerance();
  }
  /// True when the rotation part is eq 7's (the defaults, exactly).
  bool is_eq7() const noexcept {
    return spin_axis == Vector3<Scalar>::UnitZ() &&
           rotation_offset == Matrix3<Scalar>(Vector3<Scalar>(Scalar(-1), Scalar(1), Scalar(-1)).asDiagonal());
  }
  /// spin_axis normalised (valid() accepts it unit to orthonormal_tolerance; Z_T2 is returned exactly).
  Vector3<Scalar> unit_spin_axis() const noexcept {
    using std::sqrt;
    const Scalar n2 = spin_axis.squaredNorm();
    return n2 == Scalar(1) ? spin_axis : Vector3<Scalar>(spin_axis / sqrt(n2));
  }
  /// T2_R_T1 at the current theta: Rot(spin_axis, theta) * rotation_offset (relative_rotation(theta) for eq 7).
  Matrix3<Scalar> rotation() const noexcept {
    if (is_eq7()) return relative_rotation(theta);
    // valid() accepts an axis unit and an offset orthonormal to orthonormal_tolerance: use them exactly so.
    Matrix3<Scalar> R;
    R.noalias() = axis_angle_rotation(unit_spin_axis(), theta) * detail::orthonormalized<Scalar>(rotation_offset);
    return R;
  }
  /// The grasp pose T2_T_T1 = [rotation(), r] as an isometry.
  Pose<Scalar> pose() const noexcept {
    Pose<Scalar> T = Pose<Scalar>::Identity();
    T.linear() = rotation();
    T.translation() = r;
    return T;
  }
};
using Graspd = Grasp<double>;  ///< Grasp in double
using Graspf = Grasp<float>;   ///< Grasp in float

/// The grasp that relates two measured (or computed) tool poses: r = T2's coordinates of T1's origin,
/// rotation_offset = T2_R_T1, theta = 0 and all rates zero, spinning about spin_axis: the grasp that satisfies
/// eqs 5-7 at these poses.
/// \param ref_T_T2 the master tool in a reference frame [m]
/// \param ref_T_T1 the slave tool in the same frame [m]
/// \param spin_axis unit spin axis in T2 coordinates
/// \return the grasp, in T2
/// \pre orthonormal rotations and a unit spin_axis (not checked: the result's valid() tells)
template <typename Scalar>
Grasp<Scalar> grasp_from_tool_poses(
    const Pose<Scalar>& ref_T_T2, const Pose<Scalar>& ref_T_T1,
    const typename Pose<Scalar>::VectorType& spin_axis = Vector3<Scalar>::UnitZ()) noexcept {
  Grasp<Scalar> g;
  const Matrix3<Scalar> R2t = ref_T_T2.linear().transpose();
  g.r.noalias() = R2t * (ref_T_T1.translation() - ref_T_T2.translation());
  g.rotation_offset.noalias() = R2t * ref_T_T1.linear();
  g.spin_axis = spin_axis;
  return g;
}

}  // namespace coopkin
