// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file alignment.hpp
/// Bolt/nut axis misalignment (eq 19, generalised) and the clearance test (eq 20).

#include <cmath>

#include "chain.hpp"
#include "detail/so3.hpp"
#include "status.hpp"

namespace coopkin {

/// Misalignment of the nut axis against the bolt axis. All lengths in m, angles in rad.
template <typename Scalar>
struct AxisMisalignmentResult {
  /// ok; non_finite_input (a pose held NaN/Inf); invalid_input (a rotation is not orthonormal, the axis is zero or
  /// not finite, or the poses are so far apart that a length overflows). When not ok the lengths and angle are 0
  /// and fits() is false.
  Status status{Status::ok};
  Scalar offset{0};     ///< distance of the nut centre from the bolt axis line (eq 19's delta_x, generalised)
  Scalar angle{0};      ///< angle between the bolt axis and the (reversed) nut axis; 0 when they face exactly
  Scalar axial_gap{0};  ///< nut centre's distance along the bolt axis from the bolt tool point
  /// Eq 20: the parts can engage when the offset is within the clearance (0.6 mm in the paper) and, if given,
  /// the angle within max_angle.
  bool fits(Scalar clearance, Scalar max_angle = pi<Scalar>) const noexcept {
    return status == Status::ok && offset <= clearance && angle <= max_angle;
  }
};

/// The 0.2 name of AxisMisalignmentResult.
template <typename Scalar>
using AxisMisalignment [[deprecated("renamed AxisMisalignmentResult in 0.3")]] = AxisMisalignmentResult<Scalar>;

/// Eqs 19-20 generalised from the printed Y-axis form to any screw axis: bolt axis = line through the master tool
/// origin along its axis `axis_in_tool` (default the tool z axis), nut axis = line through the slave tool origin
/// along its own `axis_in_tool` (which faces the bolt: opposite direction when aligned, as eq 7's R(theta) implies).
/// \param bolt_tool the master tool pose, in a frame common to both (O2) [m]
/// \param nut_tool the slave tool pose, in the same frame [m]
/// \param axis_in_tool the screw axis in each tool frame, any finite non-zero length (normalised without overflow)
/// \return offset and axial_gap [m] and angle [rad], with status ok; non_finite_input (NaN/Inf in a pose);
///         invalid_input (a rotation not orthonormal, a zero axis, or nut - bolt or a length that overflows; then
///         fits() is false)
template <typename Scalar>
AxisMisalignmentResult<Scalar> axis_misalignment(
    const Pose<Scalar>& bolt_tool, const Pose<Scalar>& nut_tool,
    const Vector3<Scalar>& axis_in_tool = Vector3<Scalar>::UnitZ()) noexcept {
  using std::atan2;
  AxisMisalignmentResult<Scalar> m;
  if (!detail::all_finite(bolt_tool.matrix()) || !detail::all_finite(nut_tool.matrix())) {
    m.status = Status::non_finite_input;
    return m;
  }
  // The axis is normalised after scaling by its largest component: (0, 0, 1e200) is +z, not a zero vector.
  Vector3<Scalar> axis;
  if (!detail::is_rotation(bolt_tool.linear()) || !detail::is_rotation(nut_tool.linear()) ||
      !detail::unit_vector(axis_in_tool, axis)) {
    m.status = Status::invalid_input;
    return m;
  }
  const Vector3<Scalar> a = (bolt_tool.linear() * axis).normalized();
  const Vector3<Scalar> b = -(nut_tool.linear() * axis).normalized();
  // d = nut - bolt, scaled by its largest component so that far-apart (finite) poses neither overflow in the
  // projections nor lose the offset; a difference that itself overflows cannot be represented: invalid_input.
  const Vector3<Scalar> d = nut_tool.translation() - bolt_tool.translation();
  if (!detail::all_finite(d)) {
    m.status = Status::invalid_input;
    return m;
  }
  const Scalar s = d.cwiseAbs().maxCoeff();
  Scalar gap = Scalar(0), offset = Scalar(0);
  if (s > Scalar(0)) {
    const Vector3<Scalar> ds = d / s;
    const Scalar gs = ds.dot(a);
    gap = s * gs;
    offset = s * (ds - gs * a).norm();
  }
  const Scalar angle = atan2(a.cross(b).norm(), a.dot(b));
  using std::isfinite;
  if (!isfinite(gap) || !isfinite(offset) || !isfinite(angle)) {  // a length beyond the largest finite value
    m.status = Status::invalid_input;
    return m;
  }
  m.axial_gap = gap;
  m.offset = offset;
  m.angle = angle;
  return m;
}

/// Eq 19 as printed: both axes along the reference Y, delta_x = sqrt((x1 - x2)^2 + (z1 - z2)^2) for the two grasp
/// centres p1 (slave, nut) and p2 (master, bolt). Frames: the reference frame whose Y axis is the bolt axis (the
/// paper's setup).
/// \param p1 the slave (nut) grasp centre [m]
/// \param p2 the master (bolt) grasp centre [m]
/// \return delta_x [m]; NaN in, NaN out (not checked)
template <typename Scalar>
Scalar axis_misalignment_y(const Vector3<Scalar>& p1, const Vector3<Scalar>& p2) noexcept {
  using std::sqrt;
  const Scalar dx = p1.x() - p2.x(), dz = p1.z() - p2.z();
  return sqrt(dx * dx + dz * dz);
}

}  // namespace coopkin
