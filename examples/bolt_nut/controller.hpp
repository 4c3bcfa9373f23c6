// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file controller.hpp
/// The tri-layered controller and its one tick. Everything the program does with the arms, in every stage, is a
/// sequence of tick() calls:
///
///     plan sample -> cooperation layer -> servo write -> servo read -> tracker (adjustment layer) -> log
///
/// and then the world runs for one period (the simulated plant advances; on a real bus the tick waits for the
/// period to end).

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "adjustment.hpp"
#include "cooperation.hpp"
#include "master_plan.hpp"
#include "servo.hpp"
#include "world.hpp"

namespace bolt_nut {

/// One logged tick.
struct TickRecord {
  double t;                          ///< [s] end of the period
  int stage;                         ///< 0 registration, 1-5 the paper's stages
  Q qm, qs;                          ///< commanded joints for the end of the period [rad]
  Q qm_read, qs_read;                ///< joints the modules reported in their acknowledgements [rad]
  Vec3 master_marker, slave_marker;  ///< marker 0 of each tool, tracker registered into the base frame [m]
  double misalignment;               ///< measured this tick [m], NaN when a tool was not visible
  double true_misalignment;          ///< the plant's oracle [m]
  double residual;    ///< closed-chain residual (controller's model) of the cooperation layer's commands: the
                      ///< plan's master, before the adjustment layer's correction, and the slave; NaN when
                      ///< the arms are not cooperating [m or rad]
  double solve_time;  ///< the cooperation layer's solve [s], NaN when not cooperating
  bool cooperative;   ///< the cooperation layer solved the slave this tick (grasp is set)
  Pose3 grasp;        ///< T2_T_T1 the solve held at the end of the period (the viewer's grasp frame)
};

class Controller {
 public:
  /// What stopped the controller.
  enum class Failure { none, plan, solve, servo, adjustment };

  /// The layers over the hardware's interfaces: the CAN bus (the simulated plant's, or SocketCAN) and the tracker;
  /// `world` is told when a period has passed (and logs the simulation's truth). With `paced` (a real bus) each
  /// tick lasts one period of wall-clock time; a tick that overruns its period is counted (overruns()).
  Controller(const Scenario& s, const CooperationLayer::Pair& nominal, pc::CanBus& bus, ot::MarkerSource& tracker,
             World& world, bool paced)
      : s_(s),
        world_(world),
        paced_(paced),
        servo_(bus, s),
        cooperation_(nominal, s.gains),
        adjustment_(tracker, nominal.master(), s),
        plan_(nominal.master(), nominal.slave(), s),
        qm_(s.home),
        qs_(s.home) {}

  /// Home the modules, wait until they are homed and still, and start from the positions they report.
  bool start() {
    if (!servo_.start(paced_, paced_ ? 6000 : 10)) return fail(Failure::servo, servo_.error());
    qm_ = servo_.master_q();
    qs_ = servo_.slave_q();
    next_ = std::chrono::steady_clock::now();
    return true;
  }

  /// One control period of `stage`. False (error() says why) when the plan, the slave solve, the CAN bus or a module
  /// failed; nothing more is commanded then.
  bool tick(const PlanSample& sample, int stage) {
    if (!sample.ok()) return fail(Failure::plan, "plan: " + sample.error);
    // cooperation layer: the slave from the master's state at the start of the period
    double solve = std::nan("");
    Q qs = sample.slave_next;
    if (sample.cooperative) {
      const SolveReport r = cooperation_.update(sample.master, sample.grasp, s_.dt);
      solve = cooperation_.solve_time();
      if (!r.ok()) return fail(Failure::solve, "slave solve " + r.text());
      qs = cooperation_.slave();
    }
    const Q qm = sample.master_next + adjustment_.correction();
    qm_plan_ = sample.master_next;
    // servo layer
    if (!servo_.write(qm, qs) || !servo_.read()) return fail(Failure::servo, servo_.error());
    // adjustment layer: the tracker's newest frame; during a closed-loop feed it corrects the master
    const Measurement m = adjustment_.observe(t_);
    if (closed_loop_ && !adjustment_.correct(m, sample.master_next))
      return fail(Failure::adjustment, "the closed-loop feed correction's RMRC step was not usable");
    qm_ = qm;
    qs_ = qs;
    // log
    log_.push_back({t_ + s_.dt, stage, qm, qs, servo_.master_q(), servo_.slave_q(), m.master_marker, m.slave_marker,
                    m.misalignment, world_.true_misalignment(),
                    sample.cooperative
                        ? coopkin::constraint_residual(cooperation_.pair(), coopkin::ArmState(sample.master_next),
                                                       coopkin::ArmState(qs), sample.grasp_next)
                              .norm()
                        : std::nan(""),
                    solve, sample.cooperative, sample.grasp_next.pose()});
    // the world runs for one period
    world_.period_elapsed(s_.dt, servo_.master_q(), servo_.slave_q());
    if (paced_) {
      next_ += std::chrono::microseconds(static_cast<long>(s_.dt * 1e6));
      if (std::chrono::steady_clock::now() > next_) ++overruns_;
      std::this_thread::sleep_until(next_);
    }
    t_ += s_.dt;
    return true;
  }

  /// Run the plan's current segment to its end, tick by tick.
  bool run_segment(int stage) {
    const int n = plan_.ticks();
    if (n < 0) return fail(Failure::plan, plan_.error());
    for (int k = 0; k < n; ++k)
      if (!tick(plan_.sample(k), stage)) return false;
    return true;
  }
  /// Both arms to (qm, qs) in joint space (at least T seconds, stretched to the limits).
  bool move(const Q& qm, const Q& qs, double T, int stage) {
    plan_.joint_move(qm_, qs_, qm, qs, T);
    return run_segment(stage);
  }
  /// Both arms hold for T seconds.
  bool hold(double T, int stage) {
    plan_.hold(qm_, qs_, T);
    return run_segment(stage);
  }
  /// Hold until `frames` new tracker frames were averaged (at most 4 x the time they need plus one second): their
  /// average (AdjustmentLayer::end_average).
  ot::MarkerFrame average_frames(int frames, int stage) {
    adjustment_.begin_average();
    plan_.hold(qm_, qs_, 0.0);
    const int max_ticks = checked_ticks(4.0 * frames / s_.tracker_rate + 1.0, s_.dt);
    for (int k = 0; k < max_ticks && adjustment_.averaged_frames() < frames; ++k)
      if (!tick(plan_.sample(0), stage)) break;
    return adjustment_.end_average();
  }
  /// The tool poses measured from the average of `frames` new tracker frames while the arms hold.
  Measurement measure_averaged(int frames, int stage) { return adjustment_.measure(average_frames(frames, stage)); }

  MasterPlan& plan() { return plan_; }
  CooperationLayer& cooperation() { return cooperation_; }
  AdjustmentLayer& adjustment() { return adjustment_; }
  const ServoLayer& servo() const { return servo_; }
  /// The closed-loop feed: the adjustment layer corrects the master on every new tracker frame.
  void set_closed_loop(bool on) { closed_loop_ = on; }
  /// End a closed-loop feed: the master's last command (which includes the correction) is where the next segment
  /// starts, and the correction is cleared.
  void keep_correction() {
    closed_loop_ = false;
    adjustment_.reset_correction();
  }

  const Q& master_command() const { return qm_; }
  /// The plan's master command of the last tick (without the adjustment layer's correction).
  const Q& plan_master_command() const { return qm_plan_; }
  const Q& slave_command() const { return qs_; }
  double time() const { return t_; }
  const std::vector<TickRecord>& log() const { return log_; }
  const std::string& error() const { return error_; }
  Failure failure() const { return failure_; }
  /// Paced ticks that ended after their period had already passed.
  long overruns() const { return overruns_; }

 private:
  bool fail(Failure f, const std::string& e) {
    if (error_.empty()) error_ = e, failure_ = f;
    return false;
  }

  const Scenario& s_;
  World& world_;
  bool paced_;
  ServoLayer servo_;
  CooperationLayer cooperation_;
  AdjustmentLayer adjustment_;
  MasterPlan plan_;
  Q qm_, qs_, qm_plan_ = Q::Zero();
  double t_ = 0;
  bool closed_loop_ = false;
  std::chrono::steady_clock::time_point next_;
  std::vector<TickRecord> log_;
  std::string error_;
  Failure failure_ = Failure::none;
  long overruns_ = 0;
};

}  // namespace bolt_nut
