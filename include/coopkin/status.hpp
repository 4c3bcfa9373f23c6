// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file status.hpp
/// The status every coopkin solve returns, and the diagnostics a user logs.

#include <cstdint>

namespace coopkin {

/// Outcome of a solve. Ordered by severity: a solve reports the most severe condition it met.
enum class Status : std::uint8_t {
  ok = 0,            ///< exact solution (to rounding), no damping used
  damped,            ///< usable: near a singularity, a damped (slightly inexact) solution was returned
  singular,          ///< not usable: the Jacobian is singular to working precision; outputs are finite but damped
  not_converged,     ///< not usable: the iteration bound was hit before the tolerance
  unreachable,       ///< not usable: the target is outside the workspace (or the iteration stalled far from it)
  joint_limit,       ///< not usable as is: a joint position or velocity limit would be exceeded (see limit_mask)
  invalid_input,     ///< not usable: an argument is malformed (non-orthonormal rotation, bad model, wrong size)
  non_finite_input,  ///< not usable: an input held NaN or Inf; outputs are zero
};

/// True when the result may be used by a controller (ok or damped).
constexpr bool usable(Status s) noexcept { return s == Status::ok || s == Status::damped; }

/// A stable lower-case name for logs ("ok", "damped", "singular", ...).
constexpr const char* to_string(Status s) noexcept {
  switch (s) {
    case Status::ok: return "ok";
    case Status::damped: return "damped";
    case Status::singular: return "singular";
    case Status::not_converged: return "not_converged";
    case Status::unreachable: return "unreachable";
    case Status::joint_limit: return "joint_limit";
    case Status::invalid_input: return "invalid_input";
    case Status::non_finite_input: return "non_finite_input";
  }
  return "unknown";
}

/// Keep the more severe of two statuses.
constexpr Status worst(Status a, Status b) noexcept { return static_cast<std::uint8_t>(a) >= static_cast<std::uint8_t>(b) ? a : b; }

/// What a solve measured on the way, for logging and for deciding what to do next.
template <typename Scalar>
struct Diagnostics {
  /// Smallest singular value of the Jacobian that was inverted. Exact when the SVD path ran (near a singularity,
  /// and for non-square Jacobians); on the fast LU path a certified lower bound 1/||J^-1||_F, within a factor
  /// sqrt(6) of the true value. Units are mixed (m/rad and rad/rad rows), like the Jacobian's.
  Scalar min_singular_value{0};
  Scalar damping{0};        ///< damping lambda used (0 when undamped)
  Scalar residual_norm{0};  ///< ||J x - b||: how far the returned solution is from solving the equations exactly
  int iterations{0};        ///< iterations used (iterative solves only)
  std::uint32_t limit_mask{0};  ///< bit i set: joint i would exceed a limit (position or velocity, see the solve)
};

}  // namespace coopkin
