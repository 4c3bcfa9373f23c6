// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file status.hpp
/// The status every coopkin solve returns, and the diagnostics a user logs.

#include <cstdint>

#include "config.hpp"

namespace coopkin {

/// Outcome of a solve: how exact the numbers are, or why there are none. Ordered by severity: a solve reports the
/// most severe condition it met. Which joint limits a result breaks is a separate fact, reported beside the status
/// in the result's JointFlags (`limits`, `clamped`, ...): a damped solution over a speed limit says `damped` AND
/// sets the velocity flag of that joint, so neither fact hides the other (docs/frames.md, "Status and limits").
enum class Status : std::uint8_t {
  ok = 0,            ///< exact solution (to rounding), no damping used
  damped,            ///< usable: near a singularity, a damped (slightly inexact) solution was returned
  singular,          ///< not usable: the Jacobian is singular to working precision; outputs are finite but damped
  not_converged,     ///< not usable: the tolerance was not met within the bounds (IK: also stalls in local minima)
  unreachable,       ///< not usable: the target is provably outside the workspace (beyond the chain's reach)
  joint_limit,       ///< not usable as is (IK only): solutions exist, but none inside the joint position limits
  invalid_input,     ///< not usable: an argument is malformed (non-orthonormal rotation, bad model, wrong size)
  non_finite_input,  ///< not usable: an input held NaN or Inf; outputs are zero
};

/// True when the numbers may be used by a controller (ok or damped). Limits are checked separately (JointFlags).
/// Every result's ok() means the same: usable(status) and, for results that carry per-joint limit flags, no flag
/// (RmrcStepResult: no position clamp, and some motion left; its step-bound flags only shorten the step); for the rate
/// solves of a closed chain (slave_velocity, slave_acceleration, slave_rates, dual_task_rates) also `closed`: the
/// configuration they were given closes the chain within options.closure_tolerance (Diagnostics::closure_position
/// and closure_rotation say by how much it is open). Rates of an open chain are exact for the equations, but the
/// arms do not hold the grasp: such a tick is not valid, whatever the status.
constexpr bool usable(Status s) noexcept { return s == Status::ok || s == Status::damped; }

/// A stable lower-case name for logs ("ok", "damped", "singular", ...).
constexpr const char* to_string(Status s) noexcept {
  switch (s) {
    case Status::ok:
      return "ok";
    case Status::damped:
      return "damped";
    case Status::singular:
      return "singular";
    case Status::not_converged:
      return "not_converged";
    case Status::unreachable:
      return "unreachable";
    case Status::joint_limit:
      return "joint_limit";
    case Status::invalid_input:
      return "invalid_input";
    case Status::non_finite_input:
      return "non_finite_input";
  }
  return "unknown";
}

/// Keep the more severe of two statuses.
constexpr Status worst(Status a, Status b) noexcept {
  return static_cast<std::uint8_t>(a) >= static_cast<std::uint8_t>(b) ? a : b;
}

/// Kinds of joint limit, as bit flags of one joint's entry in JointFlags.
enum class Limit : std::uint8_t {
  none = 0,
  position = 1u << 0,      ///< position [lower, upper] (at velocity level: with the solve's look-ahead horizon)
  velocity = 1u << 1,      ///< speed limit |qdot| <= velocity
  acceleration = 1u << 2,  ///< acceleration limit |qddot| <= acceleration
  step = 1u << 3,          ///< rmrc_step: the per-joint step bound max_joint_step
};
/// Union of two flag sets.
constexpr Limit operator|(Limit a, Limit b) noexcept {
  return static_cast<Limit>(static_cast<std::uint8_t>(a) | static_cast<std::uint8_t>(b));
}
/// Intersection of two flag sets.
constexpr Limit operator&(Limit a, Limit b) noexcept {
  return static_cast<Limit>(static_cast<std::uint8_t>(a) & static_cast<std::uint8_t>(b));
}
/// True when the set holds any flag.
constexpr bool any(Limit a) noexcept { return a != Limit::none; }
/// "position|velocity" etc. for logs; "none" for the empty set (static storage, no allocation).
constexpr const char* to_string(Limit a) noexcept {
  constexpr const char* names[16] = {"none",
                                     "position",
                                     "velocity",
                                     "position|velocity",
                                     "acceleration",
                                     "position|acceleration",
                                     "velocity|acceleration",
                                     "position|velocity|acceleration",
                                     "step",
                                     "position|step",
                                     "velocity|step",
                                     "position|velocity|step",
                                     "acceleration|step",
                                     "position|acceleration|step",
                                     "velocity|acceleration|step",
                                     "position|velocity|acceleration|step"};
  return names[static_cast<std::uint8_t>(a) & 15u];
}

/// Per-joint limit flags of one result, for any number of joints: fixed N stores them inline (no heap);
/// Eigen::Dynamic holds one byte per joint, sized with the result's joint vectors. Summaries (any(), count(),
/// first(), kinds()) are kept up to date by set().
template <int N>
class JointFlags {
 public:
  JointFlags() noexcept { reset(N == Eigen::Dynamic ? 0 : N); }
  /// n joints, no flag set.
  void reset(int n) {
    flags_.setZero(n);
    kinds_ = Limit::none;
    count_ = 0;
    first_ = -1;
  }
  /// Add flag(s) f to joint i (0 <= i < size()).
  void set(int i, Limit f) noexcept {
    COOPKIN_ASSERT(i >= 0 && i < size());
    if (!coopkin::any(f)) return;
    std::uint8_t& b = flags_(i);
    if (b == 0u) {
      ++count_;
      if (first_ < 0 || i < first_) first_ = i;
    }
    b = static_cast<std::uint8_t>(b | static_cast<std::uint8_t>(f));
    kinds_ = kinds_ | f;
  }
  /// Flags of joint i.
  Limit operator[](int i) const noexcept {
    COOPKIN_ASSERT(i >= 0 && i < size());
    return static_cast<Limit>(flags_(i));
  }
  /// True when joint i has any of the flags in f (any flag at all for the default).
  bool has(int i, Limit f = static_cast<Limit>(0xFF)) const noexcept { return any((*this)[i] & f); }
  /// Number of joints covered.
  int size() const noexcept { return static_cast<int>(flags_.size()); }
  /// True when some joint has a flag (of the kinds in f, by default any kind).
  bool any(Limit f = static_cast<Limit>(0xFF)) const noexcept { return coopkin::any(kinds_ & f); }
  /// True when no joint has a flag.
  bool none() const noexcept { return count_ == 0; }
  /// Number of joints with at least one flag.
  int count() const noexcept { return count_; }
  /// Lowest flagged joint index, -1 when none.
  int first() const noexcept { return first_; }
  /// Union of the flags over all joints.
  Limit kinds() const noexcept { return kinds_; }

 private:
  Eigen::Matrix<std::uint8_t, N, 1> flags_;
  Limit kinds_{Limit::none};
  int count_{0};
  int first_{-1};
};

/// What a solve measured on the way, for logging and for deciding what to do next.
template <typename Scalar>
struct Diagnostics {
  /// Smallest singular value of the Jacobian that was inverted (M rows: 6 for one arm, 12 for the symmetric
  /// solves). Exact when the SVD path ran (near a singularity, or when a fast path could not certify it); on a fast
  /// path a certified lower bound: 1/||J^-1||_F for square J (within a factor sqrt(M) of the true value),
  /// 1/sqrt(||(J J^T)^-1||_F) for redundant J (within M^(1/4)). Units are mixed (m/rad and rad/rad rows), like the
  /// Jacobian's.
  Scalar min_singular_value{0};
  Scalar damping{0};        ///< damping lambda used (0 when undamped)
  Scalar residual_norm{0};  ///< ||J x - b||: how far the returned solution is from solving the equations exactly
  /// The solves of both levels (slave_rates, dual_task_rates): ||J qddot - rhs|| of the acceleration solve, as
  /// residual_norm is of the velocity solve (0 for solves of one level).
  Scalar acceleration_residual_norm{0};
  /// The master/slave rate solves with options.hold_limits: the fraction s in [0, 1] of the demanded slave tool
  /// motion the returned rates deliver (J x = s b_task + feedback), 1 when the whole task is met (always 1 without
  /// hold_limits, and for every other solve). Of the first level solved, as residual_norm.
  Scalar task_scale{1};
  /// slave_rates with hold_limits: task_scale of the acceleration solve (1 otherwise).
  Scalar acceleration_task_scale{1};
  /// The rate solves (and the time scalings built on them): how far the given configuration is from closing the
  /// chain [m]: |p_target - p1| between the tool pose the grasp (or the relative command) demands and the one the
  /// joints give (0 for solves of one chain).
  Scalar closure_position{0};
  /// The rate solves: the rotation angle between those two tool orientations [rad], in [0, pi] (0 for one chain).
  Scalar closure_rotation{0};
  int iterations{0};  ///< iterations used (iterative solves only; inverse_kinematics: summed over its runs)
  int restarts{0};    ///< inverse_kinematics: restarts from new seeds after the run from the given seed
};

}  // namespace coopkin
