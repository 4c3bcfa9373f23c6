// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file types.hpp
/// The shared vocabulary: the Eigen aliases every header uses, and pi. Twists and Jacobian rows are ordered
/// [linear; angular] throughout coopkin.

#include "config.hpp"

namespace coopkin {

template <typename Scalar>
using Vector3 = Eigen::Matrix<Scalar, 3, 1>;  ///< a point, a direction, or a 3-D rate
template <typename Scalar>
using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;  ///< a rotation or a 3x3 block
template <typename Scalar>
using Vector6 = Eigen::Matrix<Scalar, 6, 1>;  ///< a twist, a spatial acceleration or a pose error [linear; angular]
/// Joint positions, velocities or accelerations of an N-joint chain (N = Eigen::Dynamic for run-time sizes).
template <typename Scalar, int N>
using JointVector = Eigen::Matrix<Scalar, N, 1>;
/// 6xN geometric Jacobian [linear; angular], linear rows at the tool origin, base-frame axes.
template <typename Scalar, int N>
using JacobianMatrix = Eigen::Matrix<Scalar, 6, N>;
/// A rigid transform in the frame named by the context (Eigen isometry: rotation + translation).
template <typename Scalar>
using Pose = Eigen::Transform<Scalar, 3, Eigen::Isometry>;

/// pi in the scalar type (the one definition in coopkin).
template <typename Scalar>
constexpr Scalar pi = Scalar(3.141592653589793238462643383279502884L);

}  // namespace coopkin
