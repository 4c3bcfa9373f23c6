// SPDX-License-Identifier: BSD-3-Clause
// Limits held as constraints (CooperationOptions::hold_limits, Saturation in the Null Space, detail/saturation.hpp):
// redundant slaves following master plans stay inside their limits, the task is scaled only where no joint set can
// meet it (checked against an exact feasibility test of the one-dimensional null space), the acceleration integrates
// to the velocity while joints saturate and release, a 6-joint slave scales its task by the limiting joint's ratio,
// and options and sizes at their bounds answer with a status and finite rates.
#include <cstdio>

#include <Eigen/LU>

#include "redundant_plans.hpp"
#include "robots.hpp"
#include "support.hpp"

namespace coopkin {
namespace test {
namespace {

using V6 = Eigen::Matrix<double, 6, 1>;
using V7 = Eigen::Matrix<double, 7, 1>;
using M67 = Eigen::Matrix<double, 6, 7>;

/// Smallest distance of q inside its limits, as a fraction of the half range (negative: outside).
template <int N>
double limit_margin(const Chain<double, N>& c, const Eigen::Matrix<double, N, 1>& q) {
  double worst = 1;
  for (int i = 0; i < c.size(); ++i) {
    const auto& l = c.joint(i).limits();
    const double h = 0.5 * (l.upper - l.lower);
    worst = std::min({worst, (q(i) - l.lower) / h, (l.upper - q(i)) / h});
  }
  return worst;
}

/// The velocity box of one joint, written here from the documentation of hold_limits (not from the library's
/// code): the speed limit, q + qdot h within [lower, upper], and the braking distance to either limit.
std::pair<double, double> velocity_box(const JointLimits<double>& l, double q, double h) {
  double lo = -l.velocity, hi = l.velocity;
  if (h > 0) {
    hi = std::min(hi, (l.upper - q) / h);
    lo = std::max(lo, (l.lower - q) / h);
  }
  if (std::isfinite(l.acceleration)) {
    if (l.upper > q) hi = std::min(hi, std::sqrt(2 * l.acceleration * (l.upper - q)));
    if (l.lower < q) lo = std::max(lo, -std::sqrt(2 * l.acceleration * (q - l.lower)));
  }
  if (q >= l.upper) hi = std::min(hi, 0.0);  // on or past a limit: not further out
  if (q <= l.lower) lo = std::max(lo, 0.0);
  return {lo, hi};
}

/// The 10 s scenario of test_redundancy (24 plans: a UR5e master swinging by up to 0.35 rad, an iiwa14 or Panda
/// slave mid-range but for one joint at 85 % of its half range), each a closed pair at tau = 0.
struct Scenario {
  Plan plan;
  V7 qs0;
  Graspd grasp;
  CooperativePair<double, 6, 7> pair;
};

std::vector<Scenario> scenarios() {
  const auto master = robots::ur5e<double>();
  std::vector<Scenario> out;
  for (const Chain<double, 7>& slave : {robots::iiwa14<double>(), robots::panda<double>()}) {
    std::mt19937_64 rng(1217);
    for (int k = 0; k < 12; ++k) {
      const Plan plan = random_plan(rng, master, 0.35);
      V7 qs0 = mid_range_q(slave, rng, 0.6);
      const int j = k % 7;
      const auto& l = slave.joint(j).limits();
      const double side = (k / 7) % 2 == 0 ? 1.0 : -1.0;
      qs0(j) = 0.5 * (l.lower + l.upper) + side * 0.85 * 0.5 * (l.upper - l.lower);
      Graspd g;
      g.r = Vector3<double>(0, 0, 0.1);
      const Pose<double> base =
          forward_kinematics(master, plan.q(0)) * g.pose() * forward_kinematics(slave, qs0).inverse();
      out.push_back(Scenario{plan, qs0, g, CooperativePair<double, 6, 7>(master, slave, base)});
    }
  }
  return out;
}

/// The plans of the two whole-run tests: all 24, or every third under the sanitizers (kSanitized).
std::vector<Scenario> sampled_scenarios() {
  std::vector<Scenario> all = scenarios(), out;
  for (std::size_t k = 0; k < all.size(); ++k)
    if (!kSanitized || k % 3 == 0) out.push_back(all[k]);
  return out;
}

CooperationOptions<double> holding(NullSpaceObjective objective = NullSpaceObjective::none) {
  CooperationOptions<double> o;
  o.pose_gain = 40;
  o.hold_limits = true;
  o.null_space.objective = objective;
  o.null_space.gain = objective == NullSpaceObjective::none ? 0.0 : 2.0;
  return o;
}

/// One run of a plan runner that slows the master when the slave reports a task scale below 1 (the use
/// hold_limits documents): each tick the master is solved at scale s (recovering toward 1 at 0.5/s); a result with
/// task_scale < 1 lowers s by that factor and the tick is solved again (up to 4 times). The slave integrates
/// q += dt qdot + dt^2 qddot / 2 (the second term only when the acceleration's task is whole) and takes the commanded
/// qdot as its next state. Per tick, `check` sees the inputs and the first result.
struct RunStats {
  bool usable{true};
  double tau{0};           ///< plan time reached [s]
  double min_margin{1};    ///< over every tick
  double max_residual{0};  ///< closure residual after ticks whose result was ok()
  double min_scale{1};
  int flagged_ticks{0};     ///< ticks whose final result has a limit flag
  int flagged_ok_ticks{0};  ///< of those, ticks solved exactly (status ok) at full task scale, from a state inside
};

template <typename Check>
RunStats run(const Scenario& sc, const CooperationOptions<double>& o, double seconds, Check&& check) {
  RunStats r;
  V7 q = sc.qs0, qd = V7::Zero();
  double s = 1;
  const double dt = 1e-3;
  for (int i = 0; i < static_cast<int>(seconds / dt); ++i) {
    double s_try = std::min(1.0, s + 0.5 * dt);
    auto res = slave_rates(sc.pair, sc.plan.state(r.tau, s_try), ArmState<double, 7>(q, qd), sc.grasp, o);
    check(r.tau, s_try, q, qd, res);
    for (int rep = 0; rep < 4 && usable(res.status) && res.diagnostics.task_scale < 1; ++rep) {
      s_try *= res.diagnostics.task_scale;
      res = slave_rates(sc.pair, sc.plan.state(r.tau, s_try), ArmState<double, 7>(q, qd), sc.grasp, o);
    }
    if (!usable(res.status)) {
      r.usable = false;
      return r;
    }
    s = s_try;
    r.min_scale = std::min(r.min_scale, s);
    const bool whole =
        res.status == Status::ok && res.diagnostics.task_scale == 1 && res.diagnostics.acceleration_task_scale == 1;
    if (res.limits.any()) {
      ++r.flagged_ticks;
      // A state the integration left beyond a limit by rounding (it cannot step by less than an ulp) is flagged as
      // given: not the solve's doing.
      if (whole && limit_margin(sc.pair.slave(), q) >= 0) ++r.flagged_ok_ticks;
    }
    // The acceleration as feed-forward only when it is whole (a scaled one is not the velocity's derivative).
    q += dt * res.qdot;
    if (res.diagnostics.acceleration_task_scale == 1) q += 0.5 * dt * dt * res.qddot;
    qd = res.qdot;
    r.tau += s * dt;
    r.min_margin = std::min(r.min_margin, limit_margin(sc.pair.slave(), q));
    if (res.ok())
      r.max_residual = std::max(r.max_residual,
                                constraint_residual(sc.pair, ArmState(sc.plan.q(r.tau)), ArmState(q), sc.grasp).norm());
  }
  return r;
}

auto no_check = [](double, double, const V7&, const V7&, const SlaveRatesResult<double, 7>&) {};

/// The measure: in the runs where the minimum-norm solution leaves a joint range, holding the limits keeps
/// every joint inside in all of them (the infeasible stretches slow the plan instead), with and without limit
/// avoidance in the null space.
TEST(HoldLimits, RedundantPlansStayInsideWhereMinimumNormLeaves) {
  int runs = 0, leaves = 0, held = 0, held_avoid = 0, slowed = 0, full = 0;
  double worst_plain = 1, worst_held = 1, worst_avoid = 1, worst_residual = 0, worst_full_residual = 0,
         lowest_scale = 1;
  for (const Scenario& sc : sampled_scenarios()) {
    CooperationOptions<double> plain;
    plain.pose_gain = 40;
    const RunStats a = run(sc, plain, 10, no_check);
    if (!a.usable) continue;  // the plan crosses a singularity of this slave: not this test's subject
    ++runs;
    if (a.min_margin >= 0) continue;
    ++leaves;
    worst_plain = std::min(worst_plain, a.min_margin);
    for (NullSpaceObjective obj : {NullSpaceObjective::none, NullSpaceObjective::joint_limit_avoidance}) {
      const RunStats b = run(sc, holding(obj), 10, no_check);
      ASSERT_TRUE(b.usable);
      // Inside to the integration's rounding: the second-order step of a joint on its position box.
      const bool inside = b.min_margin > -1e-6;
      EXPECT_TRUE(inside) << "margin " << b.min_margin;
      EXPECT_EQ(b.flagged_ok_ticks, 0) << "an exact, full-task result broke a limit";
      if (obj == NullSpaceObjective::none) {
        held += inside;
        worst_held = std::min(worst_held, b.min_margin);
        slowed += b.min_scale < 1;
        full += b.tau >= 10 - 1e-9;
        if (b.tau >= 10 - 1e-9) worst_full_residual = std::max(worst_full_residual, b.max_residual);
      } else {
        held_avoid += inside;
        worst_avoid = std::min(worst_avoid, b.min_margin);
      }
      lowest_scale = std::min(lowest_scale, b.min_scale);
      worst_residual = std::max(worst_residual, b.max_residual);
    }
  }
  std::printf(
      "[ hold limits ] %d 10-s runs; minimum norm left a joint range in %d (worst margin %.3f); holding the "
      "limits kept every joint inside in %d of them (worst margin %.1e), %d with limit avoidance (worst "
      "%.1e); %d slowed the plan (lowest scale %.3f), %d ran it at full speed; closure residual after ok() "
      "ticks %.2e (%.2e in the runs at full speed)\n",
      runs, leaves, worst_plain, held, worst_held, held_avoid, worst_avoid, slowed, lowest_scale, full, worst_residual,
      worst_full_residual);
  EXPECT_GE(leaves, kSanitized ? 2 : 8) << "the scenario must make the minimum-norm solution leave its limits";
  EXPECT_EQ(held, leaves);
  EXPECT_EQ(held_avoid, leaves);
  EXPECT_GE(full, 1) << "some runs must be feasible at full speed with joints saturated";
  EXPECT_GE(slowed, 1) << "some runs must need the plan slowed";
  EXPECT_LT(worst_full_residual, 1e-6);
  EXPECT_LT(worst_residual, 1e-4);  // measured 3.7e-6: drift while the plan is stalled, closed again by pose_gain
}

/// SNS scales the task only where no joint set meets it. For a 7-joint slave the rates meeting the full task are
/// x(lambda) = J^+ b + lambda n (n spans the null space of J), so feasibility within the velocity boxes is an
/// interval intersection, exact and independent of the solver: every tick where that interval is non-empty must be
/// solved at task_scale 1 within the boxes, every tick where it is empty must report task_scale < 1.
TEST(HoldLimits, ScalesOnlyWhenNoJointSetMeetsTheTask) {
  int feasible = 0, infeasible = 0, saturated = 0, missed = 0, scaled_feasible = 0, unscaled_infeasible = 0;
  double worst_box = 0;
  for (const Scenario& sc : sampled_scenarios()) {
    CooperationOptions<double> o = holding();
    o.pose_gain = 0;  // the task is then the demanded twist alone: b = J x for the minimum-norm x
    CooperationOptions<double> mn = o;
    mn.hold_limits = false;
    mn.check_limits = false;
    auto check = [&](double tau, double s, const V7& q, const V7& qd, const SlaveRatesResult<double, 7>& res) {
      if (res.status != Status::ok || limit_margin(sc.pair.slave(), q) < 0) return;
      const auto m = slave_rates(sc.pair, sc.plan.state(tau, s), ArmState<double, 7>(q, qd), sc.grasp, mn);
      if (m.status != Status::ok) return;
      const M67 J = jacobian(sc.pair.slave(), q);
      const Eigen::FullPivLU<M67> lu(J);
      if (lu.rank() != 6) return;
      const V7 n = lu.kernel().col(0).normalized();
      double lam_lo = -1e300, lam_hi = 1e300;
      int out_of_box = 0;
      for (int i = 0; i < 7; ++i) {
        const auto [lo, hi] = velocity_box(sc.pair.slave().joint(i).limits(), q(i), o.limit_horizon);
        const double x = m.qdot(i);
        if (x > hi || x < lo) ++out_of_box;
        worst_box = std::max(worst_box, std::max(res.qdot(i) - hi, lo - res.qdot(i)));
        if (std::abs(n(i)) < 1e-12) {
          if (x > hi || x < lo) lam_lo = 1e300;
          continue;
        }
        const double a = (lo - x) / n(i), b = (hi - x) / n(i);
        lam_lo = std::max(lam_lo, std::min(a, b));
        lam_hi = std::min(lam_hi, std::max(a, b));
      }
      const double width = lam_hi - lam_lo;
      if (width > 1e-9) {
        ++feasible;
        saturated += out_of_box > 0;
        if (res.diagnostics.task_scale < 1) ++scaled_feasible;
      } else if (width < -1e-9) {
        ++infeasible;
        if (res.diagnostics.task_scale == 1) ++unscaled_infeasible;
      }
    };
    const RunStats r = run(sc, o, 10, check);
    (void)r;
  }
  missed = scaled_feasible + unscaled_infeasible;
  std::printf(
      "[ hold limits ] %d ticks feasible (%d of them with the minimum-norm rates outside a box), %d "
      "infeasible; scaled although feasible: %d, unscaled although infeasible: %d; worst box excess %.1e\n",
      feasible, saturated, infeasible, scaled_feasible, unscaled_infeasible, worst_box);
  EXPECT_GE(saturated, kSanitized ? 200 : 1000) << "the runs must exercise saturation";
  EXPECT_GE(infeasible, kSanitized ? 20 : 100) << "the runs must reach infeasible ticks";
  EXPECT_EQ(unscaled_infeasible, 0);
  EXPECT_EQ(missed, 0);
  EXPECT_LE(worst_box, 1e-12);
}

/// qddot is the time derivative of qdot while joints saturate, and qdot stays continuous as they switch. Along
/// q' = qdot(t, q) (RK4, 1 ms, the master at full speed, no feedback, joint centering in the null space), at every
/// 10th step: the central difference of qdot over t +- 1e-6 s along the motion against qddot(t, q, qdot), wherever
/// the set of joints on a velocity box is the same at the three points (the test's own boxes) and no acceleration
/// limit binds; and over the step that follows, |qdot(t + h) - qdot(t)| / h against |qddot| (a jump of qdot where a
/// joint saturates or is released would be of order 1/h).
TEST(HoldLimits, AccelerationIsTheDerivativeOfTheVelocityWhileJointsSaturate) {
  int points = 0, active_points = 0, steps = 0;
  double worst = 0, worst_active = 0, worst_jump = 0;
  for (const Scenario& sc : scenarios()) {
    CooperationOptions<double> o = holding(NullSpaceObjective::joint_centering);
    o.pose_gain = 0;
    o.check_limits = false;
    auto velocity = [&](double t, const V7& q) {
      return slave_velocity(sc.pair, sc.plan.state(t), ArmState<double, 7>(q), sc.grasp, o);
    };
    // Bit i: joint i on a side of its velocity box.
    auto on_box = [&](const V7& q, const V7& v) {
      unsigned set = 0;
      for (int i = 0; i < 7; ++i) {
        const auto [lo, hi] = velocity_box(sc.pair.slave().joint(i).limits(), q(i), o.limit_horizon);
        if (std::abs(v(i) - hi) < 1e-9 || std::abs(v(i) - lo) < 1e-9) set |= 1u << i;
      }
      return set;
    };
    const double h = 1e-3, d = 1e-6;
    V7 q = sc.qs0;
    for (int k = 0; k < 5000; ++k) {  // 5 s
      const double t = k * h;
      const auto v0 = velocity(t, q);
      if (v0.status != Status::ok || v0.diagnostics.task_scale < 1) break;  // not this test's subject
      if (k % 10 == 0) {
        const auto r = slave_rates(sc.pair, sc.plan.state(t), ArmState<double, 7>(q, v0.qdot), sc.grasp, o);
        const V7 qp = q + d * v0.qdot, qm = q - d * v0.qdot;
        const auto vp = velocity(t + d, qp), vm = velocity(t - d, qm);
        const unsigned set = on_box(q, v0.qdot);
        bool acc_bound = false;
        for (int i = 0; i < 7; ++i)
          acc_bound |= std::abs(std::abs(r.qddot(i)) - sc.pair.slave().joint(i).limits().acceleration) < 1e-9;
        if (r.status == Status::ok && vp.diagnostics.task_scale == 1 && vm.diagnostics.task_scale == 1 &&
            r.diagnostics.acceleration_task_scale == 1 && !acc_bound) {
          const V7 fd = (vp.qdot - vm.qdot) / (2 * d);
          if (on_box(qp, vp.qdot) == set && on_box(qm, vm.qdot) == set) {
            const double e = (fd - r.qddot).norm() / std::max(1.0, r.qddot.norm());
            ++points;
            worst = std::max(worst, e);
            if (set != 0) {
              ++active_points;
              worst_active = std::max(worst_active, e);
            }
          }
        }
      }
      const V7 k1 = v0.qdot, k2 = velocity(t + h / 2, q + h / 2 * k1).qdot,
               k3 = velocity(t + h / 2, q + h / 2 * k2).qdot, k4 = velocity(t + h, q + h * k3).qdot;
      q += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      if (k % 10 == 0) {
        const auto r = slave_rates(sc.pair, sc.plan.state(t),
                                   ArmState<double, 7>(q - h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), v0.qdot), sc.grasp, o);
        const auto v1 = velocity(t + h, q);
        if (v1.status == Status::ok) {
          ++steps;
          worst_jump = std::max(worst_jump, (v1.qdot - v0.qdot).norm() / (h * (1 + r.qddot.norm())));
        }
      }
    }
  }
  std::printf(
      "[ hold limits ] qddot against the central difference of qdot: %d points, %d with joints on their "
      "velocity boxes: worst relative error %.1e (%.1e on the boxes); over %d steps of 1 ms, |dqdot| / (h (1 + "
      "|qddot|)) at most %.2f\n",
      points, active_points, worst, worst_active, steps, worst_jump);
  EXPECT_GE(active_points, 100);
  EXPECT_LT(worst, 1e-6);
  EXPECT_LT(worst_active, 1e-6);
  EXPECT_LT(worst_jump, 10.0);  // measured 2.4; a jump of qdot would show as 1 / h = 1000 times its size
}

/// A 6-joint slave has no freedom: holding the limits scales the whole demanded motion by the largest s that keeps
/// every joint in its box, s = min_i (side_i / qdot_i) of the unconstrained solution, and says so.
TEST(HoldLimits, SixJointSlaveScalesItsTask) {
  const auto cell = models::powercube_cell<double>();
  using Q = Eigen::Matrix<double, 6, 1>;
  const Q qm = (Q() << -0.61, 1.82, -1.13, 0.83, -0.89, -0.61).finished();
  const Q qs = (Q() << 0.33, 1.29, -0.59, -0.49, -0.76, 0.37).finished();
  const Graspd g = closing_grasp(cell, ArmState<double, 6>(qm), ArmState<double, 6>(qs));
  int scaled = 0;
  for (double speed : {0.01, 0.5, 2.0, 8.0}) {
    const ArmState<double, 6> m(qm, Q::Constant(speed), Q::Zero());
    CooperationOptions<double> free_opt, hold;
    hold.hold_limits = true;
    const auto a = slave_velocity(cell, m, ArmState<double, 6>(qs), g, free_opt);
    const auto b = slave_velocity(cell, m, ArmState<double, 6>(qs), g, hold);
    ASSERT_EQ(a.status, Status::ok);
    ASSERT_EQ(b.status, Status::ok);
    double s = 1;
    for (int i = 0; i < 6; ++i) {
      const auto [lo, hi] = velocity_box(cell.slave().joint(i).limits(), qs(i), hold.limit_horizon);
      if (a.qdot(i) > hi) s = std::min(s, hi / a.qdot(i));
      if (a.qdot(i) < lo) s = std::min(s, lo / a.qdot(i));
    }
    EXPECT_NEAR(b.diagnostics.task_scale, s, 1e-12) << speed;
    EXPECT_LT((b.qdot - s * a.qdot).norm(), 1e-12 * (1 + a.qdot.norm())) << speed;
    EXPECT_TRUE(b.limits.none()) << speed;
    EXPECT_EQ(b.ok(), s == 1) << speed;
    EXPECT_EQ(a.limits.none(), s == 1) << speed;
    scaled += s < 1;
  }
  EXPECT_GE(scaled, 2);
}

/// The rates x(lambda) = x0 + lambda n of a 7-joint slave that meet a task exactly, within boxes [lo_i, hi_i]: the
/// width of the interval of lambda (negative: none), n the unit null vector of J.
double feasible_width(const V7& x0, const V7& n, const V7& lo, const V7& hi) {
  double lam_lo = -1e300, lam_hi = 1e300;
  for (int i = 0; i < 7; ++i) {
    if (std::abs(n(i)) < 1e-12) {
      if (x0(i) > hi(i) || x0(i) < lo(i)) return -1;
      continue;
    }
    const double a = (lo(i) - x0(i)) / n(i), b = (hi(i) - x0(i)) / n(i);
    lam_lo = std::max(lam_lo, std::min(a, b));
    lam_hi = std::min(lam_hi, std::max(a, b));
  }
  return lam_hi - lam_lo;
}

/// slave_acceleration on its own holds the acceleration boxes (|qddot| within the acceleration limit, the speed and
/// position looked ahead by limit_horizon; the test's own boxes from the documentation), Panda slaves (they carry
/// acceleration limits) in random states: where some qddot meeting the task fits the boxes (the exact interval test
/// above), the result meets the whole task within them; where none does, it reports task_scale < 1.
TEST(HoldLimits, SlaveAccelerationHoldsItsBoxes) {
  int broke = 0, held = 0, scaled = 0, wrong = 0;
  for (const Scenario& sc : scenarios()) {
    if (sc.pair.slave().joint(0).limits().acceleration == std::numeric_limits<double>::infinity()) continue;  // iiwa
    std::mt19937_64 rng(7);
    for (int k = 0; k < 200; ++k) {
      const double tau = uniform(rng, 0, 10), s = uniform(rng, 2, 8);
      const V7 q = mid_range_q(sc.pair.slave(), rng, 0.9);
      V7 qd;
      for (int i = 0; i < 7; ++i) qd(i) = uniform(rng, -0.3, 0.3) * sc.pair.slave().joint(i).limits().velocity;
      const Graspd g = closing_grasp(sc.pair, ArmState(sc.plan.q(tau)), ArmState(q));
      CooperationOptions<double> plain, hold;
      hold.hold_limits = true;
      const auto a = slave_acceleration(sc.pair, sc.plan.state(tau, s), ArmState<double, 7>(q, qd), g, plain);
      const auto b = slave_acceleration(sc.pair, sc.plan.state(tau, s), ArmState<double, 7>(q, qd), g, hold);
      if (a.status != Status::ok || b.status != Status::ok) continue;
      if (a.limits.none()) {  // nothing to hold: the same answer
        EXPECT_EQ(b.diagnostics.task_scale, 1);
        EXPECT_LT((a.qddot - b.qddot).norm(), 1e-9 * (1 + a.qddot.norm()));
        continue;
      }
      ++broke;
      V7 lo, hi;
      const double h = hold.limit_horizon;
      for (int i = 0; i < 7; ++i) {
        const auto& l = sc.pair.slave().joint(i).limits();
        lo(i) = std::max({-l.acceleration, (-l.velocity - qd(i)) / h, 2 * (l.lower - q(i) - qd(i) * h) / (h * h)});
        hi(i) = std::min({l.acceleration, (l.velocity - qd(i)) / h, 2 * (l.upper - q(i) - qd(i) * h) / (h * h)});
      }
      const Eigen::FullPivLU<M67> lu(jacobian(sc.pair.slave(), q));
      const double width = feasible_width(a.qddot, lu.kernel().col(0).normalized(), lo, hi);
      if (b.diagnostics.task_scale == 1) {
        ++held;
        EXPECT_TRUE(b.limits.none()) << to_string(b.limits.kinds());
        EXPECT_LT(b.diagnostics.residual_norm, 1e-9 * (1 + b.qddot.norm()));
        wrong += width < -1e-9;
      } else {
        ++scaled;
        wrong += width > 1e-9;
      }
    }
  }
  std::printf(
      "[ hold limits ] slave_acceleration, Panda: %d random states broke a limit unconstrained; %d held at "
      "the full task, %d scaled; %d disagree with the exact feasibility test\n",
      broke, held, scaled, wrong);
  EXPECT_GE(held, 3);
  EXPECT_GE(scaled, 3);
  EXPECT_EQ(wrong, 0);
}

/// Options and sizes at their bounds: no limits at all (the same rates as without holding), a horizon of 0 or
/// huge, 6, 7 and 33 joints (run-time sizes), and refused inputs keep their statuses.
TEST(HoldLimits, OptionsAndSizesAtTheirBounds) {
  const auto pc = models::powercube_cell<double>();
  using Q = Eigen::Matrix<double, 6, 1>;
  const Q qm = (Q() << -0.61, 1.82, -1.13, 0.83, -0.89, -0.61).finished();
  const Q qs = (Q() << 0.33, 1.29, -0.59, -0.49, -0.76, 0.37).finished();
  const Graspd g = closing_grasp(pc, ArmState<double, 6>(qm), ArmState<double, 6>(qs));
  const ArmState<double, 6> m(qm, Q::Constant(3.0), Q::Constant(-1.0)), s(qs, Q::Constant(0.2));
  for (double h : {0.0, 1e-9, 0.1, 1e300}) {
    CooperationOptions<double> o;
    o.hold_limits = true;
    o.limit_horizon = h;
    const auto r = slave_rates(pc, m, s, g, o);
    EXPECT_TRUE(usable(r.status)) << h;
    EXPECT_TRUE(detail::all_finite(r.qdot) && detail::all_finite(r.qddot)) << h;
    EXPECT_GE(r.diagnostics.task_scale, 0);
    EXPECT_LE(r.diagnostics.task_scale, 1);
    EXPECT_TRUE(r.limits.none() || r.diagnostics.task_scale < 1) << h << " " << to_string(r.limits.kinds());
  }
  CooperationOptions<double> o;
  o.hold_limits = true;
  EXPECT_EQ(slave_rates(pc, ArmState<double, 6>(Q::Constant(NAN)), s, g, o).status, Status::non_finite_input);
  EXPECT_EQ(slave_rates(pc, m, ArmState<double, 6>(qs), g, o).limits.none(), true);
  // The symmetric solve holds limits in the weighted priority; under relative_first it says it does not.
  DualTaskOptions<double> d = aligned_options<double>(g.rotation().transpose());
  d.hold_limits = true;
  EXPECT_TRUE(d.valid());
  d.priority = DualTaskPriority::relative_first;
  EXPECT_FALSE(d.valid());
  EXPECT_EQ(dual_task_rates(pc, m, s, dual_task_motion(pc, m, s, d), d).status, Status::invalid_input);
  // Unlimited joints: holding changes nothing.
  {
    typename Chain<double, 7>::Joints js = robots::hostile7<double>().joints();
    for (auto& j : js) j = Joint<double>::revolute(j.origin(), j.axis());
    const Chain<double, 7> unl(js, robots::hostile7<double>().tool());
    const V7 q7 = (V7() << 0.3, -0.4, 0.5, 0.6, -0.7, 0.8, 0.2).finished();
    const CooperativePair<double, 6, 7> pair(pc.master(), unl, Pose<double>::Identity());
    const Graspd g7 = closing_grasp(pair, ArmState<double, 6>(qm), ArmState<double, 7>(q7));
    CooperationOptions<double> plain = o;
    plain.hold_limits = false;
    const ArmState<double, 7> s7(q7, V7::Constant(0.1));
    const auto a = slave_rates(pair, m, s7, g7, plain), b = slave_rates(pair, m, s7, g7, o);
    EXPECT_EQ(a.status, b.status);
    EXPECT_LT((a.qdot - b.qdot).norm(), 1e-13 * (1 + a.qdot.norm()));
    EXPECT_LT((a.qddot - b.qddot).norm(), 1e-12 * (1 + a.qddot.norm()));
    EXPECT_EQ(b.diagnostics.task_scale, 1);
  }
  // 33 joints at run time, every joint with tight speed limits: bounded, finite, scaled or held.
  {
    constexpr int X = Eigen::Dynamic;
    typename Chain<double, X>::Joints js;
    for (int i = 0; i < 33; ++i) {
      Pose<double> p = Pose<double>::Identity();
      p.translation() = Vector3<double>(0.03, 0, 0.02);
      p.linear() = Eigen::AngleAxisd(0.3 * i, Vector3<double>(1, 0.5, 0.2).normalized()).toRotationMatrix();
      js.push_back(Joint<double>::revolute(p, Vector3<double>::UnitZ(), JointLimits<double>{-1, 1, 0.05, 1}));
    }
    Chain<double, X> master(typename Chain<double, X>::Joints(pc.master().joints().begin(), pc.master().joints().end()),
                            pc.master().tool());
    const CooperativePair<double, X, X> pair(master, Chain<double, X>(js), Pose<double>::Identity());
    const Eigen::VectorXd q33 = Eigen::VectorXd::Constant(33, 0.1);
    const Graspd g33 = closing_grasp(pair, ArmState<double, X>(Eigen::VectorXd(qm)), ArmState<double, X>(q33));
    SlaveSolver<double, X, X> solver(pair);
    const ArmState<double, X> mx(Eigen::VectorXd(qm), Eigen::VectorXd::Constant(6, 0.5), Eigen::VectorXd::Zero(6));
    const ArmState<double, X> sx(q33, Eigen::VectorXd::Zero(33));
    const auto& r = solver.rates(mx, sx, g33, o);
    EXPECT_TRUE(usable(r.status)) << to_string(r.status);
    EXPECT_TRUE(detail::all_finite(r.qdot) && detail::all_finite(r.qddot));
    EXPECT_TRUE(r.limits.none() || r.diagnostics.task_scale < 1) << to_string(r.limits.kinds());
    for (int i = 0; i < 33; ++i) EXPECT_LE(std::abs(r.qdot(i)), 0.05 * (1 + 1e-12)) << i;
    std::printf("[ hold limits ] 33 joints, speed limit 0.05 rad/s: task scale %.4f, status %s\n",
                r.diagnostics.task_scale, to_string(r.status));
  }
}

/// Regressions of a hostile review, each on the state it found (the review's reproducers, tests/test_saturation.cpp).
/// The free functions on run-time-sized chains (what load_urdf gives) sized their buffers only in SlaveSolver: with
/// hold_limits they wrote past empty vectors. They must answer as the solver and the fixed-size call do.
TEST(HoldLimits, FreeFunctionsOnRunTimeSizesAnswerAsTheFixedSizeCall) {
  constexpr int X = Eigen::Dynamic;
  auto dyn = [](const auto& c) {
    return Chain<double, X>(typename Chain<double, X>::Joints(c.joints().begin(), c.joints().end()), c.tool());
  };
  const CooperativePair<double, 6, 7> fixed(robots::ur5e<double>(), robots::panda<double>(), Pose<double>::Identity());
  const CooperativePair<double, X, X> pair(dyn(fixed.master()), dyn(fixed.slave()), Pose<double>::Identity());
  Eigen::VectorXd qm(6), qdm(6), qs(7);
  qm << 0.1, -1.2, 1.3, -0.5, 0.7, 0.2;
  qs << 0.3, 0.2, -0.4, -1.6, 0.5, 1.8, 0.3;
  const Graspd g = closing_grasp(pair, ArmState<double, X>(qm), ArmState<double, X>(qs));
  CooperationOptions<double> o;
  o.hold_limits = true;
  SlaveSolver<double, X, X> solver(pair);
  for (double speed : {0.3, 3.0}) {  // no limit active, and joints saturating
    qdm << 0.2, -0.1, 0.3, 0.1, -0.2, 0.25;
    qdm *= speed;
    const ArmState<double, X> m(qm, qdm, Eigen::VectorXd::Constant(6, 0.5)), s(qs, Eigen::VectorXd::Constant(7, 0.1));
    const ArmState<double, 6> m6(V6(qm), V6(qdm), V6::Constant(0.5));
    const ArmState<double, 7> s7(V7(qs), V7::Constant(0.1));
    const auto v = slave_velocity(pair, m, s, g, o);
    const auto a = slave_acceleration(pair, m, s, g, o);
    const auto r = slave_rates(pair, m, s, g, o);
    const auto r6 = slave_rates(fixed, m6, s7, g, o);
    const auto& rs = solver.rates(m, s, g, o);
    EXPECT_EQ(r.status, r6.status);
    EXPECT_EQ(r.diagnostics.task_scale, r6.diagnostics.task_scale);
    EXPECT_LT((r.qdot - r6.qdot).norm(), 1e-12 * (1 + r6.qdot.norm())) << speed;
    EXPECT_LT((r.qddot - r6.qddot).norm(), 1e-10 * (1 + r6.qddot.norm())) << speed;
    EXPECT_LT((rs.qdot - r.qdot).norm(), 1e-12 * (1 + r.qdot.norm())) << speed;
    EXPECT_LT((v.qdot - r.qdot).norm(), 1e-12 * (1 + r.qdot.norm())) << speed;
    EXPECT_TRUE(usable(a.status) && detail::all_finite(a.qddot)) << speed;
  }
}

/// A joint on its limit does not move further out, at every horizon (with limit_horizon = 0 the braking side was
/// dropped at q = upper and the joint ran out at full speed, 102 of 200 master directions answering ok()); a joint
/// with lower = upper does not move at all.
TEST(HoldLimits, AJointOnItsLimitDoesNotMoveFurtherOut) {
  const auto slave = robots::panda<double>();
  const CooperativePair<double, 6, 7> pair(robots::ur5e<double>(), slave, Pose<double>::Identity());
  std::mt19937_64 rng(11);
  V7 q;
  q << slave.joint(0).limits().upper, 0.2, -0.4, -1.6, 0.5, 1.8, 0.3;
  const Eigen::Matrix<double, 6, 1> qm = (Eigen::Matrix<double, 6, 1>() << 0.1, -1.2, 1.3, -0.5, 0.7, 0.2).finished();
  const Graspd g = closing_grasp(pair, ArmState<double, 6>(qm), ArmState<double, 7>(q));
  int moved_out = 0, answered = 0;
  for (double h : {0.0, 0.1}) {
    CooperationOptions<double> o;
    o.hold_limits = true;
    o.limit_horizon = h;
    for (int k = 0; k < 200; ++k) {
      V6 qdm;
      for (int i = 0; i < 6; ++i) qdm(i) = uniform(rng, -1, 1);
      const auto r = slave_velocity(pair, ArmState<double, 6>(qm, qdm), ArmState<double, 7>(q), g, o);
      if (!usable(r.status)) continue;
      ++answered;
      moved_out += r.qdot(0) > 0;
    }
  }
  EXPECT_GE(answered, 300);
  EXPECT_EQ(moved_out, 0);
  // lower = upper = q: pinned
  typename Chain<double, 7>::Joints js = slave.joints();
  JointLimits<double> pin = js[2].limits();
  pin.lower = pin.upper = 0.3;
  js[2] = Joint<double>::revolute(js[2].origin(), js[2].axis(), pin);
  const Chain<double, 7> pinned(js, slave.tool());
  const CooperativePair<double, 6, 7> pp(robots::ur5e<double>(), pinned, Pose<double>::Identity());
  V7 qp = q;
  qp(0) = 0.1;
  qp(2) = 0.3;
  const Graspd gp = closing_grasp(pp, ArmState<double, 6>(qm), ArmState<double, 7>(qp));
  CooperationOptions<double> o;
  o.hold_limits = true;
  o.limit_horizon = 0;
  for (int k = 0; k < 50; ++k) {
    V6 qdm;
    for (int i = 0; i < 6; ++i) qdm(i) = uniform(rng, -1, 1);
    const auto r = slave_velocity(pp, ArmState<double, 6>(qm, qdm), ArmState<double, 7>(qp), gp, o);
    if (usable(r.status)) {
      EXPECT_EQ(r.qdot(2), 0.0) << k;
    }
  }
}

/// A hostile review's open finding: at task scale 0 with no feedback a null-space objective drove a joint past its
/// limit where zero motion fits every box (1 to 6 of 1,000 random 7-joint states, flagged). From a state inside its
/// limits, q_dot = 0 is in every velocity box, so with pose_gain 0 a held velocity must never carry a speed or
/// position flag, whatever the master's speed and the objective.
TEST(HoldLimits, TheNullSpaceObjectiveNeverBreaksABoxZeroMotionFits) {
  int answered = 0, flagged = 0, zero_scale = 0;
  std::mt19937_64 rng(29);
  for (const Chain<double, 7>& slave : {robots::iiwa14<double>(), robots::panda<double>()}) {
    const CooperativePair<double, 6, 7> pair(robots::ur5e<double>(), slave, Pose<double>::Identity());
    for (NullSpaceObjective obj : {NullSpaceObjective::joint_centering, NullSpaceObjective::joint_limit_avoidance}) {
      CooperationOptions<double> o;
      o.hold_limits = true;
      o.null_space.objective = obj;
      o.null_space.gain = 5;
      for (int k = 0; k < (kSanitized ? 300 : 3000); ++k) {
        V7 q = mid_range_q(slave, rng, 0.98);
        for (int m = 0; m < 2; ++m) {  // two joints on a limit: the task gives way entirely in many directions
          const int j = static_cast<int>(uniform(rng, 0, 6.999));
          const auto& l = slave.joint(j).limits();
          q(j) = uniform(rng, 0, 1) < 0.5 ? l.lower : l.upper;
        }
        const V6 qm = (V6() << 0.1, -1.2, 1.3, -0.5, 0.7, 0.2).finished();
        V6 qdm;
        for (int i = 0; i < 6; ++i) qdm(i) = uniform(rng, -1, 1) * (k % 2 == 0 ? 4.0 : 0.5);
        const Graspd g = closing_grasp(pair, ArmState<double, 6>(qm), ArmState<double, 7>(q));
        const auto r = slave_velocity(pair, ArmState<double, 6>(qm, qdm), ArmState<double, 7>(q), g, o);
        if (!usable(r.status)) continue;
        ++answered;
        zero_scale += r.diagnostics.task_scale == 0;
        flagged += r.limits.any();
      }
    }
  }
  std::printf("[ hold limits ] null-space objective: %d random states answered, %d at task scale 0, %d flagged\n",
              answered, zero_scale, flagged);
  EXPECT_GE(zero_scale, kSanitized ? 5 : 50) << "the states must reach task scale 0";
  EXPECT_EQ(flagged, 0);
}

/// Float: the 7-joint scenario's first runs hold the boxes too.
TEST(HoldLimits, FloatHoldsTheBoxes) {
  const auto master = robots::ur5e<float>();
  const auto slave = robots::panda<float>();
  const std::vector<Scenario> scs = scenarios();
  int flagged = 0, ticks = 0, scaled = 0;
  for (int k = 12; k < 16; ++k) {  // Panda runs
    const Scenario& sc = scs[static_cast<std::size_t>(k)];
    Pose<float> base = sc.pair.slave_base().cast<float>();
    const CooperativePair<float, 6, 7> pair(master, slave, base);
    Grasp<float> g;
    g.r = Vector3<float>(0, 0, 0.1f);
    CooperationOptions<float> o;
    o.hold_limits = true;
    o.pose_gain = 40;
    Eigen::Matrix<float, 7, 1> q = sc.qs0.cast<float>(), qd = Eigen::Matrix<float, 7, 1>::Zero();
    for (int i = 0; i < 3000; ++i) {
      const double t = i * 1e-3;
      const auto st = sc.plan.state(t);
      const ArmState<float, 6> m(st.q.cast<float>(), st.qdot.cast<float>(), st.qddot.cast<float>());
      const auto r = slave_rates(pair, m, ArmState<float, 7>(q, qd), g, o);
      if (!usable(r.status)) break;
      ++ticks;
      scaled += r.diagnostics.task_scale < 1;
      const bool f = r.limits.any() && r.diagnostics.task_scale == 1 && r.diagnostics.acceleration_task_scale == 1 &&
                     r.status == Status::ok;
      flagged += f;
      for (int j = 0; j < 7; ++j) {
        const auto& l = slave.joint(j).limits();
        EXPECT_LE(std::abs(r.qdot(j)), l.velocity) << j;
      }
      q += 1e-3f * r.qdot + 0.5e-6f * r.qddot;
      qd = r.qdot;
    }
  }
  std::printf(
      "[ hold limits ] float, Panda (the master not slowed): %d ticks, %d scaled, %d exact ticks at both "
      "levels' full task flagged\n",
      ticks, scaled, flagged);
  EXPECT_GE(ticks, 3000);
  EXPECT_EQ(flagged, 0);
}

// ---- The symmetric solve holding both arms' limits (DualTaskOptions::hold_limits) ----------------------------

using V13 = Eigen::Matrix<double, 13, 1>;
using M12x13 = Eigen::Matrix<double, 12, 13>;

/// A symmetric plan in plan time tau: the absolute frame swings about its start (by lin [m] along u and ang [rad]
/// about k, O2 axes, sin(w tau)), the grasp (the relative pose) stays.
struct DualPlan {
  DualTaskMotion<double> start;
  Vector3<double> u, k;
  double lin{0}, ang{0}, w{1};
  /// The command at tau, run at the steady scale s (tau_dot = s).
  DualTaskMotion<double> at(double tau, double s = 1) const {
    DualTaskMotion<double> c = start;
    const double sn = std::sin(w * tau), cs = std::cos(w * tau);
    c.absolute.pose.translation() = start.absolute.pose.translation() + lin * sn * u;
    c.absolute.pose.linear() = Eigen::AngleAxisd(ang * sn, k).toRotationMatrix() * start.absolute.pose.linear();
    c.absolute.twist << s * lin * w * cs * u, s * ang * w * cs * k;
    c.absolute.acceleration << -s * s * lin * w * w * sn * u, -s * s * ang * w * w * sn * k;
    c.relative.twist.setZero();
    c.relative.acceleration.setZero();
    return c;
  }
};

/// A UR5e and a 7-joint arm holding one part (13 joints, one redundant degree of freedom): the UR5e within 0.3 rad
/// of an elbow-up pose (its mid-range is the stretched elbow), the 7-joint arm mid-range, one joint (five of the
/// slave's, one of the master's, in turn) at 85 % of its half range; commanded by a DualPlan.
struct DualScenario {
  CooperativePair<double, 6, 7> pair;
  V6 qm0;
  V7 qs0;
  DualPlan plan;
  Matrix3<double> C;  ///< the alignment: the transpose of the grasp's rotation (the aligned angle starts at 0)
};

std::vector<DualScenario> dual_scenarios() {
  const auto master = robots::ur5e<double>();
  std::vector<DualScenario> out;
  for (const Chain<double, 7>& slave : {robots::iiwa14<double>(), robots::panda<double>()}) {
    std::mt19937_64 rng(2412);
    for (int k = 0; k < 10; ++k) {
      V6 qm = (V6() << 0.0, -1.2, 1.5, -1.9, -1.57, 0.0).finished();
      for (int i = 0; i < 6; ++i) qm(i) += uniform(rng, -0.3, 0.3);
      V7 qs = mid_range_q(slave, rng, 0.6);
      const int j = k % 5 == 4 ? 1 : 6 + (2 * k + (slave.joint(0).limits().acceleration == INFINITY ? 0 : 1)) % 7;
      const double side = k % 2 == 0 ? 1.0 : -1.0;
      const JointLimits<double>& l = j < 6 ? master.joint(j).limits() : slave.joint(j - 6).limits();
      (j < 6 ? qm(j) : qs(j - 6)) = 0.5 * (l.lower + l.upper) + side * 0.85 * 0.5 * (l.upper - l.lower);
      Graspd g;
      g.r = Vector3<double>(0, 0, 0.1);
      const Pose<double> base = forward_kinematics(master, qm) * g.pose() * forward_kinematics(slave, qs).inverse();
      const CooperativePair<double, 6, 7> pair(master, slave, base);
      DualPlan p;
      const Matrix3<double> C = g.rotation().transpose();
      p.start = dual_task_motion(pair, ArmState<double, 6>(qm), ArmState<double, 7>(qs), aligned_options<double>(C));
      p.u = Vector3<double>(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1)).normalized();
      p.k = Vector3<double>(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1)).normalized();
      p.lin = uniform(rng, 0.15, 0.3);
      p.ang = uniform(rng, 0.3, 0.6);
      p.w = uniform(rng, 0.8, 1.6);
      out.push_back(DualScenario{pair, qm, qs, p, C});
    }
  }
  return out;
}

/// Smallest distance of both arms' joints inside their limits (limit_margin of each).
double dual_margin(const CooperativePair<double, 6, 7>& pair, const V6& qm, const V7& qs) {
  return std::min(limit_margin(pair.master(), qm), limit_margin(pair.slave(), qs));
}

DualTaskOptions<double> dual_holding(double pose_gain = 40) {
  DualTaskOptions<double> o;
  o.pose_gain = pose_gain;
  o.hold_limits = true;
  return o;
}

/// The runner of `run` for the symmetric solve: the plan slowed by the reported task scale, both arms integrated.
template <typename Check>
RunStats run_dual(const DualScenario& sc, DualTaskOptions<double> o, double seconds, Check&& check) {
  o.alignment = sc.C;
  RunStats r;
  V6 qm = sc.qm0, qdm = V6::Zero();
  V7 qs = sc.qs0, qds = V7::Zero();
  double s = 1;
  const double dt = 2e-3;
  for (int i = 0; i < static_cast<int>(seconds / dt); ++i) {
    double s_try = std::min(1.0, s + 0.5 * dt);
    const ArmState<double, 6> m(qm, qdm);
    const ArmState<double, 7> sl(qs, qds);
    auto res = dual_task_rates(sc.pair, m, sl, sc.plan.at(r.tau, s_try), o);
    check(r.tau, s_try, m, sl, res);
    for (int rep = 0; rep < 4 && usable(res.status) && res.diagnostics.task_scale < 1; ++rep) {
      s_try *= res.diagnostics.task_scale;
      res = dual_task_rates(sc.pair, m, sl, sc.plan.at(r.tau, s_try), o);
    }
    if (!usable(res.status)) {
      r.usable = false;
      return r;
    }
    s = s_try;
    r.min_scale = std::min(r.min_scale, s);
    const bool whole =
        res.status == Status::ok && res.diagnostics.task_scale == 1 && res.diagnostics.acceleration_task_scale == 1;
    if (res.master.limits.any() || res.slave.limits.any()) {
      ++r.flagged_ticks;
      if (whole && dual_margin(sc.pair, qm, qs) >= 0) ++r.flagged_ok_ticks;
    }
    const double a = res.diagnostics.acceleration_task_scale == 1 ? 0.5 * dt * dt : 0.0;
    qm += dt * res.master.qdot + a * res.master.qddot;
    qs += dt * res.slave.qdot + a * res.slave.qddot;
    qdm = res.master.qdot;
    qds = res.slave.qdot;
    r.tau += s * dt;
    r.min_margin = std::min(r.min_margin, dual_margin(sc.pair, qm, qs));
    if (res.ok()) {
      const DualTaskMotion<double> now = dual_task_motion(sc.pair, ArmState<double, 6>(qm), ArmState<double, 7>(qs), o);
      const Pose<double> d = sc.plan.start.relative.pose.inverse() * now.relative.pose;
      r.max_residual = std::max(r.max_residual, d.translation().norm() + Eigen::AngleAxisd(d.linear()).angle());
    }
  }
  return r;
}

auto no_dual_check = [](double, double, const ArmState<double, 6>&, const ArmState<double, 7>&,
                        const DualTaskRatesResult<double, 6, 7>&) {};

/// The symmetric solve's measure: where the weighted minimum-norm rates drive a joint of either arm out of its
/// range, holding the limits keeps both arms inside (slowing the plan where the task cannot be met), and an exact,
/// full-task result never carries a flag; the grasp holds in the ok() ticks. A run ends early where the pair meets a
/// singularity (status singular); its ticks up to there count.
TEST(HoldLimitsDual, RunsStayInsideWhereTheWeightedSolveLeaves) {
  int runs = 0, leaves = 0, held = 0, slowed = 0, full = 0, flagged_ok = 0;
  double worst_plain = 1, worst_held = 1, worst_residual = 0, lowest = 1;
  const std::vector<DualScenario> all = dual_scenarios();
  for (std::size_t k = 0; k < all.size(); ++k) {
    if (kSanitized && k % 3 != 0) continue;
    const DualScenario& sc = all[k];
    DualTaskOptions<double> plain;
    plain.pose_gain = 40;
    const RunStats a = run_dual(sc, plain, 6, no_dual_check);
    ++runs;
    if (a.min_margin >= 0) continue;
    ++leaves;
    worst_plain = std::min(worst_plain, a.min_margin);
    const RunStats b = run_dual(sc, dual_holding(), 6, no_dual_check);
    const bool inside = b.min_margin > -1e-6;
    EXPECT_TRUE(inside) << "scenario " << k << " margin " << b.min_margin;
    held += inside;
    flagged_ok += b.flagged_ok_ticks;
    worst_held = std::min(worst_held, b.min_margin);
    slowed += b.min_scale < 1;
    full += b.tau >= 6 - 1e-9;
    lowest = std::min(lowest, b.min_scale);
    worst_residual = std::max(worst_residual, b.max_residual);
  }
  std::printf(
      "[ hold limits, symmetric ] %d 6-s runs; the weighted solve left a joint range in %d (worst margin %.3f); "
      "holding kept both arms inside in %d (worst margin %.1e); %d slowed the plan (lowest scale %.3f), %d ran "
      "at full speed; exact full-task ticks flagged: %d; grasp error after ok() ticks %.2e\n",
      runs, leaves, worst_plain, held, worst_held, slowed, lowest, full, flagged_ok, worst_residual);
  EXPECT_GE(leaves, kSanitized ? 1 : 4) << "the scenario must make the weighted solve leave its limits";
  EXPECT_EQ(held, leaves);
  EXPECT_EQ(flagged_ok, 0);
  EXPECT_GE(slowed, 1) << "some runs must need the plan slowed";
  EXPECT_LT(worst_residual, 2e-3);  // Euler steps of 2 ms at up to 0.6 m/s, closed again by pose_gain
}

/// With 13 joints and 12 rows the rates meeting the whole command are x(lambda) = x_mn + lambda n: feasibility
/// within both arms' velocity boxes (the test's own, from the documentation) is an interval test. Every feasible
/// tick of the held runs must be solved at task scale 1 within the boxes, every infeasible one scaled.
TEST(HoldLimitsDual, ScalesOnlyWhenNoJointSetMeetsTheTask) {
  int feasible = 0, saturated = 0, infeasible = 0, wrong = 0;
  double worst_box = 0;
  const std::vector<DualScenario> all = dual_scenarios();
  for (std::size_t k = 0; k < all.size(); ++k) {
    if (kSanitized && k % 3 != 0) continue;
    const DualScenario& sc = all[k];
    DualTaskOptions<double> o = dual_holding(0);
    o.alignment = sc.C;
    DualTaskOptions<double> mn = o;
    mn.hold_limits = false;
    mn.check_limits = false;
    auto check = [&](double tau, double s, const ArmState<double, 6>& m, const ArmState<double, 7>& sl,
                     const DualTaskRatesResult<double, 6, 7>& res) {
      if (res.status != Status::ok || dual_margin(sc.pair, m.q, sl.q) < 0) return;
      const auto u = dual_task_rates(sc.pair, m, sl, sc.plan.at(tau, s), mn);
      if (u.status != Status::ok) return;
      const M12x13 J = dual_task_jacobian(sc.pair, m, sl, o);
      const Eigen::FullPivLU<M12x13> lu(J);
      if (lu.rank() != 12) return;
      const V13 n = lu.kernel().col(0).normalized();
      V13 x0, x, lo, hi;
      x0 << u.master.qdot, u.slave.qdot;
      x << res.master.qdot, res.slave.qdot;
      int out = 0;
      for (int i = 0; i < 13; ++i) {
        const JointLimits<double>& l =
            i < 6 ? sc.pair.master().joint(i).limits() : sc.pair.slave().joint(i - 6).limits();
        std::tie(lo(i), hi(i)) = velocity_box(l, i < 6 ? m.q(i) : sl.q(i - 6), o.limit_horizon);
        out += x0(i) > hi(i) || x0(i) < lo(i);
        worst_box = std::max({worst_box, x(i) - hi(i), lo(i) - x(i)});
      }
      double lam_lo = -1e300, lam_hi = 1e300;
      for (int i = 0; i < 13; ++i) {
        if (std::abs(n(i)) < 1e-12) {
          if (x0(i) > hi(i) || x0(i) < lo(i)) lam_lo = 1e300;
          continue;
        }
        const double a = (lo(i) - x0(i)) / n(i), b = (hi(i) - x0(i)) / n(i);
        lam_lo = std::max(lam_lo, std::min(a, b));
        lam_hi = std::min(lam_hi, std::max(a, b));
      }
      const double width = lam_hi - lam_lo;
      if (width > 1e-9) {
        ++feasible;
        saturated += out > 0;
        wrong += res.diagnostics.task_scale < 1;
      } else if (width < -1e-9) {
        ++infeasible;
        wrong += res.diagnostics.task_scale == 1;
      }
    };
    (void)run_dual(sc, o, 6, check);
  }
  std::printf(
      "[ hold limits, symmetric ] %d ticks feasible (%d with the minimum-norm rates outside a box), %d "
      "infeasible; %d disagree with the exact test; worst box excess %.1e\n",
      feasible, saturated, infeasible, wrong, worst_box);
  EXPECT_GE(saturated, kSanitized ? 20 : 100) << "the runs must exercise saturation";
  EXPECT_GE(infeasible, kSanitized ? 2 : 10) << "the runs must reach infeasible ticks";
  EXPECT_EQ(wrong, 0);
  EXPECT_LE(worst_box, 1e-12);
}

/// qddot is the time derivative of qdot while joints of either arm saturate (as the master/slave test above): along
/// q' = qdot(t, q) (RK4, 1 ms, no feedback, joint centering in the null space), the central difference of qdot over
/// t +- 1e-6 s against qddot wherever the set of joints on a velocity box is the same at the three points.
TEST(HoldLimitsDual, AccelerationIsTheDerivativeOfTheVelocityWhileJointsSaturate) {
  int points = 0, active = 0;
  double worst = 0, worst_active = 0;
  const std::vector<DualScenario> all = dual_scenarios();
  for (std::size_t k = 0; k < all.size(); ++k) {
    const DualScenario& sc = all[k];
    DualTaskOptions<double> o = dual_holding(0);
    o.alignment = sc.C;
    o.null_space.objective = NullSpaceObjective::joint_centering;
    o.null_space.gain = 2;
    o.check_limits = false;
    auto rates = [&](double t, const V13& q, const V13& qd) {
      return dual_task_rates(sc.pair, ArmState<double, 6>(V6(q.head<6>()), V6(qd.head<6>())),
                             ArmState<double, 7>(V7(q.tail<7>()), V7(qd.tail<7>())), sc.plan.at(t), o);
    };
    auto velocity = [&](double t, const V13& q) {
      const auto r = rates(t, q, V13::Zero());
      V13 v;
      v << r.master.qdot, r.slave.qdot;
      return std::make_pair(r, v);
    };
    auto on_box = [&](const V13& q, const V13& v) {
      unsigned set = 0;
      for (int i = 0; i < 13; ++i) {
        const JointLimits<double>& l =
            i < 6 ? sc.pair.master().joint(i).limits() : sc.pair.slave().joint(i - 6).limits();
        const auto [lo, hi] = velocity_box(l, q(i), o.limit_horizon);
        if (std::abs(v(i) - hi) < 1e-9 || std::abs(v(i) - lo) < 1e-9) set |= 1u << i;
      }
      return set;
    };
    const double h = 1e-3, d = 1e-6;
    V13 q;
    q << sc.qm0, sc.qs0;
    for (int step = 0; step < 3000; ++step) {
      const double t = step * h;
      const auto [r0, v0] = velocity(t, q);
      if (r0.status != Status::ok || r0.diagnostics.task_scale < 1) break;
      if (step % 10 == 0) {
        const auto r = rates(t, q, v0);
        const V13 qp = q + d * v0, qm = q - d * v0;
        const auto [rp, vp] = velocity(t + d, qp);
        const auto [rm, vm] = velocity(t - d, qm);
        bool acc_bound = false;
        for (int i = 0; i < 13; ++i) {
          const JointLimits<double>& l =
              i < 6 ? sc.pair.master().joint(i).limits() : sc.pair.slave().joint(i - 6).limits();
          acc_bound |= std::abs(std::abs(i < 6 ? r.master.qddot(i) : r.slave.qddot(i - 6)) - l.acceleration) < 1e-9;
        }
        const unsigned set = on_box(q, v0);
        if (r.status == Status::ok && rp.diagnostics.task_scale == 1 && rm.diagnostics.task_scale == 1 &&
            r.diagnostics.acceleration_task_scale == 1 && !acc_bound && on_box(qp, vp) == set &&
            on_box(qm, vm) == set) {
          V13 a;
          a << r.master.qddot, r.slave.qddot;
          const double e = ((vp - vm) / (2 * d) - a).norm() / std::max(1.0, a.norm());
          ++points;
          worst = std::max(worst, e);
          if (set != 0) {
            ++active;
            worst_active = std::max(worst_active, e);
          }
        }
      }
      const V13 k1 = v0, k2 = velocity(t + h / 2, q + h / 2 * k1).second,
                k3 = velocity(t + h / 2, q + h / 2 * k2).second, k4 = velocity(t + h, q + h * k3).second;
      q += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
  }
  std::printf(
      "[ hold limits, symmetric ] qddot against the central difference of qdot: %d points, %d with joints on "
      "their velocity boxes: worst relative error %.1e (%.1e on the boxes)\n",
      points, active, worst, worst_active);
  EXPECT_GE(active, 15);  // every scenario, also under the sanitizers: the points on the boxes come from a few
  EXPECT_LT(worst, 1e-6);
  EXPECT_LT(worst_active, 1e-6);
}

/// A hostile review: a held result's residuals are against the command as scaled, at any scale. A command 1e20 times
/// too fast is scaled by about 1e-20 and the rates meet s b to rounding; residual_norm read 1.5 (bv - (1 - s) b
/// cancels), now the parts are kept apart. Both formulations.
TEST(HoldLimits, ResidualsHoldAtAnyTaskScale) {
  const std::vector<DualScenario> all = dual_scenarios();
  const DualScenario& sc = all[1];
  for (double mag : {1.0, 1e4, 1e20, 1e150}) {
    DualTaskOptions<double> o = dual_holding();
    o.alignment = sc.C;
    o.accel_stiffness = 100;  // (accel_damping's feed-forward k_d s b would need more than the acceleration limits)
    DualTaskMotion<double> cmd = sc.plan.at(0);  // at the state's pose: no feedback to give way
    cmd.absolute.twist *= mag;
    cmd.absolute.acceleration *= mag;
    const auto r = dual_task_rates(sc.pair, ArmState<double, 6>(sc.qm0), ArmState<double, 7>(sc.qs0), cmd, o);
    ASSERT_TRUE(usable(r.status)) << mag;
    EXPECT_LE(r.diagnostics.task_scale, 1.0) << mag;
    EXPECT_LT(r.diagnostics.residual_norm, 1e-9) << mag;
    EXPECT_LT(r.diagnostics.acceleration_residual_norm, 1e-6) << mag;
    EXPECT_LT(r.absolute_residual_norm + r.relative_residual_norm, 2e-9) << mag;
    // The master/slave solve on the same pair, the master 1e20 times too fast.
    CooperationOptions<double> c;
    c.hold_limits = true;
    c.pose_gain = 40;
    c.accel_damping = 20;
    const Graspd g = closing_grasp(sc.pair, ArmState<double, 6>(sc.qm0), ArmState<double, 7>(sc.qs0));
    const V6 qdm = (V6() << 0.2, -0.1, 0.3, 0.1, -0.2, 0.25).finished() * mag;
    const auto m = slave_rates(sc.pair, ArmState<double, 6>(sc.qm0, qdm, V6::Zero()),
                               ArmState<double, 7>(sc.qs0, V7::Zero()), g, c);
    ASSERT_TRUE(usable(m.status)) << mag;
    EXPECT_LT(m.diagnostics.residual_norm, 1e-9) << mag;
    std::printf(
        "[ hold limits ] command x %.0e: symmetric scale %.2e, residual %.1e; master/slave scale %.2e, "
        "residual %.1e\n",
        mag, r.diagnostics.task_scale, r.diagnostics.residual_norm, m.diagnostics.task_scale,
        m.diagnostics.residual_norm);
  }
}

/// Sizes, weights and scalars: a 6+6 pair has no freedom and scales the whole command by the limiting joint's ratio;
/// uneven arm weights still hold the boxes exactly; run-time sizes (free function and DualTaskSolver) answer as the
/// fixed-size call; float holds the speed limits.
TEST(HoldLimitsDual, SizesWeightsAndFloat) {
  {  // 6 + 6: s = min_i side_i / qdot_i of the unconstrained rates, both arms
    const auto cell = models::powercube_cell<double>();
    const V6 qm = (V6() << -0.61, 1.82, -1.13, 0.83, -0.89, -0.61).finished();
    const V6 qs = (V6() << 0.33, 1.29, -0.59, -0.49, -0.76, 0.37).finished();
    const Graspd g = closing_grasp(cell, ArmState<double, 6>(qm), ArmState<double, 6>(qs));
    DualTaskOptions<double> plain = aligned_options<double>(g.rotation().transpose()), hold = plain;
    hold.hold_limits = true;
    int scaled = 0;
    for (double speed : {0.01, 0.5, 2.0, 8.0}) {
      const ArmState<double, 6> m(qm, V6::Constant(speed)), s(qs);
      const ArmState<double, 6> m0(qm), s0(qs);
      DualTaskMotion<double> cmd = dual_task_motion(cell, m, ArmState<double, 6>(qs, V6::Constant(-speed)), plain);
      cmd.relative = dual_task_motion(cell, m0, s0, plain).relative;
      const auto a = dual_task_rates(cell, m0, s0, cmd, plain), b = dual_task_rates(cell, m0, s0, cmd, hold);
      ASSERT_EQ(a.status, Status::ok);
      ASSERT_EQ(b.status, Status::ok);
      double sc = 1;
      for (int i = 0; i < 12; ++i) {
        const JointLimits<double>& l = i < 6 ? cell.master().joint(i).limits() : cell.slave().joint(i - 6).limits();
        const double x = i < 6 ? a.master.qdot(i) : a.slave.qdot(i - 6);
        const auto [lo, hi] = velocity_box(l, i < 6 ? qm(i) : qs(i - 6), hold.limit_horizon);
        if (x > hi) sc = std::min(sc, hi / x);
        if (x < lo) sc = std::min(sc, lo / x);
      }
      EXPECT_NEAR(b.diagnostics.task_scale, sc, 1e-12) << speed;
      EXPECT_LT((b.master.qdot - sc * a.master.qdot).norm() + (b.slave.qdot - sc * a.slave.qdot).norm(),
                1e-12 * (1 + a.master.qdot.norm() + a.slave.qdot.norm()))
          << speed;
      EXPECT_TRUE(b.master.limits.none() && b.slave.limits.none()) << speed;
      EXPECT_EQ(b.ok(), sc == 1) << speed;
      scaled += sc < 1;
    }
    EXPECT_GE(scaled, 2);
  }
  const std::vector<DualScenario> all = dual_scenarios();
  {  // uneven arm weights: the boxes held in the weighted coordinates are the joints' own
    DualTaskOptions<double> o = dual_holding();
    o.weights.master = 3;
    o.weights.relative_angular = 0.5;
    int flagged_ok = 0, usable_runs = 0;
    double margin = 1;
    for (std::size_t k = 0; k < all.size(); k += 2) {
      const RunStats r = run_dual(all[k], o, kSanitized ? 1 : 3, no_dual_check);
      if (!r.usable) continue;  // a singularity of the pair on the way
      ++usable_runs;
      flagged_ok += r.flagged_ok_ticks;
      margin = std::min(margin, r.min_margin);
    }
    EXPECT_GE(usable_runs, 3);
    EXPECT_EQ(flagged_ok, 0);
    EXPECT_GT(margin, -1e-6);
  }
  {  // run-time sizes
    constexpr int X = Eigen::Dynamic;
    auto dyn = [](const auto& c) {
      return Chain<double, X>(typename Chain<double, X>::Joints(c.joints().begin(), c.joints().end()), c.tool());
    };
    const DualScenario& sc = all[1];
    const CooperativePair<double, X, X> pair(dyn(sc.pair.master()), dyn(sc.pair.slave()), sc.pair.slave_base());
    DualTaskSolver<double, X, X> solver(pair);
    DualTaskOptions<double> o = dual_holding();
    o.alignment = sc.C;
    o.null_space.objective = NullSpaceObjective::joint_limit_avoidance;
    o.null_space.gain = 2;
    for (double s : {0.2, 1.0, 4.0}) {
      const ArmState<double, 6> m6(sc.qm0, V6::Constant(0.1));
      const ArmState<double, 7> s7(sc.qs0, V7::Constant(-0.1));
      const ArmState<double, X> mx(Eigen::VectorXd(sc.qm0), Eigen::VectorXd::Constant(6, 0.1));
      const ArmState<double, X> sx(Eigen::VectorXd(sc.qs0), Eigen::VectorXd::Constant(7, -0.1));
      const DualTaskMotion<double> cmd = sc.plan.at(0.3, s);
      const auto f = dual_task_rates(sc.pair, m6, s7, cmd, o);
      const auto d = dual_task_rates(pair, mx, sx, cmd, o);
      const auto& v = solver.rates(mx, sx, cmd, o);
      for (const auto* r : {&d, &v}) {
        EXPECT_EQ(r->status, f.status) << s;
        EXPECT_EQ(r->diagnostics.task_scale, f.diagnostics.task_scale) << s;
        EXPECT_LT((r->master.qdot - f.master.qdot).norm() + (r->slave.qdot - f.slave.qdot).norm(), 1e-12) << s;
        EXPECT_LT((r->master.qddot - f.master.qddot).norm() + (r->slave.qddot - f.slave.qddot).norm(), 1e-10) << s;
      }
    }
  }
  {  // float: the Panda scenarios, 2 s each, the plan not slowed: every speed within its limit
    int ticks = 0, scaled = 0, over = 0, flagged = 0;
    for (std::size_t k = 10; k < all.size(); ++k) {
      const DualScenario& sc = all[k];
      const CooperativePair<float, 6, 7> pair(robots::ur5e<float>(), robots::panda<float>(),
                                              sc.pair.slave_base().cast<float>());
      DualTaskOptions<float> o;
      o.hold_limits = true;
      o.pose_gain = 40;
      o.alignment = sc.C.cast<float>();
      Eigen::Matrix<float, 6, 1> qm = sc.qm0.cast<float>(), qdm = Eigen::Matrix<float, 6, 1>::Zero();
      Eigen::Matrix<float, 7, 1> qs = sc.qs0.cast<float>(), qds = Eigen::Matrix<float, 7, 1>::Zero();
      for (int i = 0; i < 1000; ++i) {
        const DualTaskMotion<double> c = sc.plan.at(i * 2e-3);
        DualTaskMotion<float> cf;
        cf.absolute.pose = c.absolute.pose.cast<float>();
        cf.absolute.twist = c.absolute.twist.cast<float>();
        cf.absolute.acceleration = c.absolute.acceleration.cast<float>();
        cf.relative.pose = c.relative.pose.cast<float>();
        const auto r = dual_task_rates(pair, ArmState<float, 6>(qm, qdm), ArmState<float, 7>(qs, qds), cf, o);
        if (!usable(r.status)) break;
        ++ticks;
        scaled += r.diagnostics.task_scale < 1;
        flagged += (r.master.limits.any() || r.slave.limits.any()) && r.status == Status::ok &&
                   r.diagnostics.task_scale == 1 && r.diagnostics.acceleration_task_scale == 1;
        for (int j = 0; j < 6; ++j) over += std::abs(r.master.qdot(j)) > pair.master().joint(j).limits().velocity;
        for (int j = 0; j < 7; ++j) over += std::abs(r.slave.qdot(j)) > pair.slave().joint(j).limits().velocity;
        qm += 2e-3f * r.master.qdot;
        qs += 2e-3f * r.slave.qdot;
        qdm = r.master.qdot;
        qds = r.slave.qdot;
      }
    }
    std::printf(
        "[ hold limits, symmetric ] float, Panda, the plans not slowed: %d ticks, %d scaled, %d over a speed limit, "
        "%d exact full-task ticks flagged\n",
        ticks, scaled, over, flagged);
    EXPECT_GE(ticks, 5000);
    EXPECT_GE(scaled, 10) << "the runs must need the limits held";
    EXPECT_EQ(over, 0);
    EXPECT_EQ(flagged, 0);
  }
}

}  // namespace
}  // namespace test
}  // namespace coopkin
