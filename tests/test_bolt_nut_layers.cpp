// SPDX-License-Identifier: BSD-3-Clause
// The bolt-nut example's layers, each on its own (examples/bolt_nut): the cooperation layer's solve and
// integration, the adjustment layer's registration, tool poses, averaging and feed correction, the servo layer on a
// simulated bus, the master's plan, the controller's update and the runner's loop and log; and the example's tick
// counted: no heap allocation in any tick of any kind of segment, and a whole run whose allocations do not grow with
// its ticks. The allocation counts interpose malloc and operator new, so the sanitized builds skip them.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <limits>
#include <string>
#include <vector>

#include "bolt_nut/stages.hpp"

using namespace bolt_nut;

#if !defined(COOPKIN_SANITIZED)
#include "alloc_counter.hpp"
constexpr bool kCounting = true;
#else
constexpr bool kCounting = false;
template <typename F>
long allocations(F&& f) {  // not counted here: the tests that count skip
  f();
  return 0;
}
#endif

namespace {

Scenario scenario(const Options& o = Options()) { return make_scenario(o); }

/// The program's cell, plant, controller and runner, started (homed) as BoltNutRun starts them.
struct Cell {
  explicit Cell(const Scenario& sc, std::size_t log_capacity = 0)
      : s(sc),
        nominal(cell_with_continuous_nut_wrist()),
        plant(s, nominal),
        ctl(s, nominal),
        run(s, ctl, plant.bus(), plant.tracker(), plant, false,
            log_capacity ? log_capacity : run_tick_bound(s, nominal)) {}
  Scenario s;
  CooperationLayer::Pair nominal;
  SimulatedPlant plant;
  Controller ctl;
  Runner run;
};

/// Ticks a segment one by one, counting each tick's allocations; the largest count.
long worst_tick(Runner& run, int ticks, int stage) {
  long worst = 0;
  for (int k = 0; k < ticks; ++k) {
    bool ok = false;
    worst = std::max(worst, allocations([&] { ok = run.tick(stage); }));
    EXPECT_TRUE(ok) << run.error();
    if (!ok) break;
  }
  return worst;
}

/// A consistent cooperative state: the master at the Stage-2 start, the slave solved onto the grasp.
struct ClosedChain {
  CooperationLayer::Pair cell = cell_with_continuous_nut_wrist();
  Scenario s = scenario();
  Q qm, qs;
  coopkin::Grasp<double> grasp;
  ClosedChain() {
    qm = coopkin::models::powercube_ik_nearest(cell.master(), facing(s.bolt_start, 1.0), s.home).q;
    grasp.r = Vec3(0, 0, s.start_gap);
    qs = coopkin::models::powercube_ik_nearest(cell.slave(), coopkin::slave_target(cell, coopkin::ArmState(qm), grasp),
                                               s.home)
             .q;
  }
};

// ---- the cooperation layer --------------------------------------------------------------------------------------

TEST(CooperationLayer, UpdateIsOneSlaveRatesCallAndItsSecondOrderIntegration) {
  const ClosedChain c;
  CooperationLayer layer(c.cell, c.s.gains);
  layer.start(c.qs);
  // The master starts to accelerate from rest (the slave layer starts at rest too).
  Q qdd;
  qdd << 0.1, -0.05, 0.08, 0.02, -0.1, 0.05;
  const coopkin::ArmState<double, 6> master(c.qm, Q::Zero(), qdd);
  const SolveReport r = layer.update(master, c.grasp, c.s.dt);
  ASSERT_TRUE(r.ok()) << r.text();
  const auto ref =
      coopkin::slave_rates(c.cell, master, coopkin::ArmState<double, 6>(c.qs, Q::Zero()), c.grasp, c.s.gains);
  const Q expected = c.qs + ref.qdot * c.s.dt + 0.5 * ref.qddot * c.s.dt * c.s.dt;
  EXPECT_LT((layer.slave() - expected).norm(), 1e-15);
  EXPECT_GE(layer.solve_time(), 0.0);
  // The integrated slave keeps the closed chain with the master integrated the same way: second order in dt.
  EXPECT_GT(layer.slave().cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT((layer.slave() - c.qs).norm(), 1e-7);  // it moved
  const Q qm_next = c.qm + 0.5 * qdd * c.s.dt * c.s.dt;
  EXPECT_LT(coopkin::constraint_residual(c.cell, coopkin::ArmState(qm_next), coopkin::ArmState(layer.slave()), c.grasp)
                .norm(),
            1e-6);
}

TEST(CooperationLayer, AFlaggedLimitIsNotOkNamesTheJointAndKeepsTheSlave) {
  const ClosedChain c;
  CooperationLayer layer(c.cell, c.s.gains);
  layer.start(c.qs);
  // The master 10x faster than its speed limits allow: the slave has to follow beyond its own.
  const coopkin::ArmState<double, 6> master(c.qm, Q::Constant(2.5), Q::Zero());
  const SolveReport r = layer.update(master, c.grasp, c.s.dt);
  EXPECT_FALSE(r.ok());
  EXPECT_GE(r.joint, 0);
  EXPECT_NE(r.text().find("limit flagged on slave joint"), std::string::npos) << r.text();
  EXPECT_EQ(layer.slave(), c.qs);
}

TEST(CooperationLayer, ACalibratedSlaveBaseReplacesTheModelsBase) {
  const ClosedChain c;
  CooperationLayer layer(c.cell, c.s.gains);
  Pose3 b = c.cell.slave_base();
  b.translation().x() += 0.003;
  layer.set_slave_base(b);
  EXPECT_LT((layer.pair().slave_base().matrix() - b.matrix()).norm(), 1e-15);
  EXPECT_EQ(layer.pair().master().size(), 6);
}

// ---- the adjustment layer ---------------------------------------------------------------------------------------

/// A tracker frame of both marker bodies, seen from tracker_T_base, the tools at (bolt, nut) in the base frame.
ot::MarkerFrame frame_of(const Pose3& tracker_T_base, const Pose3& bolt, const Pose3& nut, std::uint32_t number,
                         std::uint32_t missing = 0) {
  ot::MarkerFrame f;
  f.frame_number = number;
  f.count = 8;
  for (int i = 0; i < 4; ++i) {
    f.positions[std::size_t(i)] = tracker_T_base * (bolt * Vec3(marker_body().col(i)));
    f.positions[std::size_t(4 + i)] = tracker_T_base * (nut * Vec3(marker_body().col(i)));
  }
  for (int i = 0; i < 8; ++i)
    if (missing & (1u << i))
      f.positions[std::size_t(i)].setConstant(std::nan(""));
    else
      f.valid |= 1u << i;
  return f;
}

Pose3 some_tracker_pose() {
  return Pose3(Eigen::Translation3d(0.4, -2.0, 0.8) * Eigen::AngleAxisd(0.4, Vec3::UnitZ()) *
               Eigen::AngleAxisd(-0.25, Vec3::UnitX()));
}

/// An adjustment layer registered from eight exact marker positions at the scenario's registration poses.
AdjustmentLayer registered(const ClosedChain& c, double* rms = nullptr) {
  AdjustmentLayer a(c.cell.master(), c.s);
  const Pose3 t_T_b = some_tracker_pose();
  for (int k = 0; k < Scenario::kRegistrationPoses; ++k) {
    const Q q = c.s.home + c.s.registration_offsets[k];
    const Pose3 bolt = coopkin::forward_kinematics(c.cell.master(), q);
    a.add_registration_pose(frame_of(t_T_b, bolt, bolt, std::uint32_t(k)), q);
  }
  const double e = a.register_tracker();
  if (rms) *rms = e;
  return a;
}

TEST(AdjustmentLayer, RegistrationRecoversTheTrackerPoseAndToolPosesFollow) {
  const ClosedChain c;
  double rms = -1;
  AdjustmentLayer a = registered(c, &rms);
  EXPECT_GE(rms, 0.0);
  EXPECT_LT(rms, 1e-12);
  const Pose3 bolt = coopkin::forward_kinematics(c.cell.master(), c.qm);
  const Pose3 nut = c.cell.slave_base() * coopkin::forward_kinematics(c.cell.slave(), c.qs);
  const ToolPoses m = a.observe(true, frame_of(some_tracker_pose(), bolt, nut, 100));
  ASSERT_TRUE(m.ok);
  EXPECT_TRUE(a.new_frame());
  EXPECT_LT((m.bolt.matrix() - bolt.matrix()).norm(), 1e-9);
  EXPECT_LT((m.nut.matrix() - nut.matrix()).norm(), 1e-9);
  EXPECT_NEAR(m.misalignment, coopkin::axis_misalignment(bolt, nut).offset, 1e-9);
  a.observe(true, frame_of(some_tracker_pose(), bolt, nut, 100));
  EXPECT_FALSE(a.new_frame());  // the same frame number again
  EXPECT_FALSE(a.observe(false, ot::MarkerFrame{}).ok);
  EXPECT_FALSE(a.new_frame());
}

TEST(AdjustmentLayer, WithoutRegistrationOrWithTooFewMarkersNothingIsMeasured) {
  const ClosedChain c;
  AdjustmentLayer a(c.cell.master(), c.s);
  const Pose3 bolt = coopkin::forward_kinematics(c.cell.master(), c.qm);
  EXPECT_FALSE(a.observe(true, frame_of(some_tracker_pose(), bolt, bolt, 1)).ok);  // not registered
  EXPECT_LT(a.register_tracker(), 0.0);                                            // no poses: refused
  AdjustmentLayer r = registered(c);
  const ToolPoses m = r.observe(true, frame_of(some_tracker_pose(), bolt, bolt, 2, 0b01100000u));  // nut: 2 of 4
  EXPECT_FALSE(m.ok);
  EXPECT_TRUE(std::isnan(m.misalignment));
  EXPECT_TRUE(m.master_marker.allFinite());
}

TEST(AdjustmentLayer, AveragesSkipMissingMarkersAndNeedHalfTheFrames) {
  const ClosedChain c;
  AdjustmentLayer a = registered(c);
  const Pose3 bolt = coopkin::forward_kinematics(c.cell.master(), c.qm);
  a.begin_average();
  for (std::uint32_t k = 0; k < 4; ++k)  // marker 1 missing in 3 of 4 frames, marker 2 in 2 of 4
    a.observe(true, frame_of(some_tracker_pose(), bolt, bolt, 10 + k, (k < 3 ? 0b010u : 0u) | (k < 2 ? 0b100u : 0u)));
  a.observe(true, frame_of(some_tracker_pose(), bolt, bolt, 13));  // the same frame again: not averaged twice
  EXPECT_EQ(a.averaged_frames(), 4);
  const ot::MarkerFrame avg = a.end_average();
  EXPECT_TRUE(avg.has(0));
  EXPECT_FALSE(avg.has(1));  // visible in 1 of 4
  EXPECT_TRUE(avg.has(2));   // visible in 2 of 4: half counts
  EXPECT_LT((avg.positions[0] - some_tracker_pose() * (bolt * Vec3(marker_body().col(0)))).norm(), 1e-12);
  EXPECT_TRUE(std::isfinite(a.average_uncertainty()));
  a.begin_average();
  EXPECT_TRUE(std::isnan(a.average_uncertainty()));  // fewer than 2 frames
}

TEST(AdjustmentLayer, TheFeedCorrectionIsRateLimitedAndOnlyOnNewFrames) {
  const ClosedChain c;
  AdjustmentLayer a = registered(c);
  const Pose3 bolt = coopkin::forward_kinematics(c.cell.master(), c.qm);
  Pose3 nut = bolt * Pose3(Eigen::Translation3d(0.002, 0, 0.05) * Eigen::AngleAxisd(kPi, Vec3::UnitX()));
  const ToolPoses m = a.observe(true, frame_of(some_tracker_pose(), bolt, nut, 1));
  ASSERT_TRUE(m.ok);
  EXPECT_NEAR(misalignment_error(m.bolt, m.nut).head<3>().norm(), 0.002, 1e-9);
  ASSERT_TRUE(a.correct(m, c.qm));
  EXPECT_EQ(a.corrections(), 1);
  // gain 0.01 of 2 mm is 20 um, limited to feed_max_step = 10 um per frame: the bolt moves 10 um toward the nut axis
  const Pose3 moved = coopkin::forward_kinematics(c.cell.master(), Q(c.qm + a.correction()));
  const double step = (moved.translation() - bolt.translation()).norm();
  EXPECT_NEAR(step, c.s.feed_max_step, 0.1 * c.s.feed_max_step);
  const Q after_one = a.correction();
  a.observe(true, frame_of(some_tracker_pose(), bolt, nut, 1));  // the same frame: no second correction
  ASSERT_TRUE(a.correct(m, c.qm));
  EXPECT_EQ(a.correction(), after_one);
  EXPECT_EQ(a.corrections(), 1);
  a.reset_correction();
  EXPECT_EQ(a.correction(), Q::Zero());
}

TEST(AdjustmentLayer, TheCalibratedSlaveBaseClosesTheChainExactly) {
  const ClosedChain c;
  Q qm = c.qm;
  qm(0) += 0.01;  // the adjustment moved the master
  const Pose3 b = AdjustmentLayer::calibrated_slave_base(c.cell, qm, c.qs, c.grasp);
  const CooperationLayer::Pair p(c.cell.master(), c.cell.slave(), b);
  EXPECT_LT(coopkin::constraint_residual(p, coopkin::ArmState(qm), coopkin::ArmState(c.qs), c.grasp).norm(), 1e-12);
}

// ---- the servo layer ---------------------------------------------------------------------------------------------

pc::SimulatedBus twelve_modules(const Q& home) {
  pc::SimulatedBus bus;
  for (int i = 0; i < 12; ++i) bus.add(pc::SimulatedModule(1 + i, -4.0f, 4.0f, 2.6f, 1.3f, float(home(i % 6))));
  return bus;
}

TEST(ServoLayer, StartsHomedWritesAndReadsTheAcknowledgedPositions) {
  const Scenario s = scenario();
  pc::SimulatedBus bus = twelve_modules(s.home);
  ServoLayer servo(bus, s);
  ASSERT_TRUE(servo.start(false, 10)) << servo.error();
  EXPECT_LT((servo.master_q() - s.home).norm(), 1e-6);
  EXPECT_LT((servo.slave_q() - s.home).norm(), 1e-6);
  Q qm = s.home, qs = s.home;
  qm(0) += 0.001;
  qs(5) -= 0.001;
  ASSERT_TRUE(servo.write(qm, qs));
  ASSERT_TRUE(servo.read()) << servo.error();
  EXPECT_TRUE(servo.master_q().allFinite());
  EXPECT_TRUE(servo.slave_q().allFinite());
  EXPECT_GT(servo.frames(), 24);
  EXPECT_EQ(servo.late_replies(), 0);
}

TEST(ServoLayer, AMissingModuleIsNamedAndANonFiniteCommandRefused) {
  const Scenario s = scenario();
  pc::SimulatedBus bus;
  for (int i = 0; i < 11; ++i) bus.add(pc::SimulatedModule(1 + i, -4.0f, 4.0f, 2.6f, 1.3f, float(s.home(i % 6))));
  ServoLayer servo(bus, s);  // module 12 never answers
  EXPECT_FALSE(servo.start(false, 10));
  EXPECT_NE(servo.error().find("12"), std::string::npos) << servo.error();
  pc::SimulatedBus all = twelve_modules(s.home);
  ServoLayer ok(all, s);
  ASSERT_TRUE(ok.start(false, 10));
  Q bad = s.home;
  bad(2) = std::nan("");
  EXPECT_FALSE(ok.write(bad, s.home));
  EXPECT_NE(ok.error().find("not finite"), std::string::npos) << ok.error();
}

// ---- the master's plan ---------------------------------------------------------------------------------------------

TEST(MasterPlan, JointMovesAreStretchedToTheLimitsAndEndAtTheTarget) {
  const ClosedChain c;
  MasterPlan plan(c.cell.master(), c.cell.slave(), c.s);
  Q target = c.s.home;
  target(0) += 2.0;  // j1: 2 rad at 80 % of 1.3 rad/s^2 needs sqrt(5.774 * 2 / 1.04) = 3.33 s
  plan.joint_move(c.s.home, c.s.home, target, c.s.home, 1.0);
  EXPECT_NEAR(plan.duration(), std::sqrt(5.774 * 2.0 / (c.s.speed_margin * 1.3)), 1e-9);
  const int n = plan.ticks();
  ASSERT_GT(n, 0);
  double peak_v = 0, peak_a = 0;
  for (int k = 0; k < n; ++k) {
    const PlanSample p = plan.sample(k);
    ASSERT_TRUE(p.ok());
    EXPECT_FALSE(p.cooperative);
    peak_v = std::max(peak_v, std::fabs(p.master.qdot(0)));
    peak_a = std::max(peak_a, std::fabs(p.master.qddot(0)));
  }
  EXPECT_LE(peak_a, c.s.speed_margin * 1.3 * (1 + 1e-6));
  EXPECT_LE(peak_v, c.s.speed_margin * 2.6);
  EXPECT_LT((plan.sample(n - 1).master_next - target).norm(), 1e-12);
}

TEST(MasterPlan, TheApproachIsCooperativeAndClosesTheGap) {
  const ClosedChain c;
  MasterPlan plan(c.cell.master(), c.cell.slave(), c.s);
  plan.approach(c.qm);
  const int n = plan.ticks();
  ASSERT_EQ(n, checked_ticks(c.s.approach_time, c.s.dt));
  const PlanSample first = plan.sample(0), last = plan.sample(n);
  ASSERT_TRUE(first.ok()) << first.error;
  ASSERT_TRUE(last.ok()) << last.error;
  EXPECT_TRUE(first.cooperative);
  EXPECT_NEAR(first.grasp.r.z(), c.s.start_gap, 1e-12);
  EXPECT_NEAR(last.grasp.r.z(), c.s.engage_gap, 1e-12);
  const Pose3 end = coopkin::forward_kinematics(c.cell.master(), last.master.q);
  EXPECT_NEAR(end.translation().y(), c.s.bolt_start.y() + c.s.approach_distance, 1e-9);
}

TEST(MasterPlan, AnInvalidFeedProfileOrATooLongSegmentSaysWhy) {
  const ClosedChain c;
  MasterPlan plan(c.cell.master(), c.cell.slave(), c.s);
  const coopkin::ScrewFeedProfile<double> bad(coopkin::ScrewCoupling<double>(c.s.pitch), c.grasp, 0.01, -1.0, 0.5);
  EXPECT_FALSE(plan.feed(c.qm, bad));
  EXPECT_NE(plan.error().find("feed profile"), std::string::npos) << plan.error();
  MasterPlan longer(c.cell.master(), c.cell.slave(), c.s);
  longer.hold(c.s.home, c.s.home, 2 * kMaxStageSeconds);
  EXPECT_EQ(longer.ticks(), -1);
  EXPECT_NE(longer.error().find("longer than the longest stage"), std::string::npos) << longer.error();
}

// ---- the controller ------------------------------------------------------------------------------------------------

TEST(Controller, UpdateCommandsTheSegmentAndRefusesAnotherPeriod) {
  const ClosedChain c;
  Controller ctl(c.s, c.cell);
  ctl.start(c.s.home, c.s.home);
  Q target = c.s.home;
  target(4) -= 0.3;
  const int n = ctl.begin_move(target, c.s.home, 0.5);
  ASSERT_GT(n, 0);
  Command cmd;
  for (int k = 0; k < n; ++k) {
    cmd = ctl.update(Measurement{}, c.s.dt);  // no tracker frame: the joint move still runs
    ASSERT_TRUE(cmd.ok) << ctl.error();
    EXPECT_FALSE(cmd.cooperative);
    EXPECT_TRUE(std::isnan(cmd.residual));
    EXPECT_FALSE(cmd.tools.ok);
  }
  EXPECT_LT((cmd.qm - target).norm(), 1e-12);
  EXPECT_EQ(ctl.master_command(), cmd.qm);
  EXPECT_EQ(ctl.slave_command(), c.s.home);
  const Command other = ctl.update(Measurement{}, 2 * c.s.dt);
  EXPECT_FALSE(other.ok);
  EXPECT_EQ(ctl.failure(), Failure::plan);
  EXPECT_NE(ctl.error().find("period"), std::string::npos) << ctl.error();
}

TEST(Controller, TheApproachSolvesTheSlaveAndKeepsTheChainClosed) {
  const ClosedChain c;
  Controller ctl(c.s, c.cell);
  ctl.start(c.qm, c.qs);
  const int n = ctl.begin_approach();
  ASSERT_GT(n, 100);
  double worst = 0;
  for (int k = 0; k < n; ++k) {
    const Command cmd = ctl.update(Measurement{}, c.s.dt);
    ASSERT_TRUE(cmd.ok) << ctl.error();
    ASSERT_TRUE(cmd.cooperative);
    worst = std::max(worst, cmd.residual);
    EXPECT_EQ(cmd.qm, ctl.plan_master_command());  // no correction outside the closed-loop feed
  }
  EXPECT_LT(worst, 1e-6);
}

TEST(Controller, AFailedSolveStopsTheCommands) {
  ClosedChain c;
  c.s.gains.pose_gain = -1.0;  // invalid options: the slave solve answers invalid_input
  Controller ctl(c.s, c.cell);
  ctl.start(c.qm, c.qs);
  ASSERT_GT(ctl.begin_approach(), 0);
  const Command cmd = ctl.update(Measurement{}, c.s.dt);
  EXPECT_FALSE(cmd.ok);
  EXPECT_EQ(ctl.failure(), Failure::solve);
  EXPECT_NE(ctl.error().find("slave solve"), std::string::npos) << ctl.error();
  EXPECT_EQ(ctl.slave_command(), c.qs);
}

// ---- the runner and its log ----------------------------------------------------------------------------------------

TEST(TickLog, RefusesARecordBeyondItsCapacity) {
  TickLog log(3);
  const Q z = Q::Zero();
  const TickRecord r{0.0, 0, z, z, z, z, Vec3::Zero(), Vec3::Zero(), 0.0, 0.0, 0.0, 0.0, false, Pose3::Identity()};
  EXPECT_TRUE(log.push(r) && log.push(r) && log.push(r));
  while (log.size() < log.capacity()) log.push(r);  // reserve may round up
  EXPECT_FALSE(log.push(r));
  EXPECT_EQ(log.size(), log.capacity());
}

TEST(Runner, AFullLogStopsTheRunAndSaysSo) {
  Cell cell(scenario(), 5);
  ASSERT_TRUE(cell.run.start()) << cell.run.error();
  const std::size_t cap = cell.run.log().capacity();
  EXPECT_FALSE(cell.run.hold(1.0, 0));
  EXPECT_EQ(cell.run.failure(), Failure::log);
  EXPECT_NE(cell.run.error().find("the log is full (" + std::to_string(cap) + " ticks)"), std::string::npos)
      << cell.run.error();
  EXPECT_EQ(cell.run.log().size(), cap);
}

TEST(Runner, ALogThatCannotBeAllocatedFailsTheStartAndSaysSo) {
  Cell cell(scenario(), std::numeric_limits<std::size_t>::max() / 2);  // beyond vector's max_size
  EXPECT_FALSE(cell.run.start());
  EXPECT_EQ(cell.run.failure(), Failure::log);
  EXPECT_NE(cell.run.error().find("cannot allocate the log"), std::string::npos) << cell.run.error();
}

TEST(Runner, TheLogBoundCapsEverySegmentAtTheLongestStage) {
  Options o;  // a 0.1 mm pitch and 40 mm of feed: 400 turns for the nut wrist to undo on the way home
  o.period_ms = 1;
  o.pitch_mm = 0.1;
  o.feed_mm = 39.9;
  o.feed_speed_mm = 0.0667;
  o.ramp_s = 0.3;
  const Scenario s = make_scenario(o);
  const std::size_t bound = run_tick_bound(s, cell_with_continuous_nut_wrist());
  // The feed (599 s) and the move home (934 s uncapped) count 600 s at most each; the other segments about 170 s.
  // With the move home uncapped the bound is 1,710 s of ticks, capped 1,370 s.
  EXPECT_LE(double(bound) * s.dt, 2 * kMaxStageSeconds + 200.0);
}

TEST(Runner, TheLogBoundHoldsEveryTickOfRunsOfEveryShape) {
  struct Case {
    const char* what;
    Options o;
  };
  std::vector<Case> cases(6);
  cases[0].what = "default";
  cases[1].what = "1 ms period, 2 mm feed";
  cases[1].o.period_ms = 1;
  cases[1].o.feed_mm = 2;
  cases[2].what = "20 mm at 0.5 mm/s, 1 mm pitch";
  cases[2].o.feed_mm = 20;
  cases[2].o.feed_speed_mm = 0.5;
  cases[2].o.pitch_mm = 1;
  cases[3].what = "three times the kinematic errors, seed 4";
  cases[3].o.error_scale = 3;
  cases[3].o.seed = 4;
  cases[4].what = "no adjustment: the feed jams";
  cases[4].o.adjust = false;
  cases[5].what = "90 % marker dropout: too few frames";
  cases[5].o.dropout = 0.9;
  for (const Case& c : cases) {
    const Scenario s = make_scenario(c.o);
    SimulatedPlant plant(s, cell_with_continuous_nut_wrist());
    const RunResult r = BoltNutRun(c.o, s, plant, nullptr, false).run();
    const std::size_t bound = run_tick_bound(s, cell_with_continuous_nut_wrist());
    std::printf("%-42s %6zu ticks, log capacity %6zu (%.1fx)\n", c.what, r.log.size(), bound,
                double(bound) / double(r.log.size()));
    EXPECT_EQ(r.failure.find("log is full"), std::string::npos) << c.what;
    EXPECT_LE(r.log.size(), bound) << c.what;
    EXPECT_GT(r.log.size(), 1000u) << c.what;
    if (r.assembled()) {
      EXPECT_LE(bound, 4 * r.log.size()) << c.what << ": a bound this loose wastes memory";
    }
  }
}

// ---- no allocation in a tick ----------------------------------------------------------------------------------------

TEST(BoltNutTick, TheCounterSeesMallocNewAndAStringThatOutgrowsItsBuffer) {
  if (!kCounting) GTEST_SKIP() << "the sanitizers' runtimes interpose malloc: counted in the plain builds";
  EXPECT_EQ(allocations([] { free(malloc(16)); }), 1);
  EXPECT_EQ(allocations([] { delete[] new volatile int[4]; }), 1);
  EXPECT_EQ(allocations([] { std::string t(100, 'x'); }), 1);
  EXPECT_EQ(allocations([] { std::vector<Q> v(3); }), 1);
}

TEST(BoltNutTick, NoTickOfAnySegmentAllocates) {
  if (!kCounting) GTEST_SKIP() << "the sanitizers' runtimes interpose malloc: counted in the plain builds";
  Cell cell(scenario());
  Runner& run = cell.run;
  Controller& ctl = cell.ctl;
  const Scenario& s = cell.s;
  ASSERT_TRUE(run.start()) << run.error();
  // registration-like: joint moves of the master, holds, averages of tracker frames
  for (int k = 0; k < Scenario::kRegistrationPoses; ++k) {
    Q q = s.home + s.registration_offsets[k];
    for (int i = 0; i < 6; ++i) {  // inside the limits by 0.1 rad, as the program's registration
      const auto& l = cell.nominal.master().joint(i).limits();
      q(i) = std::clamp(q(i), l.lower + 0.1, l.upper - 0.1);
    }
    EXPECT_EQ(worst_tick(run, ctl.begin_move(q, ctl.slave_command(), 1.0), 0), 0) << "move " << k;
    EXPECT_EQ(worst_tick(run, ctl.begin_hold(0.3), 0), 0) << "hold " << k;
    ot::MarkerFrame avg;
    EXPECT_EQ(allocations([&] { avg = run.average_frames(s.registration_frames, 0); }), 0) << "average " << k;
    ctl.adjustment().add_registration_pose(avg, q);
  }
  ASSERT_GE(ctl.adjustment().register_tracker(), 0.0);
  // stage 1 and 2: both arms to the start, the cooperative approach
  const ClosedChain cc;
  EXPECT_EQ(worst_tick(run, ctl.begin_move(cc.qm, cc.qs, s.start_time), 1), 0);
  EXPECT_EQ(worst_tick(run, ctl.begin_approach(), 2), 0);
  // stage 3: a measurement while holding
  ToolPoses m;
  EXPECT_EQ(allocations([&] { m = run.measure_averaged(s.measure_frames, 3); }), 0);
  EXPECT_TRUE(m.ok);
  // stage 4: the closed-loop feed
  coopkin::Grasp<double> gap;
  gap.r = Vec3(0, 0, s.engage_gap);
  const coopkin::ScrewFeedProfile<double> feed(coopkin::ScrewCoupling<double>(s.pitch), gap, s.feed, s.feed_speed,
                                               s.ramp);
  const long corrections0 = ctl.adjustment().corrections();
  EXPECT_EQ(worst_tick(run, ctl.begin_feed(feed, true), 4), 0);
  EXPECT_GT(ctl.adjustment().corrections() - corrections0, 500);  // the closed loop did run
  ctl.keep_correction();
  EXPECT_EQ(worst_tick(run, ctl.begin_hold(0.5), 5), 0);
  EXPECT_TRUE(run.error().empty()) << run.error();
  EXPECT_GT(run.log().size(), 3000u);
}

TEST(BoltNutTick, AWholeRunsAllocationsDoNotGrowWithItsTicks) {
  if (!kCounting) GTEST_SKIP() << "the sanitizers' runtimes interpose malloc: counted in the plain builds";
  // The same run with a feed twice as long: about 1,000 more ticks, the same allocations (all of them outside the
  // ticks: the stages' messages, the log and the plant set up once, the result).
  long allocs[2];
  std::size_t ticks[2];
  for (int i = 0; i < 2; ++i) {
    Options o;
    o.feed_mm = i == 0 ? 10 : 20;
    const Scenario s = make_scenario(o);
    SimulatedPlant plant(s, cell_with_continuous_nut_wrist());
    BoltNutRun run(o, s, plant, nullptr, false);
    RunResult r;
    allocs[i] = allocations([&] { r = run.run(); });
    ASSERT_TRUE(r.assembled()) << r.failure;
    ticks[i] = r.log.size();
  }
  EXPECT_GT(ticks[1], ticks[0] + 900);
  EXPECT_EQ(allocs[0], allocs[1]) << "ticks " << ticks[0] << " and " << ticks[1];
  EXPECT_GT(allocs[0], 10) << "the counter sees the run's set-up (68 when this was written)";
  EXPECT_LT(allocs[0], 2000) << "allocations of a whole run";
}

}  // namespace
