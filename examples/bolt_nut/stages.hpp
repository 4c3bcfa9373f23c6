// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file stages.hpp
/// The paper's five stages (Section 4), each a few plan segments run tick by tick by the controller:
///   registration - the tracker registered to the master base from 8 marker positions
///   1 start      - joint moves of both arms to the start positions (IK of both tools)
///   2 approach   - cooperative: the master moves, the slave closes the gap (cooperation layer)
///   3 adjustment - Optotrak measurements and RMRC steps on the master until the misalignment is within the target
///                  (rmrc_loop_until stops on eq 19's misalignment), then a calibration update of the slave base
///   4 screw-in   - cooperative, the grasp follows the screw coupling (eq 18); closed loop: the adjustment layer keeps
///                  correcting the master; a jam (the averaged measured misalignment beyond the clearance) stops it
///   5 release    - the slave retreats, the master puts the assembly down, both arms go home

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "arm_distance.hpp"
#include "plant.hpp"
#include "runner.hpp"

namespace bolt_nut {

struct StageInfo {
  std::string name;
  double t0 = 0, t1 = 0;
  double max_residual = 0;  ///< closed-chain residual of the cooperation layer's commands (stages 2 and 4)
};

/// Everything a run measured.
struct RunResult {
  int exit_code = 1;    ///< 0 assembled, 3 not assembled (stages 3-5), 1 another failure
  std::string failure;  ///< why not assembled, empty when assembled
  double registration_rms = std::nan("");
  double open_loop = std::nan(""), open_loop_true = std::nan("");  ///< misalignment after Stage 2 [m]
  std::vector<double> rmrc_history;       ///< measured misalignment before each RMRC step, and after the last [m]
  std::vector<double> rmrc_true_history;  ///< the same, true [m]
  int rmrc_iterations = 0;
  double max_feed = 0, max_feed_true = 0;      ///< during Stage 4: jam-window average of the measured, and true [m]
  double turns = 0, moved = 0, feed_time = 0;  ///< Stage 4: nut turns, how far the bolt moved [m], profile time [s]
  double spin_rate = 0;                        ///< [rad/s]
  double min_distance1 = 1e9, min_distance5 = 1e9;  ///< between the arms, stages 1 and 5 [m]
  long feed_corrections = 0;                        ///< closed-loop corrections applied in Stage 4
  std::vector<StageInfo> stages;
  std::vector<TickRecord> log;
  long can_frames = 0;
  long overruns = 0;  ///< --can: ticks that overran their period
  bool fed = false;   ///< stage 4 ran to its end or to a jam (not stopped by the hardware or the tracker)
  double time = 0;    ///< simulated time at the end [s]
  bool assembled() const { return exit_code == 0; }
};

/// An upper bound on the ticks of a whole run (the log's capacity): every segment the stages plan, at its longest.
/// A joint move is bounded by the stretch of MasterPlan::joint_move over each joint's range, or for the continuous
/// nut wrist over the distance it can have to go (a turn to reach the IK's angle; after the feed, its turns too);
/// an RMRC step's move by its joint step; an average by its tick limit; every segment by kMaxStageSeconds (a longer
/// one is refused before its first tick) and by one tick of rounding.
inline std::size_t run_tick_bound(const Scenario& s, const CooperationLayer::Pair& cell) {
  const double turn = 2 * kPi, inf = std::numeric_limits<double>::infinity();
  // MasterPlan::joint_move's T for moves of at most dm (master) and ds (slave) per joint with a finite range, and
  // dc for a continuous joint
  const auto stretch = [&](double T, double dm, double ds, double dc) {  // at most kMaxStageSeconds
    for (int arm = 0; arm < 2; ++arm)
      for (int i = 0; i < 6; ++i) {
        const auto& l = (arm == 0 ? cell.master() : cell.slave()).joint(i).limits();
        const double range = l.upper - l.lower;
        const double d = std::isfinite(range) ? std::min(range, arm == 0 ? dm : ds) : dc;
        T = std::max(T, 1.875 * d / (s.speed_margin * l.velocity));
        T = std::max(T, std::sqrt(5.774 * d / (s.speed_margin * l.acceleration)));
      }
    return std::min(T, kMaxStageSeconds);
  };
  const double average = 4.0 * std::max(s.registration_frames, s.measure_frames) / s.tracker_rate + 1.0;
  const double registration =  // the master moves, the slave holds
      Scenario::kRegistrationPoses * (stretch(1.0, inf, 0.0, 0.0) + 0.3 + average) + stretch(1.0, inf, 0.0, 0.0);
  const double start = stretch(s.start_time, inf, inf, turn);
  const double adjustment = (s.max_rmrc + 1) * (stretch(0.0, s.rmrc_max_joint_step, 0.0, 0.0) +
                                                std::max(s.settle_time, s.rmrc_hold_time) + average);
  const double feed = std::min((s.feed / s.feed_speed + 2 * s.ramp) * 1.01, kMaxStageSeconds);
  const double turns = turn * (s.feed / s.pitch + 1.0);
  const double release = stretch(s.retreat_time, 0.0, inf, turn) + stretch(s.put_down_time, inf, 0.0, 0.0) +
                         s.release_time + stretch(s.home_time, inf, inf, turns + turn);
  const double T = registration + start + s.approach_time + adjustment + feed + release;
  const int segments = 3 * Scenario::kRegistrationPoses + 1 + 2 + 3 * (s.max_rmrc + 1) + 1 + 4;
  return static_cast<std::size_t>(std::ceil(T / s.dt)) + std::size_t(segments);
}

class BoltNutRun {
 public:
  /// The run on the simulated plant, or with `bus` (SocketCAN) on real modules: then the plant's tracker follows the
  /// joints they report.
  BoltNutRun(const Options& o, const Scenario& s, SimulatedPlant& plant, pc::CanBus* bus, bool verbose)
      : o_(o),
        s_(s),
        nominal_(cell_with_continuous_nut_wrist()),
        ctl_(s, nominal_),
        run_(s, ctl_, bus ? *bus : plant.bus(), plant.tracker(), plant, bus != nullptr, run_tick_bound(s, nominal_)),
        verbose_(verbose) {
    plant.follow_reported_joints(bus != nullptr);
  }

  RunResult run() {
    if (!run_.start()) return finish(1, (run_.failure() == Failure::log ? "" : "servo layer: ") + run_.error());
    if (!registration()) return finish(1, r_.failure);
    if (!stage1()) return finish(1, r_.failure);
    if (!stage2()) return finish(1, r_.failure);
    if (!stage3()) return finish(3, r_.failure);
    if (!stage4()) return finish(3, r_.failure);
    if (!stage5()) return finish(3, r_.failure);
    return finish(0, "");
  }

 private:
  // ---- registration ------------------------------------------------------------------------------------------------
  bool registration() {
    for (int k = 0; k < Scenario::kRegistrationPoses; ++k) {
      Q q = s_.home + s_.registration_offsets[k];
      for (int i = 0; i < 6; ++i) {
        const auto& l = nominal_.master().joint(i).limits();
        q(i) = std::clamp(q(i), l.lower + 0.1, l.upper - 0.1);  // poses inside the limits by 0.1 rad
      }
      if (!run_.move(q, ctl_.slave_command(), 1.0, 0) || !run_.hold(0.3, 0))
        return fail("registration: " + run_.error());
      ctl_.adjustment().add_registration_pose(run_.average_frames(s_.registration_frames, 0), q);
      if (!run_.error().empty()) return fail("registration: " + run_.error());
    }
    if (!run_.move(s_.home, ctl_.slave_command(), 1.0, 0)) return fail("registration: " + run_.error());
    r_.registration_rms = ctl_.adjustment().register_tracker();
    if (r_.registration_rms < 0)
      return fail(
          "registration failed: the marker was visible in half of the frames at fewer than 3 of the 8 poses, "
          "or they were collinear");
    say(fmt("tracker registered to the master base from 8 marker positions: RMS fit error %.3f mm\n",
            1e3 * r_.registration_rms));
    return true;
  }

  // ---- stage 1
  // -------------------------------------------------------------------------------------------------------
  bool stage1() {
    const double t0 = run_.time();
    const auto ikm = coopkin::models::powercube_ik_nearest(nominal_.master(), facing(s_.bolt_start, 1.0), s_.home);
    coopkin::Grasp<double> g;
    g.r = Vec3(0, 0, s_.start_gap);
    const Pose3 nut_start = coopkin::slave_target(nominal_, coopkin::ArmState(ikm.q), g);
    const auto iks = coopkin::models::powercube_ik_nearest(nominal_.slave(), nut_start, s_.home);
    if (!ikm.ok() || !iks.ok())
      return fail(std::string("stage 1: no in-limit IK solution (master ") + to_string(ikm.status) + ", slave " +
                  to_string(iks.status) + ")");
    const std::size_t first = run_.log().size();
    if (!run_.move(ikm.q, iks.q, s_.start_time, 1)) return fail("stage 1: " + run_.error());
    r_.min_distance1 = min_distance(first);
    end_stage("1 start positions", t0, 0);
    progress(1, "approach start", t0,
             fmt("min distance between the arms %.1f mm", 1e3 * r_.min_distance1) +
                 misalignment_text(run_.log().back().misalignment));
    return true;
  }

  // ---- stage 2
  // -------------------------------------------------------------------------------------------------------
  bool stage2() {
    const double t0 = run_.time();
    const std::size_t first = run_.log().size();
    const bool ok = run_.run_segment(ctl_.begin_approach(), 2);
    end_stage("2 cooperative approach", t0, max_residual(first));
    if (!ok) return fail("stage 2: " + run_.error());
    progress(2, "cooperative approach", t0,
             fmt("max closed-chain residual %.2e", r_.stages.back().max_residual) +
                 misalignment_text(run_.log().back().misalignment));
    return true;
  }

  // ---- stage 3
  // -------------------------------------------------------------------------------------------------------
  bool stage3() {
    const double t0 = run_.time();
    coopkin::Grasp<double> gap;
    gap.r = Vec3(0, 0, s_.engage_gap);
    const Q qs = ctl_.slave_command();
    bool first = true, lost = false;
    double last = std::nan(""), last_se = std::nan("");
    const double k = s_.closed_loop_feed ? s_.target_confidence : 0.0;
    // One measurement per RMRC iteration: command q (the slave holds), let the servo settle, average the frames.
    auto measure = [&](const Q& q) -> Vec6 {
      if (!run_.move(q, qs, 0.0, 3) || !run_.hold(first ? s_.settle_time : s_.rmrc_hold_time, 3)) return nan6();
      const ToolPoses m = run_.measure_averaged(s_.measure_frames, 3);
      if (!run_.error().empty()) return nan6();
      if (!m.ok) {
        lost = true;
        return nan6();
      }
      r_.rmrc_history.push_back(m.misalignment);
      r_.rmrc_true_history.push_back(run_.log().back().true_misalignment);
      if (first) {
        r_.open_loop = m.misalignment;
        r_.open_loop_true = r_.rmrc_true_history.back();
        say(fmt("open-loop misalignment (measured) %.3f mm", 1e3 * r_.open_loop) +
            fmt(", true %.3f mm\n", 1e3 * r_.open_loop_true));
      } else {
        say(fmt("  RMRC iteration %2.0f: ", double(r_.rmrc_history.size() - 1)) +
            fmt("misalignment %.3f mm", 1e3 * m.misalignment) +
            fmt(" (true %.3f mm)\n", 1e3 * r_.rmrc_true_history.back()));
      }
      first = false;
      last = m.misalignment;
      last_se = ctl_.adjustment().average_uncertainty();
      return misalignment_error(m.bolt, m.nut);
    };
    // Done when eq 19's misalignment (measured) is within the target: the criterion of the paper's Stage 3; with
    // the closed-loop feed, within it by target_confidence standard errors of the measurement.
    // A measurement without a standard error (fewer than 2 frames with both tools visible) is not within it.
    auto within_target = [&](const Vec6&) {
      if (k > 0 && !std::isfinite(last_se)) return false;
      return last + (k > 0 ? k * last_se : 0.0) <= s_.target;
    };
    coopkin::RmrcLoopOptions<double> lo;
    lo.step.max_joint_step = s_.rmrc_max_joint_step;
    lo.max_iterations = o_.adjust ? s_.max_rmrc : 0;
    const auto loop = coopkin::rmrc_loop_until(nominal_.master(), ctl_.master_command(), measure, within_target, lo);
    r_.rmrc_iterations = loop.diagnostics.iterations;
    if (lost || !run_.error().empty()) {
      end_stage("3 RMRC adjustment", t0, 0);
      return fail(lost ? fmt("stage 3: too few valid marker frames after %.0f RMRC iterations: a tool has fewer "
                             "than 3 markers visible in half of the frames",
                             double(loop.diagnostics.iterations)) +
                             fmt(" (--dropout %.2f)", s_.dropout)
                       : "stage 3: " + run_.error());
    }
    if (o_.adjust && !loop.ok()) {  // the adjustment did not reach its target: no feed
      end_stage("3 RMRC adjustment", t0, 0);
      return fail(std::string("stage 3: the misalignment did not reach the target: rmrc_loop_until ") +
                  to_string(loop.status) + " after " + std::to_string(loop.diagnostics.iterations) + " iterations" +
                  fmt(", misalignment %.3f mm", 1e3 * last) +
                  // the test is the misalignment plus k standard errors of its average: say so, with the margin
                  (k > 0 ? fmt(" + %g x its standard error ", k) + fmt("%.3f mm", 1e3 * last_se) +
                               fmt(" = %.3f mm", 1e3 * (last + k * last_se))
                         : std::string()) +
                  fmt(" (target %.3g mm)", o_.target_mm));
    }
    // The adjustment moved the master away from the nominal closed chain: the controller's slave base estimate is
    // updated so that the adjusted configuration satisfies the constraint exactly (a calibration update).
    ctl_.cooperation().set_slave_base(
        AdjustmentLayer::calibrated_slave_base(nominal_, ctl_.master_command(), ctl_.slave_command(), gap));
    end_stage("3 RMRC adjustment", t0, 0);
    progress(3, "RMRC adjustment", t0,
             std::to_string(r_.rmrc_iterations) + " iterations" +
                 fmt(", misalignment %.3f mm", 1e3 * r_.rmrc_history.back()) + fmt(" (target %.3g mm)", o_.target_mm));
    return true;
  }

  // ---- stage 4
  // -------------------------------------------------------------------------------------------------------
  bool stage4() {
    const double t0 = run_.time();
    coopkin::Grasp<double> gap;
    gap.r = Vec3(0, 0, s_.engage_gap);
    const coopkin::ScrewCoupling<double> screw(s_.pitch);
    const coopkin::ScrewFeedProfile<double> feed(screw, gap, s_.feed, s_.feed_speed, s_.ramp);
    const Q qm0 = ctl_.master_command();
    const Pose3 bolt0 = coopkin::forward_kinematics(nominal_.master(), qm0);
    r_.feed_time = feed.duration();
    r_.spin_rate = screw.spin_rate(s_.feed_speed);
    const std::size_t first = run_.log().size();
    std::string failure;
    const long corrections0 = ctl_.adjustment().corrections();
    bool aborted = false;  // the feed stopped for another reason than its end or a jam
    const int planned = ctl_.begin_feed(feed, s_.closed_loop_feed);
    if (planned < 0) failure = "stage 4: " + ctl_.error();
    const int n = std::max(planned, 0);
    // The jam check averages the last jam_window *measured* tracker frames (a frame counts once however many ticks
    // read it; frames with a tool's markers missing are skipped, never averaged in: one NaN would make the average
    // NaN, and "NaN > clearance" is false, a jam nobody sees). It judges only a full window. The clearance cannot
    // be checked blind: no measured frame for jam_blind_time fails the stage.
    std::vector<double> recent;  // the window, allocated before the first tick
    recent.reserve(std::size_t(s_.jam_window) + 1);
    double last_measured = run_.time();
    for (int k = 0; k < n && failure.empty(); ++k) {
      if (!run_.tick(4)) {
        failure = "stage 4: " + run_.error();
        aborted = true;
        break;
      }
      const TickRecord& tk = run_.log().back();
      r_.max_feed_true = std::max(r_.max_feed_true, tk.true_misalignment);
      if (std::isfinite(tk.misalignment)) last_measured = tk.t;
      if (tk.t - last_measured > s_.jam_blind_time) {
        failure = fmt("stage 4: too few valid marker frames at t = %.2f s: ", run_.time()) +
                  fmt("no tracker frame had both tools measured for %.2f s", tk.t - last_measured) +
                  fmt(" (at most %.2f s); the clearance cannot be checked", s_.jam_blind_time);
        aborted = true;
        break;
      }
      if (!run_.new_frame() || !std::isfinite(tk.misalignment)) continue;
      recent.push_back(tk.misalignment);
      if (recent.size() > std::size_t(s_.jam_window)) recent.erase(recent.begin());
      if (recent.size() < std::size_t(s_.jam_window)) continue;
      double sum = 0;
      for (double v : recent) sum += v;
      const double avg = sum / double(recent.size());
      r_.max_feed = std::max(r_.max_feed, avg);
      if (avg > s_.clearance)
        failure = fmt("stage 4: JAM at t = %.2f s: ", run_.time()) +
                  fmt("misalignment %.3f mm exceeds the clearance", 1e3 * avg) + fmt(" of %.2f mm", o_.clearance_mm);
    }
    ctl_.keep_correction();
    r_.feed_corrections = ctl_.adjustment().corrections() - corrections0;
    // How far the plan's master commands moved the bolt along its axis (not the profile's word; without the
    // adjustment layer's correction, which moves it across the nut axis, not along the feed).
    r_.moved =
        (coopkin::forward_kinematics(nominal_.master(), ctl_.plan_master_command()).translation() - bolt0.translation())
            .dot(bolt0.linear().col(2));
    r_.fed = !aborted && n > 0;
    // The feed is done only when the bolt really moved --feed (a profile that ends early or never moves is no
    // assembly); the closed loop's corrections move it by at most a fraction of a millimetre.
    if (failure.empty() && !(std::fabs(r_.moved - s_.feed) <= 1e-5))
      failure =
          fmt("stage 4: the feed moved the bolt %.3f mm", 1e3 * r_.moved) + fmt(" of the %.3f mm asked", o_.feed_mm);
    const bool done = failure.empty();
    // The turns the nut made: from the grasp of the last tick run.
    const double t_last = double(run_.log().size() - first) * s_.dt;
    r_.turns = std::fabs(feed.grasp(std::min(t_last, feed.duration())).theta - gap.theta) / (2 * kPi);
    end_stage("4 screw-in", t0, max_residual(first));
    progress(4, "screw-in", t0,
             fmt("fed %.2f mm", 1e3 * r_.moved) + fmt(", %.2f turns", r_.turns) + fmt(" at %.4f rad/s", r_.spin_rate) +
                 fmt(", max misalignment %.3f mm", 1e3 * r_.max_feed) + fmt(" (true %.3f mm)", 1e3 * r_.max_feed_true) +
                 fmt(", max residual %.2e", r_.stages.back().max_residual) +
                 (s_.closed_loop_feed ? fmt(", %.0f closed-loop corrections", double(r_.feed_corrections))
                                      : std::string(", open loop")));
    if (!done) {
      say(failure + "\n");
      return fail(failure);
    }
    return true;
  }

  // ---- stage 5
  // -------------------------------------------------------------------------------------------------------
  bool stage5() {
    const double t0 = run_.time();
    const std::size_t first = run_.log().size();
    // The slave opens and retreats along its own tool axis.
    const Pose3 nut_now = coopkin::forward_kinematics(nominal_.slave(), ctl_.slave_command());
    Pose3 retreat = nut_now;
    retreat.translation() -= s_.retreat * nut_now.linear().col(2);
    const auto qr = coopkin::models::powercube_ik_nearest(nominal_.slave(), retreat, ctl_.slave_command());
    // The master carries the assembly away and puts it down, tool axis vertical.
    Pose3 down = Pose3::Identity();
    down.linear().col(0) = Vec3(1, 0, 0);
    down.linear().col(2) = Vec3(0, 0, -1);
    down.linear().col(1) = down.linear().col(2).cross(down.linear().col(0));
    down.translation() = s_.put_down;
    const auto qd = coopkin::models::powercube_ik_nearest(nominal_.master(), down, ctl_.master_command());
    if (!qr.ok() || !qd.ok())
      return fail(std::string("stage 5: no in-limit IK solution (retreat ") + to_string(qr.status) + ", put-down " +
                  to_string(qd.status) + ")");
    const bool ok = run_.move(ctl_.master_command(), qr.q, s_.retreat_time, 5) &&
                    run_.move(qd.q, qr.q, s_.put_down_time, 5) && run_.hold(s_.release_time, 5) &&
                    run_.move(s_.home, s_.home, s_.home_time, 5);
    r_.min_distance5 = min_distance(first);
    end_stage("5 release and home", t0, 0);
    if (!ok) return fail("stage 5: " + run_.error());
    progress(5, "release and home", t0,
             std::string("retreat IK ") + to_string(qr.status) + ", put-down IK " + to_string(qd.status) +
                 fmt(", min distance between the arms %.1f mm", 1e3 * r_.min_distance5));
    return true;
  }

  // ---- helpers
  // -------------------------------------------------------------------------------------------------------
  static Vec6 nan6() { return Vec6::Constant(std::nan("")); }
  double min_distance(std::size_t first) const {
    double d = 1e9;
    for (std::size_t i = first; i < run_.log().size(); ++i)
      d = std::min(d, arm_distance(nominal_, run_.log()[i].qm, run_.log()[i].qs));
    return d;
  }
  double max_residual(std::size_t first) const {
    double m = 0;
    for (std::size_t i = first; i < run_.log().size(); ++i)
      if (std::isfinite(run_.log()[i].residual)) m = std::max(m, run_.log()[i].residual);
    return m;
  }
  void end_stage(const char* name, double t0, double residual) {
    r_.stages.push_back({name, t0, run_.time(), residual});
  }
  static std::string misalignment_text(double m) {
    return std::isfinite(m) ? fmt(", misalignment %.2f mm", 1e3 * m) : ", misalignment not measured (markers missing)";
  }
  void progress(int stage, const char* name, double t0, const std::string& extra) {
    char b[96];
    std::snprintf(b, sizeof b, "stage %d  %-22s t = %6.2f .. %6.2f s  ", stage, name, t0, run_.time());
    say(b + extra + "\n");
  }
  void say(const std::string& text) {
    if (verbose_) {
      std::fputs(text.c_str(), stdout);
      std::fflush(stdout);
    }
  }
  bool fail(const std::string& e) {
    if (r_.failure.empty()) r_.failure = e;
    return false;
  }
  RunResult finish(int code, const std::string& failure) {
    // The CAN bus or a module failing is not the process failing: exit 1 in any stage.
    if (code != 0 && run_.failure() == Failure::servo) code = 1;
    r_.exit_code = code;
    if (r_.failure.empty()) r_.failure = failure;
    if (code == 0) r_.failure.clear();
    r_.log = run_.log().records();
    r_.can_frames = run_.servo().frames();
    r_.overruns = run_.overruns();
    r_.time = run_.time();
    return r_;
  }

  const Options& o_;
  const Scenario& s_;
  CooperationLayer::Pair nominal_;
  Controller ctl_;
  Runner run_;
  bool verbose_;
  RunResult r_;
};

}  // namespace bolt_nut
