// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file workspace.hpp
/// The cooperative workspace: the region of tool positions both arms of a CooperativePair can reach (within joint
/// limits, any orientation). Reachability of a point is decided by position-only inverse kinematics from a fixed
/// set of seeds (multi-start); the region's extent along a line is found by bisection from a point inside it.
/// Offline analysis: bounded (seeds x iterations x bisection steps), no heap, but not meant for a control tick.

#include <cmath>
#include <cstdint>

#include "detail/so3.hpp"
#include "ik.hpp"
#include "kinematics.hpp"
#include "pair.hpp"
#include "status.hpp"

namespace coopkin {

/// Options of the workspace queries (offline analysis). Every query checks valid() and answers invalid_input when
/// an option is outside its range.
template <typename Scalar>
struct WorkspaceOptions {
  int seeds{24};                   ///< multi-start seeds per reachability test (uniform in the limits), [1, 10000]
  std::uint32_t rng_seed{12345u};  ///< the seeds are reproducible; != 0 (0 is xorshift32's fixed point)
  Scalar position_tolerance{Scalar(1e-6)};  ///< [m] a point counts as reached within this distance; finite, > 0
  Scalar resolution{Scalar(1e-4)};          ///< [m] bisection stops at this interval length; finite, > 0
  int ik_iterations{200};                   ///< iteration bound of each position-only IK run, [1, 100000]
  /// True when every option is in the range stated at its member.
  bool valid() const noexcept {
    const auto fin = [](Scalar x) { return x - x == Scalar(0); };
    return seeds >= 1 && seeds <= 10000 && rng_seed != 0u && fin(position_tolerance) &&
           position_tolerance > Scalar(0) && fin(resolution) && resolution > Scalar(0) && ik_iterations >= 1 &&
           ik_iterations <= 100000;
  }
};

/// Answer of a reachability query.
struct ReachabilityResult {
  /// ok (an IK run reached the point); unreachable (provably: it lies beyond chain.reach()); not_converged (within
  /// the reach, but no seed's IK run reached it: outside the workspace or behind joint limits, as far as the seeds
  /// tell); invalid_input (invalid chain or options); non_finite_input (the point held NaN/Inf).
  Status status{Status::invalid_input};
  /// usable(status) (only ok is usable here): the point is reachable.
  bool ok() const noexcept { return usable(status); }
  /// Same as ok().
  explicit operator bool() const noexcept { return ok(); }
};

/// The 0.2 name of ReachabilityResult.
using Reachability [[deprecated("renamed ReachabilityResult in 0.3")]] = ReachabilityResult;

namespace detail {
/// Small deterministic generator (xorshift32) so workspace results do not depend on the standard library.
inline double workspace_uniform(std::uint32_t& state) noexcept {
  state ^= state << 13;
  state ^= state >> 17;
  state ^= state << 5;
  return double(state) / 4294967296.0;
}
}  // namespace detail

/// Whether `chain` can put its tool origin at `point` (chain base frame) within its joint limits, for some
/// orientation, as found by position-only IK from options.seeds seeds (the first is q = 0). Workspace analysis
/// behind the paper's section on the cooperative workspace.
/// \param chain the serial chain, any size
/// \param point the tool origin wanted, in the chain's base frame [m]
/// \param options seeds, IK iterations, position_tolerance [m]
/// \return status ok only when an IK run returned ok; unreachable (beyond chain.reach()); not_converged (no seed
///         reached it); invalid_input (invalid chain or options, see WorkspaceOptions::valid); non_finite_input
///         (point NaN/Inf)
template <typename Scalar, int N>
ReachabilityResult position_reachable(const Chain<Scalar, N>& chain, const Vector3<Scalar>& point,
                                      const WorkspaceOptions<Scalar>& options = {}) noexcept {
  ReachabilityResult out;
  if (!options.valid() || !chain.valid()) return out;  // invalid_input
  if (!detail::all_finite(point)) {
    out.status = Status::non_finite_input;
    return out;
  }
  out.status = Status::not_converged;
  IkOptions<Scalar> ik;
  ik.position_only = true;
  ik.max_restarts = 0;  // the multi-start is this function's own seeds (options.seeds)
  ik.position_tolerance = options.position_tolerance;
  ik.max_iterations = options.ik_iterations;
  ik.max_total_iterations = options.ik_iterations;  // one run per seed: its bound is ik_iterations
  Pose<Scalar> target = Pose<Scalar>::Identity();
  target.translation() = point;
  std::uint32_t state = options.rng_seed;
  JointVector<Scalar, N> seed = JointVector<Scalar, N>::Zero(chain.size());
  for (int s = 0; s < options.seeds; ++s) {
    if (s > 0) {
      for (int i = 0; i < chain.size(); ++i) {
        const auto& l = chain.joint(i).limits();
        using std::isfinite;
        const double lo = isfinite(double(l.lower)) ? double(l.lower) : -pi<double>;
        const double hi = isfinite(double(l.upper)) ? double(l.upper) : pi<double>;
        seed(i) = Scalar(lo + (hi - lo) * detail::workspace_uniform(state));
      }
    }
    const auto r = inverse_kinematics(chain, seed, target, ik);
    if (r.ok()) {
      out.status = Status::ok;
      return out;
    }
    if (r.status == Status::unreachable) {  // beyond chain.reach() (IK's only unreachable): no seed can do better
      out.status = Status::unreachable;
      return out;
    }
  }
  return out;
}

/// Whether both arms of `pair` can reach `point`: position_reachable for each arm (the paper's cooperative
/// workspace).
/// \param pair the two chains and the slave base O2_T_O1
/// \param point in the reference frame O2 [m] (converted to O1 for the slave)
/// \param options those of position_reachable
/// \return status ok when both arms reach the point; otherwise the master's answer if it is not ok, else the
///         slave's (unreachable, not_converged, invalid_input, non_finite_input)
/// \see position_reachable
template <typename Scalar, int NM, int NS>
ReachabilityResult cooperatively_reachable(const CooperativePair<Scalar, NM, NS>& pair, const Vector3<Scalar>& point,
                                           const WorkspaceOptions<Scalar>& options = {}) noexcept {
  const ReachabilityResult m = position_reachable(pair.master(), point, options);
  if (!m.ok()) return m;
  const Vector3<Scalar> in_slave = pair.slave_base_rotation().transpose() * (point - pair.slave_base_translation());
  return position_reachable(pair.slave(), in_slave, options);
}

/// Extent of a region along a line: the reachable interval [t_min, t_max] of the parameter t [m].
template <typename Scalar>
struct LineExtentResult {
  /// ok; unreachable or not_converged (the start point is not reachable: cooperatively_reachable's answer);
  /// not_converged also when the bisection could not narrow the boundary to options.resolution (t too large for
  /// the resolution to be representable there);
  /// invalid_input (direction zero, max_distance <= 0, invalid options or chains);
  /// non_finite_input (inside, direction or max_distance NaN/Inf). t_min = t_max = 0 unless ok.
  Status status{Status::invalid_input};
  Scalar t_min{0};  ///< smallest t <= 0 reached [m]
  Scalar t_max{0};  ///< largest t >= 0 reached [m]
  /// usable(status) (only ok is usable here): the interval was found.
  bool ok() const noexcept { return usable(status); }
};

/// The 0.2 name of LineExtentResult.
template <typename Scalar>
using LineExtent [[deprecated("renamed LineExtentResult in 0.3")]] = LineExtentResult<Scalar>;

/// Extent of the cooperative workspace along the line inside + t * direction (reference frame): the largest
/// t_max >= 0 and smallest t_min <= 0 such that the points up to them are reachable by both arms, to
/// options.resolution, searching |t| <= max_distance (any finite max_distance > 0: the bisection runs until the
/// interval is below options.resolution, at most ~log2(max_distance / resolution) steps; the region along the line
/// is assumed to be an interval). The paper's workspace extents (docs/powercube.md).
/// \param pair the two chains and the slave base O2_T_O1
/// \param inside a point of the line both arms reach, in O2 [m]
/// \param direction the line's direction in O2, any finite non-zero length (normalised without overflow)
/// \param max_distance the largest |t| searched [m], finite and > 0
/// \param options those of position_reachable, and the resolution [m] of the bisection
/// \return t_min and t_max [m] along the unit direction (0 unless ok), with status ok; unreachable or not_converged
///         (start point not reachable, or the bisection could not narrow the boundary); invalid_input (zero
///         direction, bad max_distance, invalid options (WorkspaceOptions::valid) or chains); non_finite_input
///         (inside, direction or max_distance NaN/Inf)
template <typename Scalar, int NM, int NS>
LineExtentResult<Scalar> cooperative_extent(const CooperativePair<Scalar, NM, NS>& pair, const Vector3<Scalar>& inside,
                                            const Vector3<Scalar>& direction, Scalar max_distance,
                                            const WorkspaceOptions<Scalar>& options = {}) noexcept {
  LineExtentResult<Scalar> out;
  using std::isfinite;
  if (!detail::all_finite(inside) || !detail::all_finite(direction) || !isfinite(max_distance)) {
    out.status = Status::non_finite_input;
    return out;
  }
  Vector3<Scalar> d;
  if (!options.valid() || !pair.master().valid() || !pair.slave().valid() || !detail::unit_vector(direction, d) ||
      !(max_distance > Scalar(0)))
    return out;  // invalid_input
  const ReachabilityResult start = cooperatively_reachable(pair, inside, options);
  if (!start.ok()) {
    out.status = start.status;
    return out;
  }
  bool converged = true;
  auto bisect = [&](Scalar sign) {
    Scalar lo = 0, hi = max_distance;
    if (cooperatively_reachable(pair, Vector3<Scalar>(inside + sign * hi * d), options)) return hi;
    // Bounded: each step halves [lo, hi]; from the largest finite length to below any resolution takes fewer
    // than 2200 halvings in double (and far fewer in float). A midpoint that rounds onto an end stops early.
    for (int k = 0; k < 2200 && hi - lo > options.resolution; ++k) {
      const Scalar mid = lo + (hi - lo) / Scalar(2);
      if (!(mid > lo && mid < hi)) break;
      if (cooperatively_reachable(pair, Vector3<Scalar>(inside + sign * mid * d), options))
        lo = mid;
      else
        hi = mid;
    }
    if (!(hi - lo <= options.resolution)) converged = false;
    return lo;
  };
  const Scalar t_max = bisect(Scalar(1));
  const Scalar t_min = -bisect(Scalar(-1));
  if (!converged) {
    out.status = Status::not_converged;
    return out;
  }
  out.t_max = t_max;
  out.t_min = t_min;
  out.status = Status::ok;
  return out;
}

}  // namespace coopkin
