// SPDX-License-Identifier: BSD-3-Clause
// Example 07's carry (examples/dual_arm_carry.hpp) run to its end on the corpus UR5e and iiwa14, with joint-limit
// avoidance in the iiwa's null space and with the minimum-norm solution: both finish, slowed by the time scaling;
// the avoidance run breaks no position, speed or acceleration limit of either arm and raises the iiwa's worst margin
// above the minimum-norm run's; the grasp drifts by less than kDriftBound in both; no tick is flagged, none without
// an admissible sdot, none trapped.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "dual_arm_carry.hpp"

#ifndef COOPKIN_TEST_DATA_DIR
#error "COOPKIN_TEST_DATA_DIR must name tests/data"
#endif

namespace {

using namespace carry;

/// One arm's worst values over a run: per joint the smallest margin, and the largest ratios |qdot_i| / v_i and
/// |qddot_i| / a_i (1 = at the limit).
template <int N>
struct ArmStats {
  std::array<double, N> margin;
  double speed = 0, accel = 0;
  ArmStats() { margin.fill(1); }
  double worst_margin() const { return *std::min_element(margin.begin(), margin.end()); }
  /// Fold positions in (NaN counts as a broken limit).
  void add_positions(const Chain<double, N>& chain, const JointVector<double, N>& q) {
    for (int i = 0; i < N; ++i) {
      auto& m = margin[static_cast<std::size_t>(i)];
      const double x = joint_margin(chain.joint(i).limits(), q(i));
      m = std::isnan(x) ? -HUGE_VAL : std::min(m, x);
    }
  }
  /// Fold one tick in: q before the step, the commanded rates (NaN counts as above every limit).
  void add(const Chain<double, N>& chain, const JointVector<double, N>& q, const ArmRates<double, N>& r) {
    add_positions(chain, q);
    for (int i = 0; i < N; ++i) {
      const JointLimits<double>& l = chain.joint(i).limits();
      const double sv = std::abs(r.qdot(i)) / l.velocity, sa = std::abs(r.qddot(i)) / l.acceleration;
      speed = std::isnan(sv) ? HUGE_VAL : std::max(speed, sv);
      accel = std::isnan(sa) ? HUGE_VAL : std::max(accel, sa);
    }
  }
};

struct CarryRun {
  bool finished = false;
  int ticks = 0, flagged = 0, empty = 0, trapped = 0;
  double slowest = 1, drift_p = 0, drift_r = 0;
  ArmStats<6> master;
  ArmStats<7> slave;
};

CarryRun run(const Cell& cell, const Plan& plan, NullSpaceObjective objective) {
  const DualTaskOptions<double> opts = carry_options(cell, objective);
  CarryState x;
  x.master = ArmState<double, 6>(cell.q_master0, V6::Zero());
  x.slave = ArmState<double, 7>(cell.q_slave0, V7::Zero());
  CarryRun r;
  const auto drift = [&] {
    double dp, dr;
    grasp_drift(cell, plan, x, dp, dr);
    r.drift_p = std::isnan(dp) ? HUGE_VAL : std::max(r.drift_p, dp);
    r.drift_r = std::isnan(dr) ? HUGE_VAL : std::max(r.drift_r, dr);
  };
  for (; x.tau < plan.duration() && r.ticks < kMaxTicks; ++r.ticks) {
    drift();
    r.slowest = std::min(r.slowest, x.s);
    const CarryState before = x;
    CarryTick t;
    if (!carry_tick(cell, plan, opts, x, t)) {
      ADD_FAILURE() << "tick " << r.ticks << ": " << t.failed << " " << to_string(t.failed_status);
      return r;
    }
    r.master.add(cell.pair.master(), before.master.q, t.rates.master);
    r.slave.add(cell.pair.slave(), before.slave.q, t.rates.slave);
    if (!t.rates.ok()) ++r.flagged;
    if (t.step == ScaleStep::empty) ++r.empty;
    if (t.step == ScaleStep::trapped) ++r.trapped;
  }
  drift();
  r.master.add_positions(cell.pair.master(), x.master.q);
  r.slave.add_positions(cell.pair.slave(), x.slave.q);
  r.finished = x.tau >= plan.duration();
  return r;
}

TEST(DualArmCarry, AvoidanceHoldsEveryLimitAndTheGraspOnTheCorpusArms) {
  Cell cell;
  ASSERT_TRUE(make_cell(COOPKIN_TEST_DATA_DIR "/robots/ur5e.urdf", COOPKIN_TEST_DATA_DIR "/robots/iiwa14.urdf", cell));
  const Plan plan = plan_from_start(cell);
  const CarryRun avoid = run(cell, plan, NullSpaceObjective::joint_limit_avoidance);
  const CarryRun plain = run(cell, plan, NullSpaceObjective::none);
  for (const CarryRun* r : {&avoid, &plain}) {
    const char* name = r == &avoid ? "avoidance" : "minimum norm";
    EXPECT_TRUE(r->finished) << name;
    EXPECT_GT(r->ticks * kDt, 1.5 * plan.duration()) << name << ": the time scaling slowed the plan";
    EXPECT_LT(r->slowest, 0.5) << name;
    EXPECT_LE(std::max(r->drift_p, r->drift_r), kDriftBound) << name;
    EXPECT_EQ(r->flagged, 0) << name;
    EXPECT_EQ(r->empty, 0) << name;
    EXPECT_EQ(r->trapped, 0) << name;
  }
  const double tol = 1e-9;  // rounding of the limit arithmetic
  for (double m : {avoid.master.worst_margin(), avoid.slave.worst_margin()}) EXPECT_GE(m, 0.0);
  for (double v : {avoid.master.speed, avoid.master.accel, avoid.slave.speed, avoid.slave.accel}) EXPECT_LE(v, 1 + tol);
  // The null-space objective does something: the iiwa's worst margin is larger, and the plan less slowed.
  EXPECT_GT(avoid.slave.worst_margin(), plain.slave.worst_margin() + 0.05);
  EXPECT_LT(avoid.ticks, plain.ticks);
  std::printf("avoidance: %.3f s, iiwa margin %.3f, |qddot|/a %.3f; minimum norm: %.3f s, margin %.3f\n",
              avoid.ticks * kDt, avoid.slave.worst_margin(), avoid.slave.accel, plain.ticks * kDt,
              plain.slave.worst_margin());
}

TEST(DualArmCarry, AMissingFileOrAnotherArmIsRefused) {
  Cell cell;
  EXPECT_FALSE(
      make_cell(COOPKIN_TEST_DATA_DIR "/robots/no_such.urdf", COOPKIN_TEST_DATA_DIR "/robots/iiwa14.urdf", cell));
  EXPECT_FALSE(make_cell(COOPKIN_TEST_DATA_DIR "/robots/iiwa14.urdf", COOPKIN_TEST_DATA_DIR "/robots/iiwa14.urdf",
                         cell));  // the iiwa as the master: no base_link
}

}  // namespace
