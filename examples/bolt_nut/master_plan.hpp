// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file master_plan.hpp
/// The master's plan, stage by stage, sampled once per tick. A Cartesian segment (the Stage-2 approach, the Stage-4
/// feed) solves the master IK once per tick (powercube_ik_nearest, nearest to the previous sample) and its joint
/// rates from the tool twist and acceleration (J qdot = V, J qddot = A - Jdot qdot); every status is checked and a
/// failed sample says why (an IK without an in-limit solution, a singular Jacobian, a joint rate beyond the master's
/// speed or acceleration limits). A joint segment (Stage 1 and 5 moves, holds) interpolates both arms in joint space.
///
/// Tick k of a segment samples the plan at t = k dt (the state the cooperation layer solves from) and commands the
/// state at t + dt (the master's joints for the end of the period: exact for a joint segment, second-order Taylor
/// q + qdot dt + qddot dt^2 / 2 for a Cartesian one, as the slave is integrated).

#include <algorithm>
#include <string>

#include "coopkin/models/powercube.hpp"
#include "scenario.hpp"
#include "text.hpp"

namespace bolt_nut {

/// One tick's worth of plan.
struct PlanSample {
  coopkin::ArmState<double, 6> master;  ///< master q, qdot, qddot at the start of the period
  Q master_next = Q::Zero();            ///< master command for the end of the period [rad]
  bool cooperative = false;             ///< the slave is solved from the master (cooperation layer)
  coopkin::Grasp<double> grasp;         ///< at the start of the period (cooperative)
  coopkin::Grasp<double> grasp_next;    ///< at the end of the period (the logged closed-chain residual)
  Q slave_next = Q::Zero();             ///< not cooperative: the slave's command for the end of the period [rad]
  std::string error;                    ///< empty when the sample is usable
  bool ok() const { return error.empty(); }
};

/// Tool pose with the bolt/nut axis (tool z) along dir * y and tool x along dir * x (base frame).
inline Pose3 facing(const Vec3& p, double dir) {
  Pose3 T = Pose3::Identity();
  T.linear().col(0) = Vec3(dir, 0, 0);
  T.linear().col(2) = Vec3(0, dir, 0);
  T.linear().col(1) = T.linear().col(2).cross(T.linear().col(0));
  T.translation() = p;
  return T;
}

/// Quintic time scaling s(u) on u in [0, 1] with zero speed and acceleration at both ends, and its derivatives
/// with respect to time for a segment of T seconds.
struct Quintic {
  double s, sd, sdd;
  static Quintic at(double t, double T) {
    const double u = std::clamp(t / T, 0.0, 1.0);
    if (u <= 0 || u >= 1) return {u >= 1 ? 1.0 : 0.0, 0, 0};
    return {u * u * u * (10 - 15 * u + 6 * u * u), 30 * u * u * (1 - u) * (1 - u) / T,
            60 * u * (1 - u) * (1 - 2 * u) / (T * T)};
  }
};

class MasterPlan {
 public:
  MasterPlan(const coopkin::Chain<double, 6>& master, const coopkin::Chain<double, 6>& slave, const Scenario& s)
      : arm_(master), slave_(slave), s_(s) {}

  // ---- segments
  // ------------------------------------------------------------------------------------------------------
  /// Both arms from where they are commanded to (qm1, qs1), quintic; T is stretched so that the peak speed
  /// (1.875 d / T) and acceleration (5.774 d / T^2) stay within speed_margin of every joint's limits.
  void joint_move(const Q& qm0, const Q& qs0, const Q& qm1, const Q& qs1, double T) {
    for (int i = 0; i < 6; ++i)
      for (int arm = 0; arm < 2; ++arm) {
        const auto& l = (arm == 0 ? arm_ : slave_).joint(i).limits();
        const double d = arm == 0 ? std::fabs(qm1(i) - qm0(i)) : std::fabs(qs1(i) - qs0(i));
        T = std::max(T, 1.875 * d / (s_.speed_margin * l.velocity));
        T = std::max(T, std::sqrt(5.774 * d / (s_.speed_margin * l.acceleration)));
      }
    seg_ = Segment::joint;
    qm0_ = qm0, qs0_ = qs0, qm1_ = qm1, qs1_ = qs1;
    T_ = T;
  }
  /// Both arms hold for T seconds.
  void hold(const Q& qm, const Q& qs, double T) { joint_move(qm, qs, qm, qs, 0.0), T_ = T; }
  /// Stage 2: the bolt moves approach_distance along +y (quintic) while the gap closes from start_gap to engage_gap.
  void approach(const Q& qm_start) {
    seg_ = Segment::approach;
    q_prev_ = qm_start;
    T_ = s_.approach_time;
  }
  /// Stage 4: the bolt moves `feed` along its axis with the profile's speed, the grasp follows eq 18.
  /// False (error() says why) when the profile is invalid or lasts longer than the longest stage.
  bool feed(const Q& qm_start, const coopkin::ScrewFeedProfile<double>& profile) {
    seg_ = Segment::feed;
    q_prev_ = qm_start;
    bolt0_ = coopkin::forward_kinematics(arm_, qm_start);
    feed_ = profile;
    T_ = profile.duration();
    if (!coopkin::usable(profile.status()))
      return fail(std::string("the feed profile is ") + to_string(profile.status()));
    return true;
  }
  /// Ticks of the current segment, -1 when it lasts longer than the longest stage (error() says so).
  int ticks() {
    const int n = checked_ticks(T_, s_.dt);
    if (n < 0) fail(fmt("a segment of %g s is longer than the longest stage", T_) + fmt(" (%.0f s)", kMaxStageSeconds));
    return n;
  }
  double duration() const { return T_; }

  /// Tick k of the current segment.
  PlanSample sample(int k) {
    const double t = k * s_.dt, dt = s_.dt;
    PlanSample p;
    if (seg_ == Segment::joint) {
      const auto at = [&](double tt, const Q& a, const Q& b) {
        const Quintic u = Quintic::at(tt, T_);
        return coopkin::ArmState<double, 6>(Q(a + u.s * (b - a)), Q(u.sd * (b - a)), Q(u.sdd * (b - a)));
      };
      const double Tm = std::max(T_, 1e-12);  // a hold (T = 0 move stretched to nothing) is at its end at once
      p.master = at(t, qm0_, qm1_);
      p.master_next = at(std::min(t + dt, Tm), qm0_, qm1_).q;
      p.slave_next = at(std::min(t + dt, Tm), qs0_, qs1_).q;
      if (T_ <= 0) p.master_next = qm1_, p.slave_next = qs1_;
      return p;
    }
    p.cooperative = true;
    Pose3 T;
    Vec6 V = Vec6::Zero(), A = Vec6::Zero();
    if (seg_ == Segment::approach) {
      const Quintic u = Quintic::at(t, T_), un = Quintic::at(t + dt, T_);
      T = facing(s_.bolt_start + Vec3(0, s_.approach_distance * u.s, 0), 1.0);
      V(1) = s_.approach_distance * u.sd;
      A(1) = s_.approach_distance * u.sdd;
      p.grasp = approach_grasp(u);
      p.grasp_next = approach_grasp(un);
    } else {
      const Vec3 axis = bolt0_.linear().col(2);
      T = bolt0_;
      T.translation() += feed_.fed(t) * axis;
      V.head<3>() = feed_.master_feed_speed(t) * axis;
      A.head<3>() = feed_.feed_acceleration(t) * axis;
      p.grasp = feed_.grasp(t);
      p.grasp_next = feed_.grasp(t + dt);
    }
    const auto ik = coopkin::models::powercube_ik_nearest(arm_, T, q_prev_);
    if (!ik.ok()) {
      p.error = fmt("master IK at t = %.3f s of the segment: ", t) + to_string(ik.status);
      return p;
    }
    const auto J = coopkin::jacobian(arm_, ik.q);
    const Eigen::PartialPivLU<Eigen::Matrix<double, 6, 6>> lu(J);
    if (!(lu.rcond() > 1e-9)) {
      p.error = fmt("master Jacobian singular at t = %.3f s of the segment", t) + fmt(" (rcond %.1e)", lu.rcond());
      return p;
    }
    const Q qd = lu.solve(V);
    const Q qdd = lu.solve(Vec6(A - coopkin::jacobian_dot_times_qdot(arm_, ik.q, qd)));
    for (int i = 0; i < 6; ++i) {  // the plan must be one the master can follow
      const auto& l = arm_.joint(i).limits();
      if (!(std::fabs(qd(i)) <= l.velocity) || !(std::fabs(qdd(i)) <= l.acceleration)) {
        p.error = fmt("the master's joint %.0f exceeds its ", i + 1.0) +
                  (std::fabs(qd(i)) <= l.velocity ? fmt("acceleration limit (%.3g rad/s^2)", l.acceleration)
                                                  : fmt("speed limit (%.3g rad/s)", l.velocity)) +
                  fmt(" at t = %.3f s of the segment", t);
        return p;
      }
    }
    p.master = coopkin::ArmState<double, 6>(ik.q, qd, qdd);
    p.master_next = ik.q + qd * dt + 0.5 * qdd * dt * dt;
    q_prev_ = ik.q;
    return p;
  }
  /// The first failure (a segment too long, an invalid profile), empty if none.
  const std::string& error() const { return error_; }

 private:
  enum class Segment { joint, approach, feed };
  coopkin::Grasp<double> approach_grasp(const Quintic& u) const {
    coopkin::Grasp<double> g;
    g.r = Vec3(0, 0, s_.start_gap - s_.gap_travel() * u.s);
    g.r_dot = Vec3(0, 0, -s_.gap_travel() * u.sd);
    g.r_ddot = Vec3(0, 0, -s_.gap_travel() * u.sdd);
    return g;
  }
  bool fail(const std::string& e) {
    if (error_.empty()) error_ = e;
    return false;
  }

  coopkin::Chain<double, 6> arm_, slave_;
  const Scenario& s_;
  Segment seg_ = Segment::joint;
  Q qm0_ = Q::Zero(), qs0_ = Q::Zero(), qm1_ = Q::Zero(), qs1_ = Q::Zero(), q_prev_ = Q::Zero();
  double T_ = 0;
  Pose3 bolt0_ = Pose3::Identity();
  coopkin::ScrewFeedProfile<double> feed_{coopkin::ScrewCoupling<double>(0.002), coopkin::Grasp<double>(), 0.0, 1.0};
  std::string error_;
};

}  // namespace bolt_nut
