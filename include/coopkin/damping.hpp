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
/// sigma_min < singular_threshold, when J is singular to working precision (sigma_min <= 8 eps ||J||_F) whatever
/// the thresholds, or when lambda reaches the largest singular value (every direction damped by half or more):
/// outputs stay finite, but they are dominated by damping.
/// Units of the thresholds are those of the Jacobian's singular values (mixed m/rad and rad/rad).
template <typename Scalar>
struct DampingOptions {
  Scalar damping_threshold{Scalar(0.02)};    ///< sigma_min below which damping starts
  Scalar max_damping{Scalar(0.02)};          ///< lambda at sigma_min = 0
  Scalar singular_threshold{Scalar(0.002)};  ///< sigma_min below which the status is singular
  /// Largest accepted max_damping: lambda^2 must stay finite in float, and a damping far above the Jacobian's
  /// scale (links of metres, singular values of order 1) would return ~0 while saying `damped`.
  static constexpr double max_damping_bound = 1e3;
  /// All three finite and >= 0, max_damping <= max_damping_bound (every solve answers Status::invalid_input
  /// otherwise). Whatever the thresholds (0 included), a Jacobian that is singular to working precision
  /// (sigma_min <= 8 eps ||J||) is reported `singular`.
  bool valid() const noexcept {
    using std::isfinite;
    return isfinite(damping_threshold) && isfinite(max_damping) && isfinite(singular_threshold) &&
           damping_threshold >= Scalar(0) && max_damping >= Scalar(0) && singular_threshold >= Scalar(0) &&
           max_damping <= Scalar(max_damping_bound);
  }
};

}  // namespace coopkin
