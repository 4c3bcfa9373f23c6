// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file runner.hpp
/// The loop around the controller: it owns the hardware's side (the servo layer on the CAN bus, the tracker), the
/// pacing and the log, and runs the stages' segments tick by tick. One tick, as a real-time loop runs it:
///
///     read:   the tracker's newest frame
///     update: Controller::update(measurement, period) -> command      (no heap, no I/O)
///     write:  the servo layer streams the command, collects the modules' acknowledgements
///     log:    one record into the preallocated log
///     wait:   the world runs for one period (the simulated plant advances; on a real bus, until the period ends)
///
/// No step of a tick allocates (tests/test_bolt_nut_layers.cpp counts it); only a failure builds a message.

#include <chrono>
#include <string>
#include <thread>

#include "controller.hpp"
#include "servo_layer.hpp"
#include "tick_log.hpp"
#include "world.hpp"

namespace bolt_nut {

class Runner {
 public:
  /// The controller `ctl` over the CAN bus (the simulated plant's, or SocketCAN) and the tracker; `world` is told
  /// when a period has passed (and logs the simulation's truth). With `paced` (a real bus) each tick lasts one
  /// period of wall-clock time, and a tick that overruns its period is counted (overruns()). The log holds at most
  /// `log_capacity` ticks, allocated here.
  Runner(const Scenario& s, Controller& ctl, pc::CanBus& bus, ot::MarkerSource& tracker, World& world, bool paced,
         std::size_t log_capacity)
      : s_(s), ctl_(ctl), servo_(bus, s), tracker_(tracker), world_(world), paced_(paced), log_(log_capacity) {}

  /// Home the modules, wait until they are homed and still, and start the controller where they report they are.
  /// False (error() says why) when the bus or a module failed, or the log could not be allocated.
  bool start() {
    if (!log_.allocated())
      return fail(Failure::log, "cannot allocate the log: " + std::to_string(log_.asked()) + " ticks of " +
                                    std::to_string(sizeof(TickRecord)) + " bytes");
    if (!servo_.start(paced_, paced_ ? 6000 : 10)) return fail(Failure::servo, servo_.error());
    ctl_.start(servo_.master_q(), servo_.slave_q());
    next_ = std::chrono::steady_clock::now();
    return true;
  }

  /// One control period of `stage`. False (error() says why) when the controller, the CAN bus or a module failed,
  /// or the log is full; nothing more is commanded then.
  bool tick(int stage) {
    // read
    Measurement in;
    in.frame = tracker_.latest(t_, in.markers);
    // update
    const Command c = ctl_.update(in, s_.dt);
    if (!c.ok) return fail(ctl_.failure(), ctl_.error());
    // write
    if (!servo_.write(c.qm, c.qs) || !servo_.read()) return fail(Failure::servo, servo_.error());
    // log
    if (!log_.push({t_ + s_.dt, stage, c.qm, c.qs, servo_.master_q(), servo_.slave_q(), c.tools.master_marker,
                    c.tools.slave_marker, c.tools.misalignment, world_.true_misalignment(), c.residual, c.solve_time,
                    c.cooperative, c.grasp}))
      return fail(Failure::log, "the log is full (" + std::to_string(log_.capacity()) + " ticks)");
    new_frame_ = c.new_frame;
    // wait
    world_.period_elapsed(s_.dt, servo_.master_q(), servo_.slave_q());
    if (paced_) {
      next_ += std::chrono::microseconds(static_cast<long>(s_.dt * 1e6));
      if (std::chrono::steady_clock::now() > next_) ++overruns_;
      std::this_thread::sleep_until(next_);
    }
    t_ += s_.dt;
    return true;
  }

  /// Run a segment the controller has planned (`ticks` from its begin_* call; -1: it could not be planned).
  bool run_segment(int ticks, int stage) {
    if (ticks < 0) return fail(ctl_.failure(), ctl_.error());
    for (int k = 0; k < ticks; ++k)
      if (!tick(stage)) return false;
    return true;
  }
  /// Both arms to (qm, qs) in joint space (at least T seconds, stretched to the limits).
  bool move(const Q& qm, const Q& qs, double T, int stage) { return run_segment(ctl_.begin_move(qm, qs, T), stage); }
  /// Both arms hold for T seconds.
  bool hold(double T, int stage) { return run_segment(ctl_.begin_hold(T), stage); }
  /// Hold until `frames` new tracker frames were averaged (at most 4 x the time they need plus one second): their
  /// average (AdjustmentLayer::end_average).
  ot::MarkerFrame average_frames(int frames, int stage) {
    AdjustmentLayer& a = ctl_.adjustment();
    a.begin_average();
    ctl_.begin_hold(0.0);
    const int max_ticks = checked_ticks(4.0 * frames / s_.tracker_rate + 1.0, s_.dt);
    for (int k = 0; k < max_ticks && a.averaged_frames() < frames; ++k)
      if (!tick(stage)) break;
    return a.end_average();
  }
  /// The tool poses measured from the average of `frames` new tracker frames while the arms hold.
  ToolPoses measure_averaged(int frames, int stage) { return ctl_.adjustment().measure(average_frames(frames, stage)); }

  const ServoLayer& servo() const { return servo_; }
  /// The last tick's tracker frame had not been seen before.
  bool new_frame() const { return new_frame_; }
  /// Simulated (or host) time at the start of the next tick [s].
  double time() const { return t_; }
  const TickLog& log() const { return log_; }
  /// The first failure, empty if none.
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
  Controller& ctl_;
  ServoLayer servo_;
  ot::MarkerSource& tracker_;
  World& world_;
  bool paced_;
  TickLog log_;
  double t_ = 0;
  bool new_frame_ = false;
  std::chrono::steady_clock::time_point next_;
  std::string error_;
  Failure failure_ = Failure::none;
  long overruns_ = 0;
};

}  // namespace bolt_nut
