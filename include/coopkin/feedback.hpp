// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file feedback.hpp
/// Optical feedback math: rigid-body pose from >= 3 markers (Kabsch / Horn with an SVD), the marker offset on a
/// tool, and registration of the tracker frame to a robot base from >= 3 point pairs, each with its RMS fit error.
/// Fixed capacities (K markers at compile time, unused or missing ones masked), no heap.

#include <cmath>
#include <cstdint>

#include <Eigen/SVD>

#include "chain.hpp"
#include "constants.hpp"
#include "detail/so3.hpp"
#include "status.hpp"

namespace coopkin {

/// A rigid transform fitted to point pairs. pose maps "from" coordinates into "to" coordinates.
template <typename Scalar>
struct RigidFitResult {
  /// ok; invalid_input (collinear_tolerance out of range, fewer than 3 usable points, collinear, or coordinates so
  /// large the fit overflows: pose is then the identity and rms_error 0)
  Status status{Status::invalid_input};
  Pose<Scalar> pose{Pose<Scalar>::Identity()};  ///< to_T_from (identity unless ok)
  Scalar rms_error{0};                          ///< sqrt(mean |to_i - pose * from_i|^2) over the used points [m]
  int points_used{0};                           ///< points that were selected by the mask and finite
  /// usable(status) (only ok is usable here).
  bool ok() const noexcept { return usable(status); }
};

/// The 0.2 name of RigidFitResult.
template <typename Scalar>
using RigidFit [[deprecated("renamed RigidFitResult in 0.3")]] = RigidFitResult<Scalar>;

/// Least-squares rigid transform T (rotation + translation, no scale) with to_i ~ T from_i, over the columns i
/// whose bit is set in `mask` and whose coordinates are finite (a missing marker can be NaN). Kabsch: centre both
/// sets, SVD of the 3x3 cross-covariance H = sum (from_i - cf)(to_i - ct)^T = U S V^T, R = V diag(1, 1, det(V U^T))
/// U^T. Rejects fewer than 3 points and (near-)collinear sets: the second singular value of the centred "from" set
/// must exceed collinear_tolerance times its largest (default 1e-3; valid range [sqrt(epsilon), 1), i.e.
/// [1.5e-8, 1) in double and [3.5e-4, 1) in float: any other value, negative, NaN or Inf included, is refused).
/// The tracker side of the paper's Optotrak feedback loop.
/// \param from K points (K fixed, <= 32) in a frame A [m]; non-finite columns are skipped
/// \param to the same points in a frame B [m]
/// \param mask bit i selects column i
/// \param collinear_tolerance the smallest ratio of the second to the largest singular value of the centred set
/// \return pose = B_T_A and rms_error [m], with status ok; invalid_input (collinear_tolerance outside
///         [sqrt(epsilon), 1), fewer than 3 usable points, collinear, or overflow)
template <typename Scalar, int K>
RigidFitResult<Scalar> fit_rigid_transform(const Eigen::Matrix<Scalar, 3, K>& from,
                                           const Eigen::Matrix<Scalar, 3, K>& to, std::uint32_t mask = 0xffffffffu,
                                           Scalar collinear_tolerance = Scalar(1e-3)) noexcept {
  static_assert(K != Eigen::Dynamic && K <= 32, "fixed marker capacity, at most 32");
  RigidFitResult<Scalar> fit;
  Vector3<Scalar> cf = Vector3<Scalar>::Zero(), ct = Vector3<Scalar>::Zero();
  std::uint32_t used = 0;
  int n = 0;
  for (int i = 0; i < K; ++i) {
    if (!(mask & (1u << i))) continue;
    if (!detail::all_finite(from.col(i)) || !detail::all_finite(to.col(i))) continue;
    used |= (1u << i);
    cf += from.col(i);
    ct += to.col(i);
    ++n;
  }
  fit.points_used = n;
  using std::sqrt;
  // collinear_tolerance in [sqrt(epsilon), 1): below that rounding alone separates collinear markers (a negative,
  // zero or NaN tolerance would let a collinear set "fit" with an undetermined rotation); 1 or more rejects all.
  if (!(collinear_tolerance >= sqrt(Constants<Scalar>::epsilon())) || !(collinear_tolerance < Scalar(1))) return fit;
  if (n < 3) return fit;
  cf /= Scalar(n);
  ct /= Scalar(n);
  Matrix3<Scalar> H = Matrix3<Scalar>::Zero();
  Matrix3<Scalar> C = Matrix3<Scalar>::Zero();  // spread of the "from" set
  for (int i = 0; i < K; ++i) {
    if (!(used & (1u << i))) continue;
    const Vector3<Scalar> a = from.col(i) - cf, b = to.col(i) - ct;
    H.noalias() += a * b.transpose();
    C.noalias() += a * a.transpose();
  }
  Eigen::JacobiSVD<Matrix3<Scalar>, Eigen::NoQRPreconditioner> spread(C);  // square: no preconditioning
  const auto sv = spread.singularValues();  // eigenvalues of C = squared spreads, descending
  if (!(sv(0) > Scalar(0)) || !(sqrt(sv(1) / sv(0)) > collinear_tolerance)) return fit;
  Eigen::JacobiSVD<Matrix3<Scalar>, Eigen::NoQRPreconditioner> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Matrix3<Scalar> U = svd.matrixU(), V = svd.matrixV();
  Matrix3<Scalar> D = Matrix3<Scalar>::Identity();
  D(2, 2) = (V * U.transpose()).determinant() < Scalar(0) ? Scalar(-1) : Scalar(1);
  const Matrix3<Scalar> R = V * D * U.transpose();
  fit.pose.linear() = R;
  fit.pose.translation() = ct - R * cf;
  Scalar sq = 0;
  for (int i = 0; i < K; ++i) {
    if (!(used & (1u << i))) continue;
    sq += (to.col(i) - fit.pose * Vector3<Scalar>(from.col(i))).squaredNorm();
  }
  fit.rms_error = sqrt(sq / Scalar(n));
  using std::isfinite;
  if (!detail::all_finite(fit.pose.matrix()) || !isfinite(fit.rms_error)) {  // finite inputs that overflowed
    fit.pose.setIdentity();
    fit.rms_error = Scalar(0);
    return fit;
  }
  fit.status = Status::ok;
  return fit;
}

/// Rigid-body pose of a marker body: body_points are the markers in the body (tool) frame, measured the same markers
/// in the tracker frame. Missing markers: clear their mask bit or leave them NaN. The marker pose the
/// position-and-pose adjustment layer (eqs 14-15) takes.
/// \param body_points K markers in the body (tool) frame [m]
/// \param measured the same markers in the tracker frame [m]
/// \param mask bit i selects column i
/// \return tracker_T_body, with fit_rigid_transform's statuses
/// \see fit_rigid_transform
template <typename Scalar, int K>
RigidFitResult<Scalar> body_pose_from_markers(const Eigen::Matrix<Scalar, 3, K>& body_points,
                                              const Eigen::Matrix<Scalar, 3, K>& measured,
                                              std::uint32_t mask = 0xffffffffu) noexcept {
  return fit_rigid_transform(body_points, measured, mask);
}

/// Registration of the tracker frame to a robot base: tracker_points[i] and base_points[i] are the same physical
/// point (e.g. a marker on the tool at several commanded poses). The registration the paper's Optotrak setup
/// assumes.
/// \param tracker_points K points in the tracker frame [m]
/// \param base_points the same points in the robot base frame [m]
/// \param mask bit i selects column i
/// \return base_T_tracker and the RMS fit error [m], with fit_rigid_transform's statuses
/// \see fit_rigid_transform
template <typename Scalar, int K>
RigidFitResult<Scalar> register_tracker(const Eigen::Matrix<Scalar, 3, K>& tracker_points,
                                        const Eigen::Matrix<Scalar, 3, K>& base_points,
                                        std::uint32_t mask = 0xffffffffu) noexcept {
  return fit_rigid_transform(tracker_points, base_points, mask);
}

/// Where a marker fixed at `marker_in_tool` (tool frame; the paper's (33, -34, -4) mm) is, for a tool pose.
/// \param tool base_T_tool [m]
/// \param marker_in_tool the marker in the tool frame [m]
/// \return the marker in the base frame [m]
/// \pre finite inputs (not checked)
template <typename Scalar>
Vector3<Scalar> marker_position(const Pose<Scalar>& tool, const Vector3<Scalar>& marker_in_tool) noexcept {
  return tool * marker_in_tool;
}

/// Tool origin from a measured marker position and a known tool orientation: p_tool = p_marker - R_tool m. (The paper
/// plots marker tracks, which sit (33, -34, -4) mm off the tool origin, hence its (66.957, 334.145, 453.763) start.)
/// \param marker the measured marker in the tracker/base frame [m]
/// \param R_tool base_R_tool
/// \param marker_in_tool the marker in the tool frame [m]
/// \return the tool origin in the tracker/base frame [m]
/// \pre finite inputs, R_tool a rotation (not checked)
template <typename Scalar>
Vector3<Scalar> tool_origin_from_marker(const Vector3<Scalar>& marker, const Matrix3<Scalar>& R_tool,
                                        const Vector3<Scalar>& marker_in_tool) noexcept {
  return marker - R_tool * marker_in_tool;
}

}  // namespace coopkin
