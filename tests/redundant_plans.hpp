// SPDX-License-Identifier: BSD-3-Clause
// Smooth random master plans and mid-range joint values, for the redundant-slave scenarios of test_redundancy and
// test_saturation (the same 10-s plans in both).
#pragma once

#include <cmath>
#include <random>

#include "coopkin/chain.hpp"
#include "coopkin/state.hpp"

namespace coopkin {
namespace test {

/// A smooth master plan in plan time tau: q(tau) = q0 + amp sin(freq tau + phase).
struct Plan {
  Eigen::Matrix<double, 6, 1> q0, amp, freq, phase;
  Eigen::Matrix<double, 6, 1> q(double t) const {
    return q0 + amp.cwiseProduct((freq * t + phase).array().sin().matrix());
  }
  Eigen::Matrix<double, 6, 1> qd(double t) const {
    return amp.cwiseProduct(freq).cwiseProduct((freq * t + phase).array().cos().matrix());
  }
  Eigen::Matrix<double, 6, 1> qdd(double t) const {
    return -amp.cwiseProduct(freq).cwiseProduct(freq).cwiseProduct((freq * t + phase).array().sin().matrix());
  }
  /// The master at plan time tau run at the steady scale s (tau_dot = s, tau_ddot = 0).
  ArmState<double, 6> state(double tau, double s = 1) const {
    return ArmState<double, 6>(q(tau), s * qd(tau), s * s * qdd(tau));
  }
};

inline double uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

/// Joint values uniform within `fraction` of each joint's half range about its middle.
template <int N>
Eigen::Matrix<double, N, 1> mid_range_q(const Chain<double, N>& c, std::mt19937_64& rng, double fraction) {
  Eigen::Matrix<double, N, 1> q(c.size());
  for (int i = 0; i < c.size(); ++i) {
    const auto& l = c.joint(i).limits();
    const double m = 0.5 * (l.lower + l.upper), h = 0.5 * (l.upper - l.lower) * fraction;
    q(i) = uniform(rng, m - h, m + h);
  }
  return q;
}

/// A plan from the middle half of the master's ranges, each joint swinging by 0.3 to 1 times amp [rad].
inline Plan random_plan(std::mt19937_64& rng, const Chain<double, 6>& master, double amp) {
  Plan p;
  p.q0 = mid_range_q(master, rng, 0.5);
  for (int i = 0; i < 6; ++i) {
    p.amp(i) = uniform(rng, 0.3, 1.0) * amp;
    p.freq(i) = uniform(rng, 0.2, 0.6);
    p.phase(i) = uniform(rng, -M_PI, M_PI);
  }
  return p;
}

}  // namespace test
}  // namespace coopkin
