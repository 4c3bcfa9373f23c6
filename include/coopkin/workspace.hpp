// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file workspace.hpp
/// The cooperative workspace: the region of tool positions both arms of a CooperativePair can reach (within joint
/// limits, any orientation). Reachability of a point is decided by position-only inverse kinematics from a fixed
/// set of seeds (multi-start); the region's extent along a line is found by bisection from a point inside it.
/// Offline analysis: bounded (seeds x iterations x bisection steps), no heap, but not meant for a control tick.

#include <cmath>
#include <cstdint>

#include "cooperation.hpp"
#include "ik.hpp"
#include "kinematics.hpp"

namespace coopkin {

/// Options of the workspace queries (offline analysis).
template <typename Scalar>
struct WorkspaceOptions {
  int seeds{24};                          ///< multi-start seeds per reachability test (uniform in the limits)
  std::uint32_t rng_seed{12345u};         ///< the seeds are reproducible
  Scalar position_tolerance{Scalar(1e-6)};  ///< [m] a point counts as reached within this distance
  Scalar resolution{Scalar(1e-4)};        ///< [m] bisection stops at this interval length
  int ik_iterations{200};                 ///< iteration bound of each position-only IK run
};

namespace detail {
/// Small deterministic generator (xorshift32) so workspace results do not depend on the standard library.
inline double workspace_uniform(std::uint32_t& state) noexcept {
  state ^= state << 13;
  state ^= state >> 17;
  state ^= state << 5;
  return double(state) / 4294967296.0;
}
}  // namespace detail

/// True when `chain` can put its tool origin at `point` (chain base frame) within its joint limits, for some
/// orientation, as found by position-only IK from options.seeds seeds (the first is q = 0).
/// - Frames: point in the chain's base frame.
/// - Units: m (options.position_tolerance m).
/// - Sizes: point is a 3-vector; the chain may have any size.
/// - Pre: none; an invalid chain, a non-finite point or one beyond chain.reach() gives false.
/// - Status: none: returns true only when an IK run returned ok.
/// - Eq: none (workspace analysis behind the paper's section on the cooperative workspace).
template <typename Scalar, int N>
bool position_reachable(const Chain<Scalar, N>& chain, const Eigen::Matrix<Scalar, 3, 1>& point,
                        const WorkspaceOptions<Scalar>& options = {}) noexcept {
  IkOptions<Scalar> ik;
  ik.position_only = true;
  ik.position_tolerance = options.position_tolerance;
  ik.max_iterations = options.ik_iterations;
  Pose<Scalar> target = Pose<Scalar>::Identity();
  target.translation() = point;
  std::uint32_t state = options.rng_seed;
  Eigen::Matrix<Scalar, N, 1> seed = Eigen::Matrix<Scalar, N, 1>::Zero(chain.size());
  for (int s = 0; s < options.seeds; ++s) {
    if (s > 0) {
      for (int i = 0; i < chain.size(); ++i) {
        const auto& l = chain.joint(i).limits();
        using std::isfinite;
        const double lo = isfinite(double(l.lower)) ? double(l.lower) : -3.14159265358979;
        const double hi = isfinite(double(l.upper)) ? double(l.upper) : 3.14159265358979;
        seed(i) = Scalar(lo + (hi - lo) * detail::workspace_uniform(state));
      }
    }
    if (inverse_kinematics(chain, target, seed, ik).ok()) return true;
  }
  return false;
}

/// True when both arms of `pair` can reach `point` (reference frame O2).
/// - Frames: point in the reference frame O2 (converted to O1 for the slave).
/// - Units: m.
/// - Sizes: point is a 3-vector.
/// - Pre: none; as position_reachable for each arm.
/// - Status: none: true when both arms reach the point.
/// - Eq: none (the paper's cooperative workspace).
template <typename Scalar, int NM, int NS>
bool cooperatively_reachable(const CooperativePair<Scalar, NM, NS>& pair, const Eigen::Matrix<Scalar, 3, 1>& point,
                             const WorkspaceOptions<Scalar>& options = {}) noexcept {
  const Eigen::Matrix<Scalar, 3, 1> in_slave =
      pair.slave_base_rotation().transpose() * (point - pair.slave_base_translation());
  return position_reachable(pair.master(), point, options) && position_reachable(pair.slave(), in_slave, options);
}

/// Extent of a region along a line: the reachable interval [t_min, t_max] of the parameter t [m].
template <typename Scalar>
struct LineExtent {
  bool ok{false};   ///< false when the query was malformed or its start point is not reachable
  Scalar t_min{0};  ///< smallest t <= 0 reached [m]
  Scalar t_max{0};  ///< largest t >= 0 reached [m]
};

/// Extent of the cooperative workspace along the line inside + t * direction (reference frame): the largest
/// t_max >= 0 and smallest t_min <= 0 such that the points up to them are reachable by both arms, to
/// options.resolution, searching |t| <= max_distance. ok = false when `inside` is not reachable, direction is zero
/// or not finite, or max_distance / options.resolution are not finite and > 0.
/// - Frames: inside and direction in the reference frame O2; t along the unit direction.
/// - Units: m (t_min, t_max, max_distance, options.resolution).
/// - Sizes: 3-vectors.
/// - Pre: none; malformed arguments give ok = false.
/// - Status: none: ok = false as stated above.
/// - Eq: none (the paper's workspace extents, docs/powercube.md).
template <typename Scalar, int NM, int NS>
LineExtent<Scalar> cooperative_extent(const CooperativePair<Scalar, NM, NS>& pair,
                                      const Eigen::Matrix<Scalar, 3, 1>& inside,
                                      const Eigen::Matrix<Scalar, 3, 1>& direction, Scalar max_distance,
                                      const WorkspaceOptions<Scalar>& options = {}) noexcept {
  LineExtent<Scalar> out;
  using std::isfinite;
  if (!detail::all_finite(direction) || !(direction.norm() > Scalar(0)) || !isfinite(max_distance) ||
      !(max_distance > Scalar(0)) || !isfinite(options.resolution) || !(options.resolution > Scalar(0)))
    return out;
  if (!cooperatively_reachable(pair, inside, options)) return out;
  const Eigen::Matrix<Scalar, 3, 1> d = direction.normalized();
  auto bisect = [&](Scalar sign) {
    Scalar lo = 0, hi = max_distance;
    if (cooperatively_reachable(pair, Eigen::Matrix<Scalar, 3, 1>(inside + sign * hi * d), options)) return hi;
    for (int k = 0; k < 64 && hi - lo > options.resolution; ++k) {
      const Scalar mid = (lo + hi) / Scalar(2);
      if (cooperatively_reachable(pair, Eigen::Matrix<Scalar, 3, 1>(inside + sign * mid * d), options))
        lo = mid;
      else
        hi = mid;
    }
    return lo;
  };
  out.t_max = bisect(Scalar(1));
  out.t_min = -bisect(Scalar(-1));
  out.ok = true;
  return out;
}

}  // namespace coopkin
