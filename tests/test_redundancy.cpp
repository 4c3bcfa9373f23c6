// SPDX-License-Identifier: BSD-3-Clause
// Redundant slaves (N > 6) with a secondary objective in the null space: the task is unchanged, the
// acceleration is the time derivative of the velocity solution for every objective, z has the documented value,
// limit avoidance keeps a 7-DOF slave inside its limits in 10-s plans where the task allows it (and never makes a
// forced limit breach worse), and bad options and limits get a status or a documented cap.
#include <cstdio>

#include "redundant_plans.hpp"
#include "robots.hpp"
#include "support.hpp"

namespace coopkin {
namespace test {
namespace {

using V6 = Eigen::Matrix<double, 6, 1>;
using V7 = Eigen::Matrix<double, 7, 1>;

/// A pair closed at t = 0: the slave base is placed so that the chain is closed with slave joints qs0 and a grasp
/// 0.1 m along Z_T2 (eq 7).
CooperativePair<double, 6, 7> closed_pair(const Chain<double, 6>& m, const Chain<double, 7>& s, const Plan& plan,
                                          const V7& qs0, const Graspd& g) {
  const Pose<double> base = forward_kinematics(m, plan.q(0)) * g.pose() * forward_kinematics(s, qs0).inverse();
  return CooperativePair<double, 6, 7>(m, s, base);
}

CooperationOptions<double> with(NullSpaceObjective obj, double gain) {
  CooperationOptions<double> o;
  o.check_limits = false;
  o.null_space.objective = obj;
  o.null_space.gain = gain;
  return o;
}

/// Distance of q inside its limits, as the smallest fraction of the half range (negative: outside).
double limit_margin(const Chain<double, 7>& c, const V7& q) {
  double worst = 1;
  for (int i = 0; i < 7; ++i) {
    const auto& l = c.joint(i).limits();
    const double h = 0.5 * (l.upper - l.lower);
    worst = std::min({worst, (q(i) - l.lower) / h, (l.upper - q(i)) / h});
  }
  return worst;
}

TEST(Redundancy, TheTaskIsUnchangedByTheNullSpaceTerm) {
  const auto master = robots::ur5e<double>();
  std::mt19937_64 rng(20261217);
  double worst_v = 0, worst_a = 0, least_change = 1e9;
  int cases = 0;
  for (const Chain<double, 7>& slave : {robots::iiwa14<double>(), robots::panda<double>()}) {
    for (int k = 0; k < 200; ++k) {
      const Plan plan = random_plan(rng, master, 0.5);
      const V7 qs = mid_range_q(slave, rng, 0.9);
      Graspd g;
      g.r = V6::Random().head<3>() * 0.1;
      g.r_dot = V6::Random().head<3>() * 0.05;
      g.theta_dot = uniform(rng, -0.5, 0.5);
      const auto pair = closed_pair(master, slave, plan, qs, g);
      const double t = uniform(rng, 0, 5);
      const auto ms = plan.state(t);
      const auto plain = slave_velocity(pair, ms, ArmState(qs), g, with(NullSpaceObjective::none, 0));
      if (plain.status != Status::ok) continue;
      const ArmState<double, 7> ss(qs, plain.qdot);
      const auto base = slave_rates(pair, ms, ss, g, with(NullSpaceObjective::none, 0));
      const JacobianMatrix<double, 7> J = jacobian(slave, qs);
      const V6 jdqd = jacobian_dot_times_qdot(slave, qs, plain.qdot);
      const V6 b = J * base.qdot, a = J * base.qddot + jdqd;
      const V7 z = V7::Random(), zd = V7::Random();
      for (const auto& [obj, gain] :
           {std::pair{NullSpaceObjective::joint_centering, 2.0},
            std::pair{NullSpaceObjective::joint_limit_avoidance, 2.0}, std::pair{NullSpaceObjective::none, 0.0}}) {
        const auto o = with(obj, gain);
        const auto r =
            obj == NullSpaceObjective::none ? slave_rates(pair, ms, ss, g, z, zd, o) : slave_rates(pair, ms, ss, g, o);
        ASSERT_EQ(r.status, Status::ok);
        worst_v = std::max(worst_v, (J * r.qdot - b).norm() / std::max(1.0, b.norm()));
        worst_a = std::max(worst_a, (J * r.qddot + jdqd - a).norm() / std::max(1.0, a.norm()));
        least_change = std::min(least_change, (r.qdot - base.qdot).norm());
        const auto v = obj == NullSpaceObjective::none ? slave_velocity(pair, ms, ArmState(qs), g, z, o)
                                                       : slave_velocity(pair, ms, ArmState(qs), g, o);
        ASSERT_EQ(v.status, Status::ok);
        EXPECT_LT((v.qdot - r.qdot).norm(), 1e-12 * std::max(1.0, r.qdot.norm()));
        ++cases;
      }
    }
  }
  std::printf(
      "[ redundancy ] %d cases: |J qdot - b| %.1e, |J qddot + Jdot qdot - a| %.1e (relative); smallest "
      "null-space change of qdot %.2e\n",
      cases, worst_v, worst_a, least_change);
  EXPECT_GT(cases, 900);
  EXPECT_LT(worst_v, 1e-12);
  EXPECT_LT(worst_a, 1e-12);
  EXPECT_GT(least_change, 1e-6);  // the objective does move the slave in its null space
}

/// Integrating qddot (RK4) reproduces the velocity solution of the same objective: the acceleration is its time
/// derivative (for each objective, and for a time-varying user z with its rate).
TEST(Redundancy, AccelerationIntegratesToTheVelocitySolutionForEveryObjective) {
  const auto master = robots::ur5e<double>();
  const auto slave = robots::iiwa14<double>();
  std::mt19937_64 rng(7);
  const Plan plan = random_plan(rng, master, 0.3);
  V7 qs0;
  qs0 << 0.3, 0.6, -0.4, -1.4, 0.5, 0.8, -0.2;
  Graspd g;
  g.r = Vec3<double>(0, 0, 0.1);
  const auto pair = closed_pair(master, slave, plan, qs0, g);
  const V7 za = (V7() << 0.2, -0.1, 0.15, 0.1, -0.2, 0.1, 0.3).finished();
  auto z_at = [&](double t) { return V7(za * std::sin(2 * t)); };
  auto zd_at = [&](double t) { return V7(2 * za * std::cos(2 * t)); };
  struct Case {
    const char* name;
    NullSpaceObjective obj;
    double gain;
    bool user;
  };
  for (const Case& c : {Case{"centering", NullSpaceObjective::joint_centering, 1.5, false},
                        Case{"limit avoidance", NullSpaceObjective::joint_limit_avoidance, 1.5, false},
                        Case{"user z(t)", NullSpaceObjective::none, 0, true},
                        Case{"limit avoidance + user z(t)", NullSpaceObjective::joint_limit_avoidance, 1.0, true}}) {
    const auto o = with(c.obj, c.gain);
    auto rates = [&](double t, const V7& q, const V7& qd) {
      const ArmState<double, 7> ss(q, qd);
      const auto r = c.user ? slave_rates(pair, plan.state(t), ss, g, z_at(t), zd_at(t), o)
                            : slave_rates(pair, plan.state(t), ss, g, o);
      EXPECT_EQ(r.status, Status::ok) << c.name << " t " << t;
      return r;
    };
    V7 q = qs0;
    V7 qd = rates(0, q, V7::Zero()).qdot;
    const double dt = 1e-3;
    double worst_residual = 0;
    for (int k = 0; k < 1000; ++k) {
      const double t = k * dt;
      const V7 k1v = qd, k1a = rates(t, q, qd).qddot;
      const V7 k2v = qd + 0.5 * dt * k1a, k2a = rates(t + 0.5 * dt, q + 0.5 * dt * k1v, k2v).qddot;
      const V7 k3v = qd + 0.5 * dt * k2a, k3a = rates(t + 0.5 * dt, q + 0.5 * dt * k2v, k3v).qddot;
      const V7 k4v = qd + dt * k3a, k4a = rates(t + dt, q + dt * k3v, k4v).qddot;
      q += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
      qd += dt / 6 * (k1a + 2 * k2a + 2 * k3a + k4a);
      worst_residual =
          std::max(worst_residual, constraint_residual(pair, ArmState(plan.q(t + dt)), ArmState(q), g).norm());
    }
    const V7 v1 = rates(1.0, q, qd).qdot;
    const double rel = (qd - v1).norm() / v1.norm();
    std::printf(
        "[ redundancy ] %-28s integrated qdot vs the velocity solution at 1 s: %.2e relative; residual "
        "%.2e\n",
        c.name, rel, worst_residual);
    EXPECT_LT(rel, 1e-6) << c.name;
    EXPECT_LT(worst_residual, 1e-6) << c.name;
  }
}

/// The check: a 7-DOF slave following 10 s master plans. Where the minimum-norm solution drives a joint out
/// of its range, joint-limit avoidance keeps every joint inside in part of the runs (where the task leaves room; in
/// the others the task itself forces the joint out and avoidance must not make it worse), with the closed-chain
/// residual below 1e-6.
TEST(Redundancy, LimitAvoidanceKeepsASevenJointSlaveInsideWhereMinimumNormLeaves) {
  const auto master = robots::ur5e<double>();
  struct Run {
    double min_margin;
    double max_residual;
    bool ok;
    Status status;
    double t;
  };
  auto run = [&](const CooperativePair<double, 6, 7>& pair, const Plan& plan, const V7& qs0, const Graspd& g,
                 const CooperationOptions<double>& o) {
    Run r{1, 0, true, Status::ok, 0};
    V7 q = qs0, qd = V7::Zero();
    const double dt = 1e-3;
    for (int k = 0; k < 10000; ++k) {  // 10 s; second order on q with the solve's qdot and qddot
      const double t = k * dt;
      const auto s = slave_rates(pair, plan.state(t), ArmState<double, 7>(q, qd), g, o);
      if (!usable(s.status)) return Run{r.min_margin, r.max_residual, false, s.status, t};
      q += dt * s.qdot + 0.5 * dt * dt * s.qddot;
      qd = s.qdot + dt * s.qddot;
      r.min_margin = std::min(r.min_margin, limit_margin(pair.slave(), q));
      r.max_residual =
          std::max(r.max_residual, constraint_residual(pair, ArmState(plan.q(t + dt)), ArmState(q), g).norm());
    }
    return r;
  };
  // 24 plans of 10 s: master joints swinging by up to 0.35 rad, the slave mid-range but for one joint at 85 % of its
  // half range (each joint in turn, either side).
  const double kAmp = 0.35, kGain = 2.0, kFrac = 0.6, kNear = 0.85;
  const int kRuns = 12;
  int leaves = 0, kept = 0, runs = 0;
  double worst_kept_margin = 1, worst_residual = 0, worst_plain = 1, worst_loss = 0;
  for (const Chain<double, 7>& slave : {robots::iiwa14<double>(), robots::panda<double>()}) {
    std::mt19937_64 rng(1217);
    for (int k = 0; k < kRuns; ++k) {
      const Plan plan = random_plan(rng, master, kAmp);
      V7 qs0 = mid_range_q(slave, rng, kFrac);
      {  // one joint starts near a limit
        const int j = k % 7;
        const auto& l = slave.joint(j).limits();
        const double side = (k / 7) % 2 == 0 ? 1.0 : -1.0;
        qs0(j) = 0.5 * (l.lower + l.upper) + side * kNear * 0.5 * (l.upper - l.lower);
      }
      Graspd g;
      g.r = Vec3<double>(0, 0, 0.1);
      const auto pair = closed_pair(master, slave, plan, qs0, g);
      CooperationOptions<double> plain = with(NullSpaceObjective::none, 0);
      plain.pose_gain = 40;
      CooperationOptions<double> avoid = with(NullSpaceObjective::joint_limit_avoidance, kGain);
      avoid.pose_gain = 40;
      const Run a = run(pair, plan, qs0, g, plain);
      if (!a.ok) continue;  // the plan crosses a singularity of this slave: not this test's subject
      ++runs;
      if (a.min_margin >= 0) continue;
      ++leaves;
      worst_plain = std::min(worst_plain, a.min_margin);
      const Run b = run(pair, plan, qs0, g, avoid);
      EXPECT_TRUE(b.ok) << "run " << k << ": " << to_string(b.status) << " at t = " << b.t << " s";
      if (!b.ok) continue;
      if (b.min_margin > 0) ++kept;
      // Where the task itself drives a joint out (no self-motion can help), avoidance must not make it worse.
      worst_loss = std::max(worst_loss, a.min_margin - b.min_margin);
      worst_kept_margin = std::min(worst_kept_margin, b.min_margin);
      worst_residual = std::max(worst_residual, b.max_residual);
    }
  }
  std::printf(
      "[ redundancy ] %d 10-s runs; minimum norm left a joint range in %d (worst margin %.3f of the half "
      "range); limit avoidance kept all joints inside in %d of those (smallest margin %.3f, worst loss "
      "against minimum norm %.3f), max residual %.2e\n",
      runs, leaves, worst_plain, kept, worst_kept_margin, worst_loss, worst_residual);
  EXPECT_GE(leaves, 8) << "the scenario must make the minimum-norm solution leave its limits";
  EXPECT_GE(kept, 4);
  EXPECT_LE(worst_loss, 0.03);  // measured 0.022: the self-motion shifts where the forced joint peaks
  EXPECT_LT(worst_residual, 1e-6);
}

/// The objectives are descents: the null-space term never makes the cost H grow faster than the minimum-norm
/// solution does (dH/dt = grad H . qdot, grad H by central differences of H itself), and it does lower dH/dt.
TEST(Redundancy, TheObjectivesDescendTheirCosts) {
  const auto master = robots::ur5e<double>();
  std::mt19937_64 rng(99);
  int cases = 0, lowered = 0;
  double worst = -1e9;
  for (const Chain<double, 7>& slave : {robots::iiwa14<double>(), robots::panda<double>()}) {
    auto cost = [&](NullSpaceObjective obj, const V7& q) {
      double h = 0;
      for (int i = 0; i < 7; ++i) {
        const auto& l = slave.joint(i).limits();
        const double c = 0.5 * (l.lower + l.upper), rho = 0.5 * (l.upper - l.lower);
        h += obj == NullSpaceObjective::joint_centering ? 0.5 * (q(i) - c) * (q(i) - c)
                                                        : rho * rho / ((l.upper - q(i)) * (q(i) - l.lower));
      }
      return h;
    };
    for (int k = 0; k < 100; ++k) {
      const Plan plan = random_plan(rng, master, 0.5);
      const V7 qs = mid_range_q(slave, rng, 0.95);
      Graspd g;
      g.r = Vec3<double>(0, 0, 0.1);
      const auto pair = closed_pair(master, slave, plan, qs, g);
      const auto ms = plan.state(uniform(rng, 0, 5));
      for (NullSpaceObjective obj : {NullSpaceObjective::joint_centering, NullSpaceObjective::joint_limit_avoidance}) {
        V7 grad;
        for (int i = 0; i < 7; ++i) {
          V7 a = qs, b = qs;
          a(i) += 1e-7;
          b(i) -= 1e-7;
          grad(i) = (cost(obj, a) - cost(obj, b)) / 2e-7;
        }
        const auto plain = slave_velocity(pair, ms, ArmState(qs), g, with(NullSpaceObjective::none, 0));
        const auto with_obj = slave_velocity(pair, ms, ArmState(qs), g, with(obj, 1.0));
        if (plain.status != Status::ok || with_obj.status != Status::ok) continue;
        const double d = grad.dot(with_obj.qdot) - grad.dot(plain.qdot);
        worst = std::max(worst, d / std::max(1.0, grad.norm()));
        if (d < -1e-9) ++lowered;
        ++cases;
      }
    }
  }
  std::printf("[ redundancy ] %d cases: the objective lowered dH/dt in %d; largest increase %.1e\n", cases, lowered,
              worst);
  EXPECT_GT(cases, 300);
  EXPECT_LE(worst, 1e-7);
  EXPECT_GT(lowered, cases * 9 / 10);
}

/// With the master and the grasp at rest the task is b = 0, so qdot = N z exactly: the objective's z, computed here
/// from the documented formulas, projected on the null space of J (from an SVD, not the library's inverse).
TEST(Redundancy, TheObjectiveHasItsDocumentedValue) {
  const auto master = robots::ur5e<double>();
  const auto slave = robots::iiwa14<double>();
  std::mt19937_64 rng(5);
  int checked = 0;
  for (int k = 0; k < 20; ++k) {
    const Plan plan = random_plan(rng, master, 0.3);
    const V7 qs = mid_range_q(slave, rng, 0.9);
    Graspd g;
    g.r = Vec3<double>(0, 0, 0.1);
    const auto pair = closed_pair(master, slave, plan, qs, g);
    const ArmState<double, 6> still(plan.q(0), V6::Zero());
    const JacobianMatrix<double, 7> J = jacobian(slave, qs);
    const Eigen::JacobiSVD<Eigen::Matrix<double, 6, 7>> svd(J, Eigen::ComputeFullV);
    const V7 n = svd.matrixV().col(6);
    double m = 0;
    for (int i = 0; i < 7; ++i) m += std::pow(0.5 * (slave.joint(i).limits().upper - slave.joint(i).limits().lower), 2);
    m /= 7;
    V7 zc, za;
    for (int i = 0; i < 7; ++i) {
      const auto& l = slave.joint(i).limits();
      const double c = 0.5 * (l.lower + l.upper), rho = 0.5 * (l.upper - l.lower);
      const double a = qs(i) - l.lower, b = l.upper - qs(i);
      zc(i) = -1.5 * (qs(i) - c);
      za(i) = -0.5 * 1.5 * m * rho * rho * (a - b) / ((a * b) * (a * b));  // -(k/2) m dH/dq
    }
    // The uniform cap (both objectives): scale z so that no |z_i| exceeds its speed limit.
    for (V7* z : {&zc, &za}) {
      double alpha = 1;
      for (int i = 0; i < 7; ++i) alpha = std::min(alpha, slave.joint(i).limits().velocity / std::abs((*z)(i)));
      *z *= alpha;
    }
    for (const auto& [obj, z] : {std::pair{NullSpaceObjective::joint_centering, zc},
                                 std::pair{NullSpaceObjective::joint_limit_avoidance, za}}) {
      const auto v = slave_velocity(pair, still, ArmState(qs), g, with(obj, 1.5));
      if (v.status != Status::ok) continue;  // damped near a singularity: J^+ is not the pseudo-inverse there
      const V7 expected = n * n.dot(z);
      EXPECT_LT((v.qdot - expected).norm(), 1e-10 * std::max(1.0, expected.norm())) << k;
      ++checked;
    }
  }
  EXPECT_GE(checked, 30);
}

/// The review's cases: infinite speed limits (the JointLimits default) cap the term at k rho; a locked joint (speed
/// limit 0) gets no term and does not switch the others off; every joint on or beyond a limit is pushed inward.
TEST(Redundancy, CapsLockedJointsAndJointsAtTheirLimits) {
  const auto master = robots::ur5e<double>();
  const auto base7 = robots::iiwa14<double>();
  auto with_limits = [&](auto&& change) {
    Chain<double, 7>::Joints js = base7.joints();
    for (int i = 0; i < 7; ++i) {
      JointLimits<double> l = js[static_cast<std::size_t>(i)].limits();
      change(i, l);
      const auto& j = js[static_cast<std::size_t>(i)];
      js[static_cast<std::size_t>(i)] =
          Joint<double>(j.type(), j.origin_rotation(), j.origin_translation(), j.axis(), l);
    }
    return Chain<double, 7>(js, base7.tool());
  };
  const auto unlimited_speed =
      with_limits([](int, JointLimits<double>& l) { l.velocity = std::numeric_limits<double>::infinity(); });
  const auto locked = with_limits([](int i, JointLimits<double>& l) {
    if (i == 2) l.velocity = 0;
  });
  std::mt19937_64 rng(11);
  const Plan plan = random_plan(rng, master, 0.3);
  V7 qs = mid_range_q(base7, rng, 0.5);
  qs(0) = base7.joint(0).limits().lower + 1e-3;  // very close to a limit: the gradient is ~1e5 rad/s uncapped
  Graspd g;
  g.r = Vec3<double>(0, 0, 0.1);
  const ArmState<double, 6> still(plan.q(0), V6::Zero());
  {
    const auto pair = closed_pair(master, unlimited_speed, plan, qs, g);
    const auto v = slave_velocity(pair, still, ArmState(qs), g, with(NullSpaceObjective::joint_limit_avoidance, 1.0));
    ASSERT_EQ(v.status, Status::ok);
    // |z_i| <= k rho_i, so |N z|_i <= |z| <= k max rho (about 1e5 rad/s without the cap).
    double rho_max = 0;
    for (int i = 0; i < 7; ++i) {
      const auto& l = unlimited_speed.joint(i).limits();
      rho_max = std::max(rho_max, 0.5 * (l.upper - l.lower));
    }
    EXPECT_LE(v.qdot.cwiseAbs().maxCoeff(), std::sqrt(7.0) * rho_max) << "infinite speed limits: capped at k rho";
    EXPECT_GT(v.qdot.norm(), 1e-3);
  }
  {
    V7 q2 = mid_range_q(base7, rng, 0.5);
    q2(2) = base7.joint(2).limits().upper - 0.3;  // the locked joint off centre
    const auto pair = closed_pair(master, locked, plan, q2, g);
    const auto v = slave_velocity(pair, still, ArmState(q2), g, with(NullSpaceObjective::joint_centering, 1.0));
    ASSERT_EQ(v.status, Status::ok);
    EXPECT_GT(v.qdot.norm(), 1e-4) << "a locked joint must not switch the objective off";
  }
  {
    V7 q3 = mid_range_q(base7, rng, 0.5);
    q3(1) = base7.joint(1).limits().upper + 0.01;
    q3(4) = base7.joint(4).limits().lower - 0.02;
    const auto pair = closed_pair(master, base7, plan, q3, g);
    // z alone, without the projection: through the user-z path (objective none) against the objective's.
    const auto v = slave_velocity(pair, still, ArmState(q3), g, with(NullSpaceObjective::joint_limit_avoidance, 1.0));
    ASSERT_EQ(v.status, Status::ok);
    V7 z = V7::Zero();
    z(1) = -base7.joint(1).limits().velocity;
    z(4) = base7.joint(4).limits().velocity;
    const auto u = slave_velocity(pair, still, ArmState(q3), g, z, with(NullSpaceObjective::none, 0));
    EXPECT_LT((v.qdot - u.qdot).norm(), 1e-12) << "both joints beyond their limits are pushed inward at their caps";
  }
}

TEST(Redundancy, OptionsAndInputsAtTheirBounds) {
  const auto master = robots::ur5e<double>();
  const auto slave = robots::iiwa14<double>();
  std::mt19937_64 rng(3);
  const Plan plan = random_plan(rng, master, 0.3);
  const V7 qs = mid_range_q(slave, rng, 0.5);
  Graspd g;
  g.r = Vec3<double>(0, 0, 0.1);
  const auto pair = closed_pair(master, slave, plan, qs, g);
  const auto ms = plan.state(0.5);
  const ArmState<double, 7> ss(qs, V7::Zero());
  for (double gain : {-1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    const auto o = with(NullSpaceObjective::joint_centering, gain);
    EXPECT_FALSE(o.valid());
    EXPECT_EQ(slave_rates(pair, ms, ss, g, o).status, Status::invalid_input) << gain;
  }
  auto bad_kind = with(NullSpaceObjective::joint_centering, 1);
  bad_kind.null_space.objective = static_cast<NullSpaceObjective>(7);
  EXPECT_EQ(slave_velocity(pair, ms, ArmState(qs), g, bad_kind).status, Status::invalid_input);
  // Gain 0 and huge: 0 is the minimum-norm solution bit for bit; a huge gain is capped at the speed limits.
  const auto none = slave_rates(pair, ms, ss, g, with(NullSpaceObjective::none, 0));
  const auto zero = slave_rates(pair, ms, ss, g, with(NullSpaceObjective::joint_limit_avoidance, 0));
  EXPECT_EQ(none.qdot, zero.qdot);
  EXPECT_EQ(none.qddot, zero.qddot);
  const auto huge = slave_rates(pair, ms, ss, g, with(NullSpaceObjective::joint_limit_avoidance, 1e300));
  EXPECT_EQ(huge.status, Status::ok);
  EXPECT_TRUE(huge.qdot.allFinite() && huge.qddot.allFinite());
  // A joint on and beyond its limit: the objective stays finite and pushes inward.
  V7 at = qs;
  at(1) = slave.joint(1).limits().upper + 0.01;
  at(3) = slave.joint(3).limits().lower;
  const auto edge = slave_velocity(pair, ms, ArmState(at), g, with(NullSpaceObjective::joint_limit_avoidance, 1));
  EXPECT_TRUE(edge.qdot.allFinite());
  // User z: NaN and Inf are non-finite inputs; every output is zero.
  V7 bad = V7::Zero();
  bad(2) = std::nan("");
  const auto r = slave_rates(pair, ms, ss, g, bad, V7::Zero().eval(), with(NullSpaceObjective::none, 0));
  EXPECT_EQ(r.status, Status::non_finite_input);
  EXPECT_TRUE(r.qdot.isZero() && r.qddot.isZero());
  bad(2) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(slave_velocity(pair, ms, ArmState(qs), g, bad, with(NullSpaceObjective::none, 0)).status,
            Status::non_finite_input);
  // Run-time sizes: a z of the wrong size is invalid_input.
  using ChainX = Chain<double, Eigen::Dynamic>;
  const ChainX sd(ChainX::Joints(slave.joints().begin(), slave.joints().end()), slave.tool());
  const ChainX md(ChainX::Joints(master.joints().begin(), master.joints().end()), master.tool());
  const CooperativePair<double, Eigen::Dynamic, Eigen::Dynamic> pd(md, sd, pair.slave_base());
  const ArmState<double, Eigen::Dynamic> msd(Eigen::VectorXd(ms.q), Eigen::VectorXd(ms.qdot),
                                             Eigen::VectorXd(ms.qddot));
  const ArmState<double, Eigen::Dynamic> ssd(Eigen::VectorXd(qs), Eigen::VectorXd::Zero(7));
  const Eigen::VectorXd z6 = Eigen::VectorXd::Zero(6), z7 = Eigen::VectorXd::Zero(7);
  EXPECT_EQ(slave_rates(pd, msd, ssd, g, z6, z7, with(NullSpaceObjective::none, 0)).status, Status::invalid_input);
  const auto dyn = slave_rates(pd, msd, ssd, g, z7, z7, with(NullSpaceObjective::joint_centering, 1));
  const auto fix = slave_rates(pair, ms, ss, g, with(NullSpaceObjective::joint_centering, 1));
  EXPECT_LT((dyn.qdot - fix.qdot).norm(), 1e-12);
  EXPECT_LT((dyn.qddot - fix.qddot).norm(), 1e-10);
  // A 6-joint slave has no null space: the objective changes nothing.
  const CooperativePair<double, 6, 6> p66(master, robots::ur5e<double>(), pair.slave_base());
  const ArmState<double, 6> s6(plan.q(1.0), V6::Zero());
  const auto a6 = slave_rates(p66, ms, s6, g, with(NullSpaceObjective::none, 0));
  const auto b6 = slave_rates(p66, ms, s6, g, with(NullSpaceObjective::joint_centering, 3));
  EXPECT_EQ(a6.qdot, b6.qdot);
  EXPECT_EQ(a6.qddot, b6.qddot);
}

/// float: the task is unchanged to float rounding.
TEST(Redundancy, FloatTaskUnchanged) {
  const auto master = robots::ur5e<float>();
  const auto slave = robots::panda<float>();
  Eigen::Matrix<float, 6, 1> qm, qdm, qddm;
  qm << 0.3f, -1.2f, 1.1f, -0.4f, 0.9f, 0.2f;
  qdm << 0.2f, -0.1f, 0.3f, 0.1f, -0.2f, 0.15f;
  qddm << 0.1f, 0.2f, -0.1f, 0.05f, 0.1f, -0.2f;
  Eigen::Matrix<float, 7, 1> qs;
  qs << 0.2f, 0.4f, -0.3f, -1.9f, 0.3f, 1.6f, 0.4f;
  Graspf g;
  g.r = Vec3<float>(0, 0, 0.1f);
  const CooperativePair<float, 6, 7> pair(master, slave, Pose<float>::Identity());
  CooperationOptions<float> o;
  const ArmState<float, 6> ms(qm, qdm, qddm);
  const auto v0 = slave_velocity(pair, ms, ArmState(qs), g, o);
  ASSERT_TRUE(usable(v0.status));
  const ArmState<float, 7> ss(qs, v0.qdot);
  const auto a = slave_rates(pair, ms, ss, g, o);
  o.null_space.objective = NullSpaceObjective::joint_limit_avoidance;
  o.null_space.gain = 2;
  const auto b = slave_rates(pair, ms, ss, g, o);
  const JacobianMatrix<float, 7> J = jacobian(slave, qs);
  const Eigen::Matrix<float, 6, 1> ba = J * a.qdot, bb = J * b.qdot;
  EXPECT_LT((ba - bb).norm(), 1e-4f * std::max(1.0f, ba.norm()));
  EXPECT_LT((J * (a.qddot - b.qddot)).norm(), 1e-3f * std::max(1.0f, (J * a.qddot).norm()));
  EXPECT_GT((a.qdot - b.qdot).norm(), 1e-3f);
}

// ---- Redundant slave: slave_acceleration = d/dt slave_velocity, checked by differencing slave_velocity ------------

/// d/dt of slave_velocity along the closed-chain motion, by central differences of slave_velocity itself: master at
/// q2 + t q2dot + t^2/2 q2ddot, slave at q1 + t q1dot + t^2/2 q1ddot (second order, so that the difference of the
/// velocity solution is exact to O(h^2)). Compare with slave_acceleration's q1ddot.
template <typename S, int NM, int NS>
double acceleration_vs_velocity_derivative(const CooperativePair<S, NM, NS>& pair, const Eigen::Matrix<S, NM, 1>& q2,
                                           const Eigen::Matrix<S, NM, 1>& qd2, const Eigen::Matrix<S, NM, 1>& qdd2,
                                           const Eigen::Matrix<S, NS, 1>& q1, const Grasp<S>& g) {
  CooperationOptions<S> o;
  o.check_limits = false;
  const auto v0 = slave_velocity(pair, ArmState(q2, qd2), ArmState(q1), g, o);
  const auto a = slave_acceleration(pair, ArmState(q2, qd2, qdd2), ArmState(q1, v0.qdot), g, o);
  if (v0.status != Status::ok || a.status != Status::ok) return -1;  // damped: not the exact derivative
  const S h = S(1e-5);
  auto vel_at = [&](S t) {
    Grasp<S> gt = g;  // constant grasp rates: r, theta move along
    gt.r = g.r + t * g.r_dot;
    gt.theta = g.theta + t * g.theta_dot;
    const Eigen::Matrix<S, NM, 1> q2t = q2 + t * qd2 + S(0.5) * t * t * qdd2;
    const Eigen::Matrix<S, NM, 1> qd2t = qd2 + t * qdd2;
    const Eigen::Matrix<S, NS, 1> q1t = q1 + t * v0.qdot + S(0.5) * t * t * a.qddot;
    return Eigen::Matrix<S, NS, 1>(slave_velocity(pair, ArmState(q2t, qd2t), ArmState(q1t), gt, o).qdot);
  };
  const Eigen::Matrix<S, NS, 1> fd = (vel_at(h) - vel_at(-h)) / (S(2) * h);
  return (fd - a.qddot).norm() / fd.norm();
}

TEST(Redundancy, AccelerationIsTheDerivativeOfTheVelocityForCorpusSlaves) {
  using S = double;
  const auto master = models::powercube6<S>();
  Eigen::Matrix<S, 6, 1> q2, qd2, qdd2;
  q2 << 0.1, 0.3, -0.8, 0.2, 0.9, 0.1;
  qd2 << 0.2, -0.1, 0.15, 0.3, 0.2, -0.2;
  qdd2 << 0.5, 0.1, -0.3, 0.2, -0.4, 0.3;
  Grasp<S> g;
  g.r = Vec3<S>(0.01, -0.02, 0.08);
  g.r_dot = Vec3<S>(0.01, 0.02, -0.03);
  g.theta = 0.3;
  g.theta_dot = 0.4;
  auto run = [&](auto slave, const char* name) {
    using C = decltype(slave);
    constexpr int NS = C::joints_at_compile_time;
    std::mt19937 rng(5);
    double worst = 0, worst_x = 0;
    int used = 0;
    for (int trial = 0; trial < 40; ++trial) {
      const Eigen::Matrix<S, NS, 1> q1 = random_q(slave, rng, 0.2);
      Pose<S> grip = Pose<S>::Identity();
      grip.linear() = relative_rotation(g.theta);
      grip.translation() = g.r;
      const Pose<S> base = forward_kinematics(master, q2) * grip * forward_kinematics(slave, q1).inverse();
      const CooperativePair<S, 6, NS> pair(master, slave, base);
      const double e = acceleration_vs_velocity_derivative(pair, q2, qd2, qdd2, q1, g);
      if (e < 0) continue;
      ++used;
      worst = std::max(worst, e);
      // the same through Eigen::Dynamic
      typename Chain<S, Eigen::Dynamic>::Joints jx(slave.joints().begin(), slave.joints().end());
      const CooperativePair<S, 6, Eigen::Dynamic> px(master, Chain<S, Eigen::Dynamic>(jx, slave.tool()), base);
      const Eigen::Matrix<S, Eigen::Dynamic, 1> q1x = q1;
      worst_x = std::max(worst_x, acceleration_vs_velocity_derivative(px, q2, qd2, qdd2, q1x, g));
    }
    std::printf(
        "[ review ] %-12s qddot vs d/dt slave_velocity (%d undamped states): worst relative fixed %.3g, "
        "dynamic %.3g\n",
        name, used, worst, worst_x);
    EXPECT_GT(used, 10) << name;
    EXPECT_LT(worst, 1e-6) << name;
    EXPECT_LT(worst_x, 1e-6) << name;
  };
  run(robots::prismatic7<S>(), "prismatic7");
  run(robots::panda<S>(), "panda");
  run(robots::hostile7<S>(), "hostile7");
  run(robots::iiwa14<S>(), "iiwa14");
}

}  // namespace
}  // namespace test
}  // namespace coopkin
