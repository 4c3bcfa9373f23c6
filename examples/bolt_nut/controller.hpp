// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file controller.hpp
/// The tri-layered controller (paper Section 3) as one real-time call, update(measurement, period) -> command:
///
///     tracker frame -> adjustment layer: tool poses, eq 19's misalignment
///     plan sample   -> cooperation layer: the slave from the master (slave_rates, eqs 11-13)
///                   -> command: the plan's master plus the adjustment layer's correction, and the slave, for the
///                      servo layer to stream
///     closed-loop feed: the adjustment layer's correction for the next period (an RMRC step, eqs 14-15)
///
/// The controller holds no hardware, does no I/O and allocates nothing in update(): the runner (runner.hpp) reads
/// the tracker, calls update, streams the command to the modules, logs and paces. Between segments, not in real
/// time, the stages plan the next segment with a begin_* call.

#include <cmath>
#include <string>

#include "adjustment_layer.hpp"
#include "cooperation_layer.hpp"
#include "master_plan.hpp"

namespace bolt_nut {

/// What stopped a run: the controller (plan, solve, adjustment) or the runner (servo, log).
enum class Failure { none, plan, solve, servo, adjustment, log };

/// The input of one update: what the runner read from the tracker at the start of the period.
struct Measurement {
  bool frame = false;         ///< the tracker had a frame (MarkerSource::latest)
  ot::MarkerFrame markers{};  ///< its newest frame, tracker coordinates [m]
};

/// The output of one update: the joint commands for the servo layer, and what the layers saw and did (for the log).
struct Command {
  bool ok = false;                   ///< false: nothing may be commanded, Controller::error() says why
  Q qm = Q::Zero(), qs = Q::Zero();  ///< master and slave joints for the end of the period [rad]
  ToolPoses tools;                   ///< this period's tracker frame, measured in the master base frame
  bool new_frame = false;            ///< that frame had not been seen before
  bool cooperative = false;          ///< the cooperation layer solved the slave this period
  double residual = std::nan("");    ///< closed-chain residual of the plan's master and the slave [m or rad]
  double solve_time = std::nan("");  ///< the cooperation layer's solve [s]
  Pose3 grasp = Pose3::Identity();   ///< T2_T_T1 the solve holds at the end of the period
};

class Controller {
 public:
  Controller(const Scenario& s, const CooperationLayer::Pair& nominal)
      : s_(s),
        cooperation_(nominal, s.gains),
        adjustment_(nominal.master(), s),
        plan_(nominal.master(), nominal.slave(), s),
        qm_(s.home),
        qs_(s.home) {}

  /// Where the modules reported they are before the first move: the first segment starts there [rad].
  void start(const Q& qm, const Q& qs) {
    qm_ = qm;
    qs_ = qs;
  }

  // ---- segments: planned between ticks --------------------------------------------------------------------------
  /// Both arms from their last commands to (qm, qs) in joint space, at least T s (stretched to the limits).
  /// Each begin_* returns the segment's ticks, or -1 when it cannot be run (error() says why).
  int begin_move(const Q& qm, const Q& qs, double T) {
    plan_.joint_move(qm_, qs_, qm, qs, T);
    return begin_segment();
  }
  /// Both arms hold their last commands for T s.
  int begin_hold(double T) {
    plan_.hold(qm_, qs_, T);
    return begin_segment();
  }
  /// Stage 2: the master approaches, the slave is solved from it (starting at rest at its last command).
  int begin_approach() {
    cooperation_.start(qs_);
    plan_.approach(qm_);
    return begin_segment();
  }
  /// Stage 4: the master feeds along `profile` from its last command, the slave turns the nut (eq 18); with
  /// `closed_loop` the adjustment layer corrects the master on every new tracker frame.
  int begin_feed(const coopkin::ScrewFeedProfile<double>& profile, bool closed_loop) {
    cooperation_.start(qs_);
    closed_loop_ = closed_loop;
    if (!plan_.feed(qm_, profile)) {
      fail(Failure::plan, plan_.error());
      return -1;
    }
    return begin_segment();
  }
  /// End a closed-loop feed: the master's last command (correction included) is where the next segment starts,
  /// and the correction is cleared.
  void keep_correction() {
    closed_loop_ = false;
    adjustment_.reset_correction();
  }

  // ---- the real-time call -------------------------------------------------------------------------------------------
  /// One control period of the current segment, from the tracker's frame at its start. `period` [s] must be the
  /// scenario's: the plan is sampled on its grid k * dt. No heap, no I/O; bounded work (one IK and one slave solve).
  /// The controller's state advances with the command it returns (the last commands, the closed-loop correction
  /// for the next period); a command the servo layer then fails to deliver stops the run.
  Command update(const Measurement& in, double period) {
    Command c;
    if (!(period == s_.dt)) return refuse(Failure::plan, "update: the period is not the plan's");
    // adjustment layer: the frame's tool poses (and the running average when one is open)
    c.tools = adjustment_.observe(in.frame, in.markers);
    c.new_frame = adjustment_.new_frame();
    // the plan at the start of the period
    const PlanSample sample = plan_.sample(k_++);
    if (!sample.ok()) return refuse(Failure::plan, "plan: " + sample.error);
    // cooperation layer: the slave from the master's state at the start of the period
    c.qs = sample.slave_next;
    c.cooperative = sample.cooperative;
    c.grasp = sample.grasp_next.pose();
    if (sample.cooperative) {
      const SolveReport r = cooperation_.update(sample.master, sample.grasp, period);
      c.solve_time = cooperation_.solve_time();
      if (!r.ok()) return refuse(Failure::solve, "slave solve " + r.text());
      c.qs = cooperation_.slave();
      c.residual = coopkin::constraint_residual(cooperation_.pair(), coopkin::ArmState(sample.master_next),
                                                coopkin::ArmState(c.qs), sample.grasp_next)
                       .norm();
    }
    c.qm = sample.master_next + adjustment_.correction();
    // adjustment layer: during a closed-loop feed, the correction for the next period
    if (closed_loop_ && !adjustment_.correct(c.tools, sample.master_next))
      return refuse(Failure::adjustment, "the closed-loop feed correction's RMRC step was not usable");
    qm_plan_ = sample.master_next;
    qm_ = c.qm;
    qs_ = c.qs;
    c.ok = true;
    return c;
  }

  MasterPlan& plan() { return plan_; }
  CooperationLayer& cooperation() { return cooperation_; }
  AdjustmentLayer& adjustment() { return adjustment_; }
  /// The last master command [rad] (with the adjustment layer's correction).
  const Q& master_command() const { return qm_; }
  /// The plan's master command of the last update (without the correction) [rad].
  const Q& plan_master_command() const { return qm_plan_; }
  /// The last slave command [rad].
  const Q& slave_command() const { return qs_; }
  const std::string& error() const { return error_; }
  Failure failure() const { return failure_; }

 private:
  int begin_segment() {
    k_ = 0;
    const int n = plan_.ticks();
    if (n < 0) fail(Failure::plan, plan_.error());
    return n;
  }
  void fail(Failure f, const std::string& e) {
    if (error_.empty()) error_ = e, failure_ = f;
  }
  /// A failed update (the message is built only then): no command.
  Command refuse(Failure f, const std::string& e) {
    fail(f, e);
    return Command{};
  }

  const Scenario& s_;
  CooperationLayer cooperation_;
  AdjustmentLayer adjustment_;
  MasterPlan plan_;
  Q qm_, qs_, qm_plan_ = Q::Zero();
  int k_ = 0;  ///< the next tick of the current segment
  bool closed_loop_ = false;
  std::string error_;
  Failure failure_ = Failure::none;
};

}  // namespace bolt_nut
