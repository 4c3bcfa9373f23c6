// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file damping.hpp
/// Options of the damped (singularity-robust) inversion used by every velocity-level solve.

#include <cmath>

namespace coopkin {

/// Damped least squares with a damping that rises near singularities (Nakamura & Hanafusa; Maciejewski & Klein):
/// with sigma_min the smallest singular value of the 6xN Jacobian,
///   lambda^2 = 0                                                   if sigma_min >= damping_threshold
///   lambda^2 = (1 - (sigma_min / damping_threshold)^2) max_damping^2  otherwise,
/// and x = V diag(sigma / (sigma^2 + lambda^2)) U^T b. Status: ok (no damping), damped (usable), singular when
/// sigma_min < singular_threshold (outputs stay finite, but they are dominated by damping).
/// Units of the thresholds are those of the Jacobian's singular values (mixed m/rad and rad/rad).
template <typename Scalar>
struct DampingOptions {
  Scalar damping_threshold{Scalar(0.02)};   ///< sigma_min below which damping starts
  Scalar max_damping{Scalar(0.02)};         ///< lambda at sigma_min = 0
  Scalar singular_threshold{Scalar(0.002)}; ///< sigma_min below which the status is singular
  /// All three finite and >= 0 (every solve answers Status::invalid_input otherwise).
  bool valid() const noexcept {
    using std::isfinite;
    return isfinite(damping_threshold) && isfinite(max_damping) && isfinite(singular_threshold) &&
           damping_threshold >= Scalar(0) && max_damping >= Scalar(0) && singular_threshold >= Scalar(0);
  }
};

}  // namespace coopkin
