// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file detail/limits.hpp
/// The joint limits' tests, in one place for every solve: the flags a result reports (speed, position and
/// acceleration, looked ahead by a horizon h) and the same tests as boxes on a joint rate, for the solves that hold
/// them (detail/saturation.hpp). Internal.

#include <algorithm>
#include <cmath>

#include "../chain.hpp"
#include "../constants.hpp"
#include "../status.hpp"

namespace coopkin {
namespace detail {

/// Flags of slave_velocity: speed limits, and position limits looked ahead by h [s].
template <typename Scalar, int N, typename DQ, typename DV>
void flag_velocity_limits(const Chain<Scalar, N>& c, const Eigen::MatrixBase<DQ>& q, const Eigen::MatrixBase<DV>& qd,
                          Scalar h, JointFlags<N>& f) noexcept {
  using std::abs;
  for (int i = 0; i < c.size(); ++i) {
    const JointLimits<Scalar>& l = c.joint(i).limits();
    if (!(abs(qd(i)) <= l.velocity)) f.set(i, Limit::velocity);
    const Scalar x = q(i) + qd(i) * h;
    if (!(x >= l.lower && x <= l.upper)) f.set(i, Limit::position);
  }
}

/// Flags of slave_acceleration: acceleration limits, and speed and position limits looked ahead by h [s].
template <typename Scalar, int N, typename DQ, typename DV, typename DA>
void flag_acceleration_limits(const Chain<Scalar, N>& c, const Eigen::MatrixBase<DQ>& q,
                              const Eigen::MatrixBase<DV>& qd, const Eigen::MatrixBase<DA>& qdd, Scalar h,
                              JointFlags<N>& f) noexcept {
  using std::abs;
  for (int i = 0; i < c.size(); ++i) {
    const JointLimits<Scalar>& l = c.joint(i).limits();
    if (!(abs(qdd(i)) <= l.acceleration)) f.set(i, Limit::acceleration);
    if (!(abs(qd(i) + qdd(i) * h) <= l.velocity)) f.set(i, Limit::velocity);
    const Scalar x = q(i) + (qd(i) + Scalar(0.5) * qdd(i) * h) * h;
    if (!(x >= l.lower && x <= l.upper)) f.set(i, Limit::position);
  }
}

/// The boxes of one joint's rates: the flags' limits (cooperation.hpp) as bounds on qdot or qddot.
/// Each side is moved inward by whole rounding steps until the flag's own test passes at it, so that a rate on its
/// bound is never flagged. A box that is empty (a joint already past what any rate within its speed or
/// acceleration limit can mend) becomes the one point of it nearest zero: the speed or acceleration limit holds,
/// the position flag reports the rest.
template <typename Scalar>
struct RateBox {
  Scalar lo, hi;
};

/// Move b toward the inside (-1: down, +1: up) in doubling rounding steps until ok(b) holds; at most 64 steps.
template <typename Scalar, typename Ok>
Scalar nudge_until(Scalar b, Scalar direction, Ok&& ok) noexcept {
  using std::abs;
  Scalar step = Constants<Scalar>::epsilon() * std::max(Scalar(1), abs(b));
  for (int k = 0; k < 64 && !ok(b); ++k) {
    b += direction * step;
    step *= Scalar(2);
  }
  return b;
}

template <typename Scalar>
RateBox<Scalar> fix_empty(RateBox<Scalar> b) noexcept {
  using std::abs;
  if (!(b.lo <= b.hi)) b.lo = b.hi = abs(b.lo) < abs(b.hi) ? b.lo : b.hi;
  return b;
}

/// Bounds on qdot_i: |qdot| <= velocity, q + qdot h in [lower, upper] (h > 0), and the braking distance
/// qdot^2 / (2 acceleration) to either limit. kind_hi / kind_lo say which bound is the active side
/// (0 speed, 1 position look-ahead, 2 braking), for the bound's time derivative.
template <typename Scalar>
RateBox<Scalar> velocity_box(const JointLimits<Scalar>& l, Scalar q, Scalar h, int* kind_lo = nullptr,
                             int* kind_hi = nullptr) noexcept {
  using std::sqrt;
  Scalar lo = -l.velocity, hi = l.velocity;
  int klo = 0, khi = 0;
  if (h > Scalar(0)) {
    if (std::isfinite(l.upper)) {
      const Scalar b = nudge_until((l.upper - q) / h, Scalar(-1), [&](Scalar x) { return q + x * h <= l.upper; });
      if (b < hi) hi = b, khi = 1;
    }
    if (std::isfinite(l.lower)) {
      const Scalar b = nudge_until((l.lower - q) / h, Scalar(1), [&](Scalar x) { return q + x * h >= l.lower; });
      if (b > lo) lo = b, klo = 1;
    }
  }
  // The braking distance qdot^2 / (2 a) to either limit; a joint on or past a limit does not move further out,
  // whatever the acceleration limit and the horizon (h = 0 has no look-ahead to say so).
  if (std::isfinite(l.upper)) {
    const Scalar b = l.upper > q && std::isfinite(l.acceleration) ? sqrt(Scalar(2) * l.acceleration * (l.upper - q))
                     : l.upper > q                                ? hi
                                                                  : Scalar(0);
    if (b < hi) hi = b, khi = 2;
  }
  if (std::isfinite(l.lower)) {
    const Scalar b = l.lower < q && std::isfinite(l.acceleration) ? -sqrt(Scalar(2) * l.acceleration * (q - l.lower))
                     : l.lower < q                                ? lo
                                                                  : Scalar(0);
    if (b > lo) lo = b, klo = 2;
  }
  if (kind_lo) *kind_lo = klo;
  if (kind_hi) *kind_hi = khi;
  return fix_empty(RateBox<Scalar>{lo, hi});
}

/// Bounds on qddot_i at the state (q, qd): |qddot| <= acceleration and, looked ahead by h > 0,
/// |qd + qddot h| <= velocity and q + (qd + qddot h / 2) h in [lower, upper] (the tests of
/// flag_acceleration_limits).
template <typename Scalar>
RateBox<Scalar> acceleration_box(const JointLimits<Scalar>& l, Scalar q, Scalar qd, Scalar h) noexcept {
  Scalar lo = -l.acceleration, hi = l.acceleration;
  if (h > Scalar(0)) {
    using std::abs;
    if (std::isfinite(l.velocity)) {
      const Scalar bh =
          nudge_until((l.velocity - qd) / h, Scalar(-1), [&](Scalar x) { return abs(qd + x * h) <= l.velocity; });
      const Scalar bl =
          nudge_until((-l.velocity - qd) / h, Scalar(1), [&](Scalar x) { return abs(qd + x * h) <= l.velocity; });
      hi = std::min(hi, bh);
      lo = std::max(lo, bl);
    }
    const Scalar k = Scalar(2) / (h * h);
    auto x_of = [&](Scalar a) { return q + (qd + Scalar(0.5) * a * h) * h; };
    if (std::isfinite(l.upper)) {
      const Scalar b =
          nudge_until(k * (l.upper - q - qd * h), Scalar(-1), [&](Scalar a) { return x_of(a) <= l.upper; });
      hi = std::min(hi, b);
    }
    if (std::isfinite(l.lower)) {
      const Scalar b = nudge_until(k * (l.lower - q - qd * h), Scalar(1), [&](Scalar a) { return x_of(a) >= l.lower; });
      lo = std::max(lo, b);
    }
  }
  return fix_empty(RateBox<Scalar>{lo, hi});
}

}  // namespace detail
}  // namespace coopkin
