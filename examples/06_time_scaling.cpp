// SPDX-License-Identifier: BSD-3-Clause
// 06: limit-aware time scaling. The master's plan is deliberately too fast for the slave: a 1.2 s move of the
// PowerCube master while the nut turns once. Run as planned, the slave breaks its speed and acceleration limits.
// Run through slave_time_scaling, the plan's clock slows down where the slave cannot keep up: every 1 ms tick the
// plan time advances by s * dt, s is steered toward the largest steady scale the slave allows here (max_scale), and
// its rate sdot is kept inside the interval that holds every slave acceleration within its limit. Prints the slowest
// scale, the worst speed and acceleration margins of both runs, and how much longer the scaled run took. Exits
// non-zero if the scaled run breaks a limit or a solve fails.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "coopkin/coopkin.hpp"
#include "coopkin/models/powercube.hpp"

namespace {
using namespace coopkin;
using V6 = Eigen::Matrix<double, 6, 1>;

// The nominal plan in plan time tau [s]: a quintic point-to-point blend b(u), u = tau / T, at rest (and without
// acceleration) at both ends; the master joints move by dq and the nut spins by `spin` along it.
struct Plan {
  V6 q0, dq;
  double T = 1.2;                      // nominal duration [s]
  double spin = 2 * 3.14159265358979;  // one turn of the nut [rad]

  // b, db/dtau, d2b/dtau2 of the quintic 10u^3 - 15u^4 + 6u^5.
  void blend(double tau, double& b, double& bd, double& bdd) const {
    const double u = std::clamp(tau / T, 0.0, 1.0);
    b = u * u * u * (10 - 15 * u + 6 * u * u);
    bd = 30 * u * u * (1 - u) * (1 - u) / T;
    bdd = 60 * u * (1 - u) * (1 - 2 * u) / (T * T);
  }
  // Master state w.r.t. plan time: q, q' = dq/dtau, q'' = d2q/dtau2.
  ArmState<double, 6> master(double tau) const {
    double b, bd, bdd;
    blend(tau, b, bd, bdd);
    return ArmState<double, 6>(V6(q0 + b * dq), V6(bd * dq), V6(bdd * dq));
  }
  // The grasp w.r.t. plan time: the nut 50 mm along the bolt axis, spinning by spin * b(u).
  Graspd grasp(double tau) const {
    double b, bd, bdd;
    blend(tau, b, bd, bdd);
    Graspd g;
    g.r = Eigen::Vector3d(0, 0, 0.05);
    g.theta = spin * b;
    g.theta_dot = spin * bd;
    g.theta_ddot = spin * bdd;
    return g;
  }
};

// The same plan at scale s and path acceleration sdot, in real time: x_dot = s x', x_ddot = s^2 x'' + sdot x'.
ArmState<double, 6> in_real_time(const ArmState<double, 6>& m, double s, double sdot) {
  return ArmState<double, 6>(m.q, V6(s * m.qdot), V6(s * s * m.qddot + sdot * m.qdot));
}
Graspd in_real_time(const Graspd& g, double s, double sdot) {
  Graspd h = g;
  h.r_dot = s * g.r_dot;
  h.r_ddot = s * s * g.r_ddot + sdot * g.r_dot;
  h.theta_dot = s * g.theta_dot;
  h.theta_ddot = s * s * g.theta_ddot + sdot * g.theta_dot;
  return h;
}

struct Run {
  bool failed = false;          // a solve was not usable, or the plan did not finish
  double duration = 0;          // real time the plan took [s]
  double slowest = 1;           // smallest scale used
  double speed = 0, accel = 0;  // worst |qdot_i| / v_i and |qddot_i| / a_i over the run
  int speed_joint = -1, accel_joint = -1;
  int empty_intervals = 0;  // ticks where no sdot kept the accelerations within limits
  double residual = 0;      // closed-chain residual at the end [m, rad]
};

// One run of the plan at 1 ms ticks; with `scaled` false the plan runs as is (s = 1, sdot = 0).
Run run(const CooperativePair<double, 6, 6>& cell, const Plan& plan, const V6& q_slave0, bool scaled) {
  const double dt = 1e-3;
  const double k = 25;           // [1/s] how fast s follows its target (a first-order response of 40 ms)
  const double lookahead = 0.3;  // [s of plan time] how far the law looks ahead for slower stretches
  const int samples = 6;         // plan points it samples there
  CooperationOptions<double> opts;
  opts.limit_horizon = 0;  // the flags describe this tick's rates only
  Run out;
  V6 q = q_slave0;
  double tau = 0, s = 1;
  if (scaled)  // start at the steady scale the slave allows at the plan's start
    s = std::min(1.0, slave_time_scaling(cell, plan.master(0), ArmState(q), plan.grasp(0), 1.0).max_scale);
  int tick = 0;
  for (; tau < plan.T && tick < 60000; ++tick) {
    const ArmState<double, 6> m = plan.master(tau);
    const Graspd g = plan.grasp(tau);
    const auto ts = slave_time_scaling(cell, m, ArmState(q), g, s);
    if (!usable(ts.status)) {
      std::printf("  tick %d: slave_time_scaling %s\n", tick, to_string(ts.status));
      out.failed = true;
      break;
    }
    double sdot = 0;
    if (scaled) {
      // The law: steer s toward a target s* with the first-order response above, and clamp the resulting sdot into
      // [sdot_min, sdot_max] (possibly infinite) so every slave acceleration stays within its limit. s* is 98 % of
      // the smallest max_scale (<= 1) over the next `lookahead` of plan time, sampled with the slave predicted to
      // first order along V: the acceleration limits let s fall only so fast, so it must start falling before a
      // faster stretch of the plan, not in it.
      double target = ts.max_scale;
      for (int j = 1; j <= samples; ++j) {
        const double tj = std::min(tau + lookahead * j / samples, plan.T);
        const V6 qj = q + (tj - tau) * ts.qdot_nominal;
        const auto ahead = slave_time_scaling(cell, plan.master(tj), ArmState(qj), plan.grasp(tj), s);
        if (usable(ahead.status)) target = std::min(target, ahead.max_scale);
      }
      target *= 0.98;
      sdot = k * (target - s);
      if (ts.feasible)
        sdot = std::clamp(sdot, ts.sdot_min, ts.sdot_max);
      else
        ++out.empty_intervals;
    }
    // The controller's solve: the plan in real time through slave_rates, at the slave velocity s V of this tick.
    const ArmState<double, 6> slave(q, V6(s * ts.qdot_nominal));
    const auto rates = slave_rates(cell, in_real_time(m, s, sdot), slave, in_real_time(g, s, sdot), opts);
    if (!usable(rates.status)) {
      std::printf("  tick %d: slave_rates %s\n", tick, to_string(rates.status));
      out.failed = true;
      break;
    }
    for (int i = 0; i < 6; ++i) {
      const JointLimits<double>& l = cell.slave().joint(i).limits();
      const double sv = std::abs(rates.qdot(i)) / l.velocity, sa = std::abs(rates.qddot(i)) / l.acceleration;
      if (sv > out.speed) out.speed = sv, out.speed_joint = i;
      if (sa > out.accel) out.accel = sa, out.accel_joint = i;
    }
    out.slowest = std::min(out.slowest, s);
    // Integrate: the slave with its rates, the plan clock with s and sdot.
    q += rates.qdot * dt + 0.5 * rates.qddot * dt * dt;
    tau += s * dt + 0.5 * sdot * dt * dt;
    s = std::max(0.0, s + sdot * dt);
  }
  out.duration = tick * dt;
  if (tau < plan.T) out.failed = true;
  out.residual = constraint_residual(cell, ArmState(plan.master(plan.T).q), ArmState(q), plan.grasp(plan.T)).norm();
  return out;
}

void print(const char* name, const Run& r) {
  std::printf(
      "%-9s %.3f s, slowest scale %.3f, max |qdot|/v %.6f (joint %d), max |qddot|/a %.6f (joint %d), "
      "residual %.1e\n",
      name, r.duration, r.slowest, r.speed, r.speed_joint + 1, r.accel, r.accel_joint + 1, r.residual);
}
}  // namespace

int main() {
  const auto cell = models::powercube_cell<double>();
  Plan plan;
  plan.q0 << -0.613556, 1.82229, -1.12872, 0.833694, -0.890901, -0.605725;  // the master of example 01
  plan.dq << -0.35, 0.25, -0.3, 0.3, -0.35, 0.4;
  // The slave closes the chain at the plan's start (eqs 5-6, generic IK from a rough seed).
  V6 seed;
  seed << 0.2, 1.2, -1.5, 0.0, 0.3, 0.0;
  const auto ik = slave_position(cell, ArmState(plan.q0), ArmState(seed), plan.grasp(0));
  if (!ik.ok()) {
    std::printf("slave IK: %s\n", to_string(ik.status));
    return 1;
  }
  std::printf("plan: %.2f s nominal, master joints by up to %.2f rad, the nut one turn\n", plan.T,
              plan.dq.cwiseAbs().maxCoeff());
  const Run fast = run(cell, plan, ik.q, false);
  const Run slow = run(cell, plan, ik.q, true);
  print("unscaled", fast);
  print("scaled", slow);
  std::printf("scaled run: %.2fx the nominal time; %d ticks without an admissible sdot\n", slow.duration / plan.T,
              slow.empty_intervals);
  const double tol = 1e-9;  // rounding of the limit arithmetic
  const bool broke = slow.speed > 1 + tol || slow.accel > 1 + tol;
  std::printf("unscaled plan %s; scaled plan %s\n",
              fast.speed > 1 || fast.accel > 1 ? "breaks the slave's limits" : "within the slave's limits",
              broke ? "BREAKS the slave's limits" : "within the slave's limits");
  return broke || slow.failed || fast.failed ? 1 : 0;
}
