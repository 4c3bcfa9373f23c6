// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file screw.hpp
/// Pitch-matched screw coupling (eqs 16-18) and the Stage-4 feed profile of the bolt-nut assembly.
///
/// Eq 16 P = v T and eq 17 w = 2 pi / T give eq 18 w = 2 pi v / P: while the nut turns once the bolt advances one
/// pitch. The profile follows eq 18, not the paper's quoted Stage-4 rate (docs/math.md, erratum 11).
///
/// Frames and signs: the bolt axis is the master tool's z axis (T2), the nut sits at r = (0, 0, gap) in T2 and
/// approaches (r_z decreases at the feed speed) while it turns by theta about Z_T2. A right-hand thread is a
/// right-handed screw motion of the nut relative to the bolt: theta_dot = (2 pi / P) * r_z_dot, i.e. negative while
/// the nut advances; a left-hand thread flips the sign.

#include <cmath>

#include "detail/so3.hpp"
#include "grasp.hpp"
#include "status.hpp"
#include "types.hpp"

namespace coopkin {

/// Thread hand of the bolt: right (the usual metric thread) or left.
enum class Handedness : signed char { right = 1, left = -1 };

template <typename Scalar>
/// Eqs 16-18: the pitch-matched spin of the nut for a feed along the bolt axis.
class ScrewCoupling {
 public:
  /// pitch [m per revolution]: finite, > 0, and large enough that 1 / pitch and 2 pi / pitch are finite (a
  /// denormal pitch such as 1e-310 m is refused). Any other value makes the coupling invalid: valid() is false,
  /// status() says why and every rate below is 0, so an invalid coupling commands no motion. No exceptions.
  explicit ScrewCoupling(Scalar pitch, Handedness hand = Handedness::right) noexcept
      : pitch_(pitch), hand_(hand), status_(check(pitch, hand)), valid_(status_ == Status::ok) {}

  /// False when status() is not ok.
  bool valid() const noexcept { return valid_; }
  /// ok; non_finite_input (pitch NaN or Inf); invalid_input (pitch <= 0, so small that 2 pi / pitch overflows,
  /// or a handedness other than right/left).
  Status status() const noexcept { return status_; }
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
  /// (An evaluation: finite for a valid coupling unless |r_z_dot| * 2 pi / P itself overflows.)
  Scalar theta_dot_for(Scalar r_z_dot) const noexcept {
    return valid_ ? Scalar(static_cast<int>(hand_)) * two_pi() / pitch_ * r_z_dot : Scalar(0);
  }

 private:
  static constexpr Scalar two_pi() noexcept { return Scalar(2) * pi<Scalar>; }
  static Status check(Scalar pitch, Handedness hand) noexcept {
    const auto fin = [](Scalar x) { return x - x == Scalar(0); };
    if (!fin(pitch)) return Status::non_finite_input;
    if (!(pitch > Scalar(0)) || !fin(Scalar(1) / pitch) || !fin(two_pi() / pitch)) return Status::invalid_input;
    if (hand != Handedness::right && hand != Handedness::left) return Status::invalid_input;
    return Status::ok;
  }
  Scalar pitch_;
  Handedness hand_;
  Status status_;
  bool valid_;
};

/// The Stage-4 screw-in: the nut advances `feed_distance` along the bolt axis at `feed_speed` while it spins as
/// eq 18 demands, optionally with linear speed ramps at both ends (ramp_time 0 = the paper's uniform motion, whose
/// start and stop are velocity steps). The ramps accelerate at a = feed_speed / ramp_time:
/// - trapezoidal (feed_distance >= feed_speed * ramp_time): ramp up for ramp_time, cruise at feed_speed, ramp down;
///   duration = feed_distance / feed_speed + ramp_time.
/// - triangular (feed_distance < feed_speed * ramp_time, the ramps would overlap): same acceleration a, peak speed
///   v_peak = sqrt(a * feed_distance) = sqrt(feed_distance * feed_speed / ramp_time) < feed_speed, reached at
///   t_peak = feed_distance / v_peak; duration = 2 t_peak. (feed_distance 0: duration 0, no motion.)
/// fed(t) is continuous, non-decreasing, never above feed_distance and exactly feed_distance from duration() on.
/// grasp(t) gives (r, theta) and their first and second derivatives for slave_velocity / slave_acceleration
/// (cooperation.hpp: this header does not include the solves); the
/// master's own feed along its tool axis is master_feed_speed(t). Stops when the feed is done (the paper's timer):
/// after duration() the grasp is held constant.
template <typename Scalar>
class ScrewFeedProfile {
 public:
  /// coupling: eq 18; start: grasp at t = 0 (r, theta in T2); feed_distance [m] finite >= 0; feed_speed [m/s]
  /// finite > 0; ramp_time [s] finite >= 0; and the profile must be representable: duration, peak acceleration
  /// and the spin (theta, theta_dot, theta_ddot of eq 18) at the end of the feed finite. Check valid() / status():
  /// malformed arguments give a profile that holds the start grasp (the default grasp when the start is not
  /// valid()).
  ScrewFeedProfile(const ScrewCoupling<Scalar>& coupling, const Grasp<Scalar>& start, Scalar feed_distance,
                   Scalar feed_speed, Scalar ramp_time = Scalar(0)) noexcept
      : coupling_(coupling), start_(start), distance_(feed_distance), speed_(feed_speed), ramp_(ramp_time) {
    using std::sqrt;
    const auto fin = [](Scalar x) { return x - x == Scalar(0); };
    if (!coupling.valid())
      status_ = coupling.status();
    else if (!start.finite() || !fin(feed_distance) || !fin(feed_speed) || !fin(ramp_time))
      status_ = Status::non_finite_input;
    else if (!start.valid() || !(feed_distance >= Scalar(0)) || !(feed_speed > Scalar(0)) || !(ramp_time >= Scalar(0)))
      status_ = Status::invalid_input;
    else
      status_ = Status::ok;
    if (status_ == Status::ok) {
      const Scalar cruise_time = distance_ / speed_;  // uniform motion's duration
      if (ramp_ > Scalar(0) && distance_ < speed_ * ramp_) {
        // Triangular: t_peak = sqrt(d T / v) (factors taken apart against overflow), v_peak = d / t_peak <= v.
        ramp_ = sqrt(cruise_time) * sqrt(ramp_);
        speed_ = ramp_ > Scalar(0) ? distance_ / ramp_ : Scalar(0);
        if (speed_ > feed_speed) speed_ = feed_speed;  // rounding
        duration_ = Scalar(2) * ramp_;
      } else {
        duration_ = cruise_time + ramp_;
      }
      // Phase boundary values of fed(t): each phase is clamped into its own range so that fed(t) is monotone
      // across the boundaries too (rounding cannot make it step back).
      fed_ramp_ = Scalar(0.5) * speed_ * ramp_;
      if (fed_ramp_ > Scalar(0.5) * distance_) fed_ramp_ = Scalar(0.5) * distance_;
      const Scalar accel = ramp_ > Scalar(0) ? speed_ / ramp_ : Scalar(0);
      const Scalar end_spin = coupling_.theta_dot_for(-distance_);
      const Vector3<Scalar> end_r = start_.r - distance_ * start_.spin_axis;
      if (!fin(duration_) || !fin(cruise_time) || !fin(accel) || !fin(start_.theta + end_spin) ||
          !detail::all_finite(end_r) || !fin(coupling_.theta_dot_for(speed_)) || !fin(coupling_.theta_dot_for(accel)))
        status_ = Status::invalid_input;  // the profile overflows
    }
    valid_ = status_ == Status::ok;
    if (!valid_) {  // no motion: the grasp stays at the start (or the default grasp when the start is not valid)
      if (!start.valid()) start_ = Grasp<Scalar>{};
      distance_ = speed_ = ramp_ = duration_ = fed_ramp_ = Scalar(0);
    }
  }

  /// False when status() is not ok.
  bool valid() const noexcept { return valid_; }
  /// ok; the coupling's status when it is invalid; non_finite_input (start grasp, feed_distance, feed_speed or
  /// ramp_time NaN/Inf); invalid_input (start grasp not valid(), feed_distance < 0, feed_speed <= 0, ramp_time < 0,
  /// or a profile whose duration, acceleration or spin overflows). An invalid profile has duration 0 and holds the
  /// start grasp.
  Status status() const noexcept { return status_; }
  /// Total time [s] until the feed is done.
  Scalar duration() const noexcept { return duration_; }
  /// Largest feed speed reached [m/s]: feed_speed, or v_peak of a triangular profile (0 when invalid).
  Scalar peak_speed() const noexcept { return speed_; }
  /// Length of each ramp [s]: ramp_time, or t_peak of a triangular profile.
  Scalar ramp_duration() const noexcept { return ramp_; }
  /// True from duration() on.
  bool done(Scalar t) const noexcept { return t >= duration_; }
  /// Distance fed [m] by time t: continuous, non-decreasing, in [0, feed_distance], feed_distance from duration()
  /// on (0 for t <= 0 or NaN).
  Scalar fed(Scalar t) const noexcept {
    if (!(t > Scalar(0))) return Scalar(0);
    if (t >= duration_) return distance_;
    const Scalar hi_ramp = distance_ - fed_ramp_;  // fed at the start of the ramp down
    if (ramp_ > Scalar(0) && t < ramp_) {
      // 0.5 a t^2 = 0.5 (v t) (t / T): no intermediate overflows or underflows to 0 when v t is representable.
      return clamp(Scalar(0.5) * (speed_ * t) * (t / ramp_), Scalar(0), fed_ramp_);
    }
    if (ramp_ > Scalar(0) && t > duration_ - ramp_) {
      const Scalar u = duration_ - t;
      return clamp(distance_ - Scalar(0.5) * (speed_ * u) * (u / ramp_), hi_ramp, distance_);
    }
    return clamp(speed_ * (t - Scalar(0.5) * ramp_), fed_ramp_, hi_ramp);
  }
  /// Feed speed [m/s] at t (the master's linear speed along its tool axis), in [0, peak_speed()].
  /// The motion starts at t = 0 and stops at duration(): the speed is that of [t, t + dt) for a sampled controller.
  Scalar master_feed_speed(Scalar t) const noexcept {
    if (!(t >= Scalar(0)) || t >= duration_) return Scalar(0);
    if (ramp_ > Scalar(0) && t < ramp_) return speed_ * (t / ramp_);
    if (ramp_ > Scalar(0) && t > duration_ - ramp_) return speed_ * ((duration_ - t) / ramp_);
    return speed_;
  }
  /// Feed acceleration [m/s^2] at t (non-zero only on the ramps: +-peak_speed() / ramp_duration()).
  Scalar feed_acceleration(Scalar t) const noexcept {
    if (ramp_ <= Scalar(0) || !(t >= Scalar(0)) || t >= duration_) return Scalar(0);
    if (t < ramp_) return speed_ / ramp_;
    if (t >= duration_ - ramp_) return -speed_ / ramp_;  // intervals closed on the left, like the speed
    return Scalar(0);
  }
  /// Grasp at time t: r = start.r - fed(t) a, theta = start.theta + theta_dot_for(-fed(t)) (eq 18 at every t), with
  /// a = start.spin_axis the screw axis in T2 (Z_T2 by default, as in the paper).
  Grasp<Scalar> grasp(Scalar t) const noexcept {
    Grasp<Scalar> g = start_;
    const Vector3<Scalar> z = start_.spin_axis;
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
  static Scalar clamp(Scalar x, Scalar lo, Scalar hi) noexcept { return x < lo ? lo : (x > hi ? hi : x); }
  ScrewCoupling<Scalar> coupling_;
  Grasp<Scalar> start_;
  Scalar distance_, speed_, ramp_, duration_{0}, fed_ramp_{0};
  Status status_{Status::invalid_input};
  bool valid_{false};
};

}  // namespace coopkin
