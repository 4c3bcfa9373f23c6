// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file screw.hpp
/// Pitch-matched screw coupling (eqs 16-18) and the Stage-4 feed profile of the bolt-nut assembly.
///
/// Eq 16 P = v T and eq 17 w = 2 pi / T give eq 18 w = 2 pi v / P: while the nut turns once the bolt advances one
/// pitch. With the paper's v = 1 mm/s and P = 2 mm that is pi rad/s (5 turns in 10 s); its quoted "three circles at
/// 0.6 pi rad/s in 10 s" contradicts eq 18 (docs/math.md, erratum 11). The profile follows eq 18.
///
/// Frames and signs: the bolt axis is the master tool's z axis (T2), the nut sits at r = (0, 0, gap) in T2 and
/// approaches (r_z decreases at the feed speed) while it turns by theta about Z_T2. A right-hand thread is a
/// right-handed screw motion of the nut relative to the bolt: theta_dot = (2 pi / P) * r_z_dot, i.e. negative while
/// the nut advances; a left-hand thread flips the sign.

#include <cmath>

#include "cooperation.hpp"

namespace coopkin {

/// Thread hand of the bolt: right (the usual metric thread) or left.
enum class Handedness : signed char { right = 1, left = -1 };

template <typename Scalar>
/// Eqs 16-18: the pitch-matched spin of the nut for a feed along the bolt axis.
class ScrewCoupling {
 public:
  /// pitch [m per revolution], finite and > 0; any other value makes the coupling invalid (valid() is false and
  /// every rate below is 0, so an invalid coupling commands no motion).
  explicit ScrewCoupling(Scalar pitch, Handedness hand = Handedness::right) noexcept
      : pitch_(pitch), hand_(hand), valid_(pitch > Scalar(0) && pitch - pitch == Scalar(0)) {}

  /// False when the pitch is not finite and > 0.
  bool valid() const noexcept { return valid_; }
  /// Thread pitch [m per revolution].
  Scalar pitch() const noexcept { return pitch_; }
  /// Thread hand (sign of theta_dot_for).
  Handedness handedness() const noexcept { return hand_; }
  /// Eq 18: spin rate [rad/s] (magnitude) for a feed speed v [m/s]: w = 2 pi v / P.
  Scalar spin_rate(Scalar feed_speed) const noexcept { return valid_ ? two_pi() * feed_speed / pitch_ : Scalar(0); }
  /// Inverse of eq 18: feed speed [m/s] for a spin rate w [rad/s]: v = w P / (2 pi).
  Scalar feed_speed(Scalar spin_rate) const noexcept { return valid_ ? spin_rate * pitch_ / two_pi() : Scalar(0); }
  /// Turns for a feed distance [m]: d / P.
  Scalar turns(Scalar feed_distance) const noexcept { return valid_ ? feed_distance / pitch_ : Scalar(0); }
  /// Feed distance [m] for a number of turns.
  Scalar feed_distance(Scalar turns) const noexcept { return valid_ ? turns * pitch_ : Scalar(0); }
  /// Signed spin about the bolt axis that matches an axial rate of the nut along it (r_z_dot) [rad/s].
  Scalar theta_dot_for(Scalar r_z_dot) const noexcept {
    return valid_ ? Scalar(static_cast<int>(hand_)) * two_pi() / pitch_ * r_z_dot : Scalar(0);
  }

 private:
  static constexpr Scalar two_pi() noexcept { return Scalar(2 * 3.14159265358979323846); }
  Scalar pitch_;
  Handedness hand_;
  bool valid_;
};

/// The Stage-4 screw-in: the nut advances `feed_distance` along the bolt axis at `feed_speed` while it spins as
/// eq 18 demands, optionally with linear speed ramps of `ramp_time` at both ends (0 = the paper's uniform motion,
/// whose start and stop are velocity steps). grasp(t) gives (r, theta) and their first and second derivatives for
/// slave_velocity / slave_acceleration; the master's own feed along its tool axis is master_feed_speed(t).
/// Stops when the feed is done (the paper's timer): after duration() the grasp is held constant.
template <typename Scalar>
class ScrewFeedProfile {
 public:
  /// coupling: eq 18; start: grasp at t = 0 (r, theta in T2); feed_distance [m] >= 0; feed_speed [m/s] > 0;
  /// ramp_time [s] >= 0. Check valid(): malformed arguments give a profile that holds the start grasp.
  ScrewFeedProfile(const ScrewCoupling<Scalar>& coupling, const Grasp<Scalar>& start, Scalar feed_distance,
                   Scalar feed_speed, Scalar ramp_time = Scalar(0)) noexcept
      : coupling_(coupling), start_(start), distance_(feed_distance), speed_(feed_speed), ramp_(ramp_time) {
    const auto fin = [](Scalar x) { return x - x == Scalar(0); };
    valid_ = coupling.valid() && start.finite() && fin(feed_distance) && feed_distance >= Scalar(0) &&
             fin(feed_speed) && feed_speed > Scalar(0) && fin(ramp_time) && ramp_time >= Scalar(0);
    if (!valid_) {  // no motion: the grasp stays at the start (or at zero when the start is not finite)
      if (!start.finite()) start_ = Grasp<Scalar>{};
      distance_ = speed_ = ramp_ = duration_ = Scalar(0);
      return;
    }
    // With ramps the cruise lasts distance / speed - ramp (the two half-ramps cover one ramp time at cruise speed).
    duration_ = speed_ > Scalar(0) ? distance_ / speed_ + ramp_ : Scalar(0);
    if (ramp_ > Scalar(0) && Scalar(2) * ramp_ > duration_) {  // too short for the ramps: triangular profile
      ramp_ = duration_ / Scalar(2);
    }
  }

  /// False when the coupling is invalid, the start grasp is not finite, feed_distance < 0, feed_speed <= 0 or a
  /// ramp_time < 0 (or any of them NaN/Inf). An invalid profile has duration 0 and holds the start grasp.
  bool valid() const noexcept { return valid_; }
  /// Total time [s] until the feed is done.
  Scalar duration() const noexcept { return duration_; }
  /// True from duration() on.
  bool done(Scalar t) const noexcept { return t >= duration_; }
  /// Distance fed [m] by time t.
  Scalar fed(Scalar t) const noexcept {
    if (t <= Scalar(0)) return Scalar(0);
    if (t >= duration_) return distance_;
    const Scalar a = ramp_ > Scalar(0) ? speed_ / ramp_ : Scalar(0);
    if (ramp_ > Scalar(0) && t < ramp_) return Scalar(0.5) * a * t * t;
    if (ramp_ > Scalar(0) && t > duration_ - ramp_) {
      const Scalar u = duration_ - t;
      return distance_ - Scalar(0.5) * a * u * u;
    }
    return speed_ * (t - Scalar(0.5) * ramp_);
  }
  /// Feed speed [m/s] at t (the master's linear speed along its tool axis).
  /// The motion starts at t = 0 and stops at duration(): the speed is that of [t, t + dt) for a sampled controller.
  Scalar master_feed_speed(Scalar t) const noexcept {
    if (t < Scalar(0) || t >= duration_) return Scalar(0);
    if (ramp_ > Scalar(0) && t < ramp_) return speed_ * t / ramp_;
    if (ramp_ > Scalar(0) && t > duration_ - ramp_) return speed_ * (duration_ - t) / ramp_;
    return speed_;
  }
  /// Feed acceleration [m/s^2] at t (non-zero only on the ramps).
  Scalar feed_acceleration(Scalar t) const noexcept {
    if (ramp_ <= Scalar(0) || t < Scalar(0) || t >= duration_) return Scalar(0);
    if (t < ramp_) return speed_ / ramp_;
    if (t >= duration_ - ramp_) return -speed_ / ramp_;  // intervals closed on the left, like the speed
    return Scalar(0);
  }
  /// Grasp at time t: r = start.r - fed(t) z, theta = start.theta + theta_dot_for(-fed(t)) (eq 18 at every t).
  Grasp<Scalar> grasp(Scalar t) const noexcept {
    Grasp<Scalar> g = start_;
    const Eigen::Matrix<Scalar, 3, 1> z = Eigen::Matrix<Scalar, 3, 1>::UnitZ();
    const Scalar d = fed(t), v = master_feed_speed(t), a = feed_acceleration(t);
    g.r = start_.r - d * z;
    g.r_dot = -v * z;
    g.r_ddot = -a * z;
    g.theta = start_.theta + coupling_.theta_dot_for(-d);
    g.theta_dot = coupling_.theta_dot_for(-v);
    g.theta_ddot = coupling_.theta_dot_for(-a);
    return g;
  }
  /// The coupling (eq 18) the profile follows.
  const ScrewCoupling<Scalar>& coupling() const noexcept { return coupling_; }

 private:
  ScrewCoupling<Scalar> coupling_;
  Grasp<Scalar> start_;
  Scalar distance_, speed_, ramp_, duration_{0};
  bool valid_{false};
};

}  // namespace coopkin
