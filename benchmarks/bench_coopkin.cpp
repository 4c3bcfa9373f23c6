// SPDX-License-Identifier: BSD-3-Clause
// Solve-rate benchmarks of coopkin on the paper's PowerCube pair, in double and float, and the same operations
// composed with Orocos KDL (when built with COOPKIN_BENCH_WITH_KDL) in the same binary, so every ratio is measured
// side by side in one run. Inputs come from a ring of precomputed random configurations (no constant folding, no
// solver caching); results go through benchmark::DoNotOptimize. Run `bench_coopkin --check` to verify first that
// coopkin and KDL give the same numbers on these inputs. benchmarks/compare runs everything and prints the table.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <cstdlib>
#include <ctime>
#include <vector>

#include "coopkin/coopkin.hpp"
#include "../tests/robots.hpp"  // the robot corpus as fixed-size chains (UR5e, Panda)

#ifdef COOPKIN_BENCH_WITH_KDL
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/chainjnttojacdotsolver.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <Eigen/LU>
#endif

using namespace coopkin;

namespace {

constexpr int kRing = 64;

/// Inputs shared by all benchmarks of one scalar: closed master/slave configurations of the paper's cell, away
/// from singularities, with velocities, accelerations, grasps and IK targets.
template <typename S>
struct Inputs {
  using Q = Eigen::Matrix<S, 6, 1>;
  CooperativePair<S, 6, 6> cell = models::powercube_cell<S>();
  std::vector<Q> qm, qs, qdm, qddm, qds, seed;
  std::vector<Grasp<S>> grasp;
  std::vector<Pose<S>> target;
  std::vector<Eigen::Matrix<S, 6, 1>> err;
  std::vector<ArmState<S, 6>> master, slave;  // the same states as ArmState (master: q, qdot, qddot; slave: q, qdot)
  /// The symmetric formulation on the same states: the command is the motion both arms make with the master's
  /// rates and the slave's (q, qdot, qddot = 0), so dual_task_rates' answer is those rates; the alignment is the
  /// transpose of the grasp rotation (the aligned relative angle 0).
  std::vector<DualTaskMotion<S>> dual_command;
  std::vector<DualTaskOptions<S>> dual_options;
  /// The same cell with run-time sized chains (as load_urdf returns them) and its inputs.
  CooperativePair<S, Eigen::Dynamic, Eigen::Dynamic> dyn;
  std::vector<ArmState<S, Eigen::Dynamic>> master_d, slave_d;  // the same states, run-time sized
  std::vector<Eigen::Matrix<S, Eigen::Dynamic, 1>> qm_d, qdm_d, qs_d;
  Inputs() {
    const auto cd = models::powercube_cell<double>();
    std::mt19937 rng(77);
    std::uniform_real_distribution<double> u(-1, 1);
    Eigen::Matrix<double, 6, 1> base_m;
    base_m << -0.613556, 1.82229, -1.12872, 0.833694, -0.890901, -0.605725;
    Eigen::Matrix<double, 6, 1> base_s;
    base_s << 0.2, 1.2, -1.5, 0.0, 0.3, 0.0;
    while (int(qm.size()) < kRing) {
      Eigen::Matrix<double, 6, 1> m = base_m;
      for (int i = 0; i < 6; ++i) m(i) += 0.15 * u(rng);
      Grasp<double> g;
      g.r = Eigen::Vector3d(0.005 * u(rng), 0.005 * u(rng), 0.05 + 0.01 * u(rng));
      g.r_dot = Eigen::Vector3d(0.001 * u(rng), 0.001 * u(rng), -0.001);
      g.r_ddot = Eigen::Vector3d(0.001 * u(rng), 0.0, 0.0);
      g.theta = u(rng);
      g.theta_dot = 3.14159 * u(rng);
      g.theta_ddot = u(rng);
      const auto s = models::powercube_ik_nearest(cd.slave(), slave_target(cd, ArmState<double, 6>(m), g), base_s);
      if (s.status != Status::ok) continue;
      const auto v =
          slave_velocity(cd, ArmState<double, 6>(m, Eigen::Matrix<double, 6, 1>::Zero()), ArmState<double, 6>(s.q), g);
      if (v.diagnostics.min_singular_value < 0.05) continue;
      Eigen::Matrix<double, 6, 1> qd, qdd, qsd;
      for (int i = 0; i < 6; ++i) {
        qd(i) = 0.3 * u(rng);
        qdd(i) = 0.5 * u(rng);
        qsd(i) = 0.3 * u(rng);
      }
      qm.push_back(m.cast<S>());
      qs.push_back(s.q.cast<S>());
      qdm.push_back(qd.cast<S>());
      qddm.push_back(qdd.cast<S>());
      qds.push_back(qsd.cast<S>());
      Eigen::Matrix<double, 6, 1> sd = s.q;
      for (int i = 0; i < 6; ++i) sd(i) += (i % 2 ? -0.1 : 0.1);  // 0.1 rad away
      seed.push_back(sd.cast<S>());
      grasp.push_back(g.template cast<S>());
      target.push_back(forward_kinematics(cd.slave(), s.q).template cast<S>());
      Eigen::Matrix<double, 6, 1> e;
      for (int i = 0; i < 6; ++i) e(i) = (i < 3 ? 0.004 : 0.02) * u(rng);
      err.push_back(e.cast<S>());
    }
    for (int k = 0; k < kRing; ++k) {
      master.emplace_back(qm[std::size_t(k)], qdm[std::size_t(k)], qddm[std::size_t(k)]);
      slave.emplace_back(qs[std::size_t(k)], qds[std::size_t(k)]);
      qm_d.emplace_back(qm[std::size_t(k)]);
      qdm_d.emplace_back(qdm[std::size_t(k)]);
      qs_d.emplace_back(qs[std::size_t(k)]);
      DualTaskOptions<S> o;
      o.alignment = grasp[std::size_t(k)].rotation().transpose();
      dual_options.push_back(o);
      const ArmState<S, 6> moving(qs[std::size_t(k)], qds[std::size_t(k)], Q::Zero());
      dual_command.push_back(dual_task_motion(cell, master[std::size_t(k)], moving, o));
    }
    auto dynamic = [](const Chain<S, 6>& c) {
      std::vector<Joint<S>> j(c.joints().begin(), c.joints().end());
      return Chain<S, Eigen::Dynamic>(j, c.tool());
    };
    dyn = CooperativePair<S, Eigen::Dynamic, Eigen::Dynamic>(dynamic(cell.master()), dynamic(cell.slave()),
                                                             cell.slave_base());
    for (int k = 0; k < kRing; ++k) {
      master_d.emplace_back(master[std::size_t(k)].q, master[std::size_t(k)].qdot, master[std::size_t(k)].qddot);
      slave_d.emplace_back(slave[std::size_t(k)].q, slave[std::size_t(k)].qdot, slave[std::size_t(k)].qddot);
    }
  }
  static const Inputs& get() {
    static const Inputs in;
    return in;
  }
};

#define RING_LOOP(in)  \
  std::size_t k = 0;   \
  for (auto _ : state) \
    for (bool once = true; once; once = false, k = (k + 1) % kRing)

template <typename S>
void BM_forward_kinematics(benchmark::State& state) {
  const auto& in = Inputs<S>::get();
  RING_LOOP(in) { benchmark::DoNotOptimize(forward_kinematics(in.cell.master(), in.qm[k])); }
}
template <typename S>
void BM_jacobian(benchmark::State& state) {
  const auto& in = Inputs<S>::get();
  RING_LOOP(in) { benchmark::DoNotOptimize(jacobian(in.cell.master(), in.qm[k])); }
}
template <typename S>
void BM_pose_and_jacobian(benchmark::State& state) {
  const auto& in = Inputs<S>::get();
  RING_LOOP(in) { benchmark::DoNotOptimize(pose_and_jacobian(in.cell.master(), in.qm[k])); }
}
template <typename S>
void BM_jacobian_dot_times_qdot(benchmark::State& state) {
  const auto& in = Inputs<S>::get();
  RING_LOOP(in) { benchmark::DoNotOptimize(jacobian_dot_times_qdot(in.cell.master(), in.qm[k], in.qdm[k])); }
}
template <typename S>
void BM_slave_velocity(benchmark::State& state) {
  const auto& in = Inputs<S>::get();
  RING_LOOP(in) { benchmark::DoNotOptimize(slave_velocity(in.cell, in.master[k], in.slave[k], in.grasp[k])); }
}
template <typename S>
void BM_slave_acceleration(benchmark::State& state) {
  const auto& in = Inputs<S>::get();
  RING_LOOP(in) { benchmark::DoNotOptimize(slave_acceleration(in.cell, in.master[k], in.slave[k], in.grasp[k])); }
}
/// One tick's velocity and acceleration in one call (slave_rates), the job of the two calls above.
template <typename S>
void BM_slave_rates(benchmark::State& state) {
  const auto& in = Inputs<S>::get();
  RING_LOOP(in) { benchmark::DoNotOptimize(slave_rates(in.cell, in.master[k], in.slave[k], in.grasp[k])); }
}
/// The same two calls' job as two calls (what a controller did before slave_rates).
template <typename S>
void BM_slave_velocity_and_acceleration(benchmark::State& state) {
  const auto& in = Inputs<S>::get();
  RING_LOOP(in) {
    const auto v = slave_velocity(in.cell, in.master[k], in.slave[k], in.grasp[k]);
    benchmark::DoNotOptimize(v);
    benchmark::DoNotOptimize(slave_acceleration(in.cell, in.master[k], in.slave[k], in.grasp[k]));
  }
}
/// The symmetric formulation's one-tick solve on the same cell (12 joints): both arms' velocities and
/// accelerations for a commanded absolute and relative motion (dual_task.hpp).
template <typename S>
void BM_dual_task_rates(benchmark::State& state) {
  const auto& in = Inputs<S>::get();
  RING_LOOP(in) {
    benchmark::DoNotOptimize(
        dual_task_rates(in.cell, in.master[k], in.slave[k], in.dual_command[k], in.dual_options[k]));
  }
}
/// The same with the relative task first (DualTaskPriority::relative_first: two 6-row factorisations).
template <typename S>
void BM_dual_task_rates_relative_first(benchmark::State& state) {
  const auto& in = Inputs<S>::get();
  std::vector<DualTaskOptions<S>> options = in.dual_options;
  for (DualTaskOptions<S>& o : options) o.priority = DualTaskPriority::relative_first;
  RING_LOOP(in) {
    benchmark::DoNotOptimize(dual_task_rates(in.cell, in.master[k], in.slave[k], in.dual_command[k], options[k]));
  }
}
/// The solver objects (solvers.hpp) on Eigen::Dynamic chains (the same cell, as load_urdf would build it): the
/// run-time-size path a ROS 2 controller takes, against the fixed-size calls above.
template <typename S>
void BM_slave_rates_solver_dynamic(benchmark::State& state) {
  const auto& in = Inputs<S>::get();
  SlaveSolver<S, Eigen::Dynamic, Eigen::Dynamic> solver(in.dyn);
  RING_LOOP(in) { benchmark::DoNotOptimize(solver.rates(in.master_d[k], in.slave_d[k], in.grasp[k]).qdot.data()); }
}
template <typename S>
void BM_dual_task_rates_solver_dynamic(benchmark::State& state) {
  const auto& in = Inputs<S>::get();
  DualTaskSolver<S, Eigen::Dynamic, Eigen::Dynamic> solver(in.dyn);
  RING_LOOP(in) {
    benchmark::DoNotOptimize(
        solver.rates(in.master_d[k], in.slave_d[k], in.dual_command[k], in.dual_options[k]).master.qdot.data());
  }
}
template <typename S>
void BM_rmrc_step_solver_dynamic(benchmark::State& state) {
  const auto& in = Inputs<S>::get();
  RmrcSolver<S, Eigen::Dynamic> solver(in.dyn.master());
  RING_LOOP(in) { benchmark::DoNotOptimize(solver.step(in.qm[k], in.err[k]).q_next.data()); }
}
template <typename S>
void BM_inverse_kinematics_solver_dynamic(benchmark::State& state) {
  const auto& in = Inputs<S>::get();
  IkSolver<S, Eigen::Dynamic> solver(in.dyn.slave());
  RING_LOOP(in) { benchmark::DoNotOptimize(solver.solve(in.seed[k], in.target[k]).q.data()); }
}
/// slave_velocity on Eigen::Dynamic chains (the same cell, as load_urdf would build it).
template <typename S>
void BM_slave_velocity_dynamic(benchmark::State& state) {
  const auto& in = Inputs<S>::get();
  RING_LOOP(in) { benchmark::DoNotOptimize(slave_velocity(in.dyn, in.master_d[k], in.slave_d[k], in.grasp[k])); }
}
template <typename S>
void BM_powercube_ik_all(benchmark::State& state) {
  const auto& in = Inputs<S>::get();
  RING_LOOP(in) { benchmark::DoNotOptimize(models::powercube_ik_all(in.cell.slave(), in.target[k])); }
}
template <typename S>
void BM_constraint_residual(benchmark::State& state) {
  const auto& in = Inputs<S>::get();
  RING_LOOP(in) { benchmark::DoNotOptimize(constraint_residual(in.cell, in.master[k], in.slave[k], in.grasp[k])); }
}
template <typename S>
void BM_powercube_ik(benchmark::State& state) {
  const auto& in = Inputs<S>::get();
  long ok = 0;
  RING_LOOP(in) {
    const auto r = models::powercube_ik_nearest(in.cell.slave(), in.target[k], in.seed[k]);
    ok += r.ok() ? 1 : 0;
    benchmark::DoNotOptimize(r);
  }
  state.counters["success"] = benchmark::Counter(double(ok), benchmark::Counter::kAvgIterations);
}
template <typename S>
void BM_inverse_kinematics(benchmark::State& state) {
  const auto& in = Inputs<S>::get();
  long iters = 0, ok = 0;
  RING_LOOP(in) {
    const auto r = inverse_kinematics(in.cell.slave(), in.seed[k], in.target[k]);
    iters += r.diagnostics.iterations;
    ok += r.ok() ? 1 : 0;
    benchmark::DoNotOptimize(r);
  }
  state.counters["iterations"] = benchmark::Counter(double(iters), benchmark::Counter::kAvgIterations);
  state.counters["success"] = benchmark::Counter(double(ok), benchmark::Counter::kAvgIterations);
}
template <typename S>
void BM_rmrc_step(benchmark::State& state) {
  const auto& in = Inputs<S>::get();
  RING_LOOP(in) { benchmark::DoNotOptimize(rmrc_step(in.cell.master(), in.qm[k], in.err[k])); }
}
/// One cooperation-layer tick of the bolt-nut controller: master joints from the closed-form IK of its planned
/// pose, then the slave's velocity and acceleration with residual feedback (both use the closed-chain residual).
template <typename S>
void BM_cooperation_tick(benchmark::State& state) {
  const auto& in = Inputs<S>::get();
  CooperationOptions<S> co;
  co.pose_gain = S(20);
  co.accel_stiffness = S(100);
  co.accel_damping = S(20);
  RING_LOOP(in) {
    const Pose<S> Tm = forward_kinematics(in.cell.master(), in.qm[k]);  // the planned master pose of this tick
    const auto m = models::powercube_ik_nearest(in.cell.master(), Tm, in.qm[(k + 1) % kRing]);
    const auto v = slave_velocity(in.cell, ArmState(m.q, in.qdm[k]), ArmState(in.qs[k]), in.grasp[k], co);
    const auto a =
        slave_acceleration(in.cell, ArmState(m.q, in.qdm[k], in.qddm[k]), ArmState(in.qs[k], v.qdot), in.grasp[k], co);
    benchmark::DoNotOptimize(a);
  }
}

/// Generic IK from the zero seed (as a user without a good seed calls it) on a corpus robot, over a fixed set of
/// kIkTargets reachable targets: FK of uniformly random q inside the limits (fixed RNG seed). Every call is timed
/// (steady_clock): median_ns and max_ns over the calls; max_cpu_ns is the largest per-call thread CPU time (a
/// loaded machine's preemption does not count there); max_iterations the most LM iterations one call used (the
/// work, independent of the machine); success = fraction answered ok, restarts = mean restarts per call.
constexpr int kIkTargets = 256;
template <typename S, int N, Chain<S, N> (*Make)()>
void BM_ik_zero_seed(benchmark::State& state) {
  static const Chain<S, N> chain = Make();
  static const std::vector<Pose<S>> target = [] {
    std::vector<Pose<S>> out;
    std::mt19937 rng(4242);
    for (int k = 0; k < kIkTargets; ++k) {
      Eigen::Matrix<S, N, 1> q;
      for (int i = 0; i < N; ++i) {
        const auto& l = chain.joint(i).limits();
        std::uniform_real_distribution<double> u(std::isfinite(double(l.lower)) ? double(l.lower) : -3.141592653589793,
                                                 std::isfinite(double(l.upper)) ? double(l.upper) : 3.141592653589793);
        q(i) = S(u(rng));
      }
      out.push_back(forward_kinematics(chain, q));
    }
    return out;
  }();
  const Eigen::Matrix<S, N, 1> zero = Eigen::Matrix<S, N, 1>::Zero();
  std::vector<double> t;
  t.reserve(1 << 20);
  long ok = 0, calls = 0, restarts = 0;
  int max_iterations = 0;
  double max_cpu = 0;
  const auto cpu_ns = [] {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return 1e9 * double(ts.tv_sec) + double(ts.tv_nsec);
  };
  std::size_t k = 0;
  for (auto _ : state) {
    const double c0 = cpu_ns();
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = inverse_kinematics(chain, zero, target[k]);
    const auto t1 = std::chrono::steady_clock::now();
    max_cpu = std::max(max_cpu, cpu_ns() - c0);
    benchmark::DoNotOptimize(r);
    if (t.size() < t.capacity()) t.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
    max_iterations = std::max(max_iterations, r.diagnostics.iterations);
    ok += r.status == Status::ok ? 1 : 0;
    restarts += r.diagnostics.restarts;
    ++calls;
    k = (k + 1) % target.size();
  }
  std::sort(t.begin(), t.end());
  if (!t.empty()) {
    state.counters["median_ns"] = t[t.size() / 2];
    state.counters["max_ns"] = t.back();
  }
  state.counters["max_cpu_ns"] = max_cpu;
  state.counters["max_iterations"] = double(max_iterations);
  if (calls > 0) {
    state.counters["success"] = double(ok) / double(calls);
    state.counters["restarts"] = double(restarts) / double(calls);
  }
}

/// Worst case: time every call (steady_clock) and report median and max over the run.
template <typename S, int Which>
void BM_latency(benchmark::State& state) {
  const auto& in = Inputs<S>::get();
  std::vector<double> t;
  t.reserve(1 << 20);
  CooperationOptions<S> co;
  co.pose_gain = S(20);
  std::size_t k = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    if (Which == 0) {
      benchmark::DoNotOptimize(
          slave_velocity(in.cell, ArmState(in.qm[k], in.qdm[k]), ArmState(in.qs[k]), in.grasp[k], co));
    } else {
      const Pose<S> Tm = forward_kinematics(in.cell.master(), in.qm[k]);
      const auto m = models::powercube_ik_nearest(in.cell.master(), Tm, in.qm[(k + 1) % kRing]);
      const auto v = slave_velocity(in.cell, ArmState(m.q, in.qdm[k]), ArmState(in.qs[k]), in.grasp[k], co);
      benchmark::DoNotOptimize(slave_acceleration(in.cell, ArmState(m.q, in.qdm[k], in.qddm[k]),
                                                  ArmState(in.qs[k], v.qdot), in.grasp[k], co));
    }
    const auto t1 = std::chrono::steady_clock::now();
    if (t.size() < t.capacity()) t.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
    k = (k + 1) % kRing;
  }
  std::sort(t.begin(), t.end());
  if (!t.empty()) {
    state.counters["median_ns"] = t[t.size() / 2];
    state.counters["p99.9_ns"] = t[std::min(t.size() - 1, t.size() * 999 / 1000)];
    state.counters["max_ns"] = t.back();
  }
}

/// options.hold_limits (SNS) on a redundant slave (UR5e master, iiwa14 slave), double: the plain solve, then holding
/// the limits on the same inputs where no limit is active (the boxes and one check), where joints saturate and the
/// task stays whole (a factorisation per saturated set) and where the task must be scaled (the set search ends in a
/// restore). Arg: 0 plain, 1 hold / none active, 2 hold / saturated, whole task, 3 hold / scaled.
struct HoldInputs {
  CooperativePair<double, 6, 7> pair;
  std::vector<ArmState<double, 6>> master[4];
  std::vector<ArmState<double, 7>> slave[4];
  std::vector<Grasp<double>> grasp[4];
  HoldInputs() : pair(test::robots::ur5e<double>(), test::robots::iiwa14<double>(), Pose<double>::Identity()) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-1, 1);
    CooperationOptions<double> plain, hold;
    hold.hold_limits = true;
    for (int tries = 0; tries < 200000; ++tries) {
      Eigen::Matrix<double, 6, 1> qm, qdm;
      Eigen::Matrix<double, 7, 1> qs;
      for (int i = 0; i < 6; ++i) {
        qm(i) = 1.5 * u(rng);
        qdm(i) = 1.2 * u(rng);
      }
      for (int i = 0; i < 7; ++i) qs(i) = 1.6 * u(rng);
      const ArmState<double, 6> m(qm, qdm, Eigen::Matrix<double, 6, 1>::Zero());
      const ArmState<double, 7> s(qs, Eigen::Matrix<double, 7, 1>::Zero());
      const Grasp<double> g = closing_grasp(pair, ArmState<double, 6>(qm), ArmState<double, 7>(qs));
      const auto a = slave_velocity(pair, m, s, g, plain);
      if (a.status != Status::ok) continue;
      const auto b = slave_velocity(pair, m, s, g, hold);
      int kind = -1;
      if (a.limits.none())
        kind = 1;
      else if (b.diagnostics.task_scale == 1)
        kind = 2;
      else
        kind = 3;
      auto& v = master[kind];
      if (v.size() >= 64) continue;
      v.push_back(m);
      slave[kind].push_back(s);
      grasp[kind].push_back(g);
      if (kind == 1) {
        master[0].push_back(m);
        slave[0].push_back(s);
        grasp[0].push_back(g);
      }
      if (master[1].size() >= 64 && master[2].size() >= 64 && master[3].size() >= 64) break;
    }
  }
  static const HoldInputs& get() {
    static const HoldInputs in;
    return in;
  }
};
void BM_slave_velocity_hold_limits(benchmark::State& state) {
  const auto& in = HoldInputs::get();
  const int kind = static_cast<int>(state.range(0));
  CooperationOptions<double> o;
  o.hold_limits = kind != 0;
  const std::size_t n = in.master[kind].size();
  if (n == 0) {
    state.SkipWithError("no input of this kind found");
    return;
  }
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(slave_velocity(in.pair, in.master[kind][k], in.slave[kind][k], in.grasp[kind][k], o));
    k = (k + 1) % n;
  }
}
BENCHMARK(BM_slave_velocity_hold_limits)->Arg(0)->Arg(1)->Arg(2)->Arg(3);

#define COOPKIN_BENCH(fn)                              \
  BENCHMARK_TEMPLATE(fn, double)->Name(#fn "/double"); \
  BENCHMARK_TEMPLATE(fn, float)->Name(#fn "/float");
COOPKIN_BENCH(BM_forward_kinematics)
COOPKIN_BENCH(BM_jacobian)
COOPKIN_BENCH(BM_pose_and_jacobian)
COOPKIN_BENCH(BM_jacobian_dot_times_qdot)
COOPKIN_BENCH(BM_slave_velocity)
COOPKIN_BENCH(BM_slave_acceleration)
COOPKIN_BENCH(BM_slave_rates)
COOPKIN_BENCH(BM_slave_velocity_and_acceleration)
COOPKIN_BENCH(BM_slave_velocity_dynamic)
COOPKIN_BENCH(BM_constraint_residual)
COOPKIN_BENCH(BM_powercube_ik)
COOPKIN_BENCH(BM_powercube_ik_all)
COOPKIN_BENCH(BM_inverse_kinematics)
COOPKIN_BENCH(BM_rmrc_step)
COOPKIN_BENCH(BM_cooperation_tick)
COOPKIN_BENCH(BM_dual_task_rates)
COOPKIN_BENCH(BM_dual_task_rates_relative_first)
COOPKIN_BENCH(BM_slave_rates_solver_dynamic)
COOPKIN_BENCH(BM_dual_task_rates_solver_dynamic)
COOPKIN_BENCH(BM_rmrc_step_solver_dynamic)
COOPKIN_BENCH(BM_inverse_kinematics_solver_dynamic)
// At least one pass over the targets (the per-call max and the success rate cover the whole set).
BENCHMARK_TEMPLATE(BM_ik_zero_seed, double, 6, test::robots::ur5e<double>)
    ->Name("BM_inverse_kinematics_zero_seed/ur5e/double")
    ->Iterations(4 * kIkTargets);
BENCHMARK_TEMPLATE(BM_ik_zero_seed, float, 6, test::robots::ur5e<float>)
    ->Name("BM_inverse_kinematics_zero_seed/ur5e/float")
    ->Iterations(4 * kIkTargets);
BENCHMARK_TEMPLATE(BM_ik_zero_seed, double, 7, test::robots::panda<double>)
    ->Name("BM_inverse_kinematics_zero_seed/panda/double")
    ->Iterations(4 * kIkTargets);
BENCHMARK_TEMPLATE(BM_ik_zero_seed, float, 7, test::robots::panda<float>)
    ->Name("BM_inverse_kinematics_zero_seed/panda/float")
    ->Iterations(4 * kIkTargets);
BENCHMARK_TEMPLATE(BM_latency, double, 0)->Name("BM_latency_slave_velocity/double");
BENCHMARK_TEMPLATE(BM_latency, double, 1)->Name("BM_latency_cooperation_tick/double");

#ifdef COOPKIN_BENCH_WITH_KDL
// ---- the same operations as a KDL user composes them ------------------------------------------------------------
KDL::Frame to_kdl(const Pose<double>& T) {
  KDL::Rotation R(T(0, 0), T(0, 1), T(0, 2), T(1, 0), T(1, 1), T(1, 2), T(2, 0), T(2, 1), T(2, 2));
  return KDL::Frame(R, KDL::Vector(T(0, 3), T(1, 3), T(2, 3)));
}
/// KDL chain from the same joint data, as kdl_parser builds it from URDF: one segment per joint, whose Joint rotates
/// about origin.M * axis through origin.p and whose tip frame is the joint origin; a fixed segment for the tool.
KDL::Chain kdl_chain(const Chain<double, 6>& c) {
  KDL::Chain k;
  for (int i = 0; i < 6; ++i) {
    const KDL::Frame o = to_kdl(c.joint(i).origin());
    const auto& a = c.joint(i).axis();
    const KDL::Vector axis = o.M * KDL::Vector(a.x(), a.y(), a.z());
    k.addSegment(KDL::Segment(KDL::Joint(o.p, axis, KDL::Joint::RotAxis), o));
  }
  k.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::None), to_kdl(c.tool())));
  return k;
}

struct Kdl {
  KDL::Chain master, slave;
  KDL::Frame base;  // slave base in the master base
  KDL::ChainFkSolverPos_recursive fk_m, fk_s;
  KDL::ChainJntToJacSolver jac_m, jac_s;
  KDL::ChainJntToJacDotSolver jd_m, jd_s;
  KDL::ChainIkSolverPos_LMA lma;
  std::vector<KDL::JntArray> qm, qs, qdm, qddm, qds, seed;
  Kdl(const Inputs<double>& in)
      : master(kdl_chain(in.cell.master())),
        slave(kdl_chain(in.cell.slave())),
        base(to_kdl(in.cell.slave_base())),
        fk_m(master),
        fk_s(slave),
        jac_m(master),
        jac_s(slave),
        jd_m(master),
        jd_s(slave),
        lma(slave, (Eigen::Matrix<double, 6, 1>() << 1, 1, 1, 1, 1, 1).finished(), 1e-5, 500, 1e-15) {
    jd_m.setHybridRepresentation();
    jd_s.setHybridRepresentation();
    auto conv = [](const Eigen::Matrix<double, 6, 1>& v) {
      KDL::JntArray a(6);
      a.data = v;
      return a;
    };
    for (int k = 0; k < kRing; ++k) {
      qm.push_back(conv(in.qm[std::size_t(k)]));
      qs.push_back(conv(in.qs[std::size_t(k)]));
      qdm.push_back(conv(in.qdm[std::size_t(k)]));
      qddm.push_back(conv(in.qddm[std::size_t(k)]));
      qds.push_back(conv(in.qds[std::size_t(k)]));
      seed.push_back(conv(in.seed[std::size_t(k)]));
    }
  }
  static Kdl& get() {
    static Kdl k(Inputs<double>::get());
    return k;
  }
  static Eigen::Vector3d v(const KDL::Vector& x) { return Eigen::Vector3d(x.x(), x.y(), x.z()); }

  /// Slave velocity composed from KDL pieces: master FK + Jacobian, slave FK (in O1) + Jacobian, Eigen 6x6 LU.
  Eigen::Matrix<double, 6, 1> slave_velocity(std::size_t k, const Grasp<double>& g) {
    KDL::Frame Tm, Ts;
    KDL::Jacobian Jm(6), Js(6);
    fk_m.JntToCart(qm[k], Tm);
    jac_m.JntToJac(qm[k], Jm);
    fk_s.JntToCart(qs[k], Ts);
    jac_s.JntToJac(qs[k], Js);
    const Eigen::Matrix<double, 6, 1> tw = Jm.data * qdm[k].data;
    const Eigen::Matrix3d R2 = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(Tm.M.data);
    const Eigen::Vector3d w = R2 * g.r, om = tw.tail<3>();
    Eigen::Matrix<double, 6, 1> b;
    b.head<3>() = tw.head<3>() + om.cross(w) + R2 * g.r_dot;
    b.tail<3>() = om + g.theta_dot * R2.col(2);
    const Eigen::Matrix3d Rb = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(base.M.data);
    Eigen::Matrix<double, 6, 1> b1;
    b1.head<3>() = Rb.transpose() * b.head<3>();
    b1.tail<3>() = Rb.transpose() * b.tail<3>();
    (void)Ts;
    return Eigen::Matrix<double, 6, 6>(Js.data).partialPivLu().solve(b1);
  }
  Eigen::Matrix<double, 6, 1> slave_acceleration(std::size_t k, const Grasp<double>& g) {
    KDL::Frame Tm, Ts;
    KDL::Jacobian Jm(6), Js(6);
    KDL::Twist jdm, jds;
    fk_m.JntToCart(qm[k], Tm);
    jac_m.JntToJac(qm[k], Jm);
    jd_m.JntToJacDot(KDL::JntArrayVel(qm[k], qdm[k]), jdm);
    fk_s.JntToCart(qs[k], Ts);
    jac_s.JntToJac(qs[k], Js);
    jd_s.JntToJacDot(KDL::JntArrayVel(qs[k], qds[k]), jds);
    const Eigen::Matrix<double, 6, 1> tw = Jm.data * qdm[k].data;
    Eigen::Matrix<double, 6, 1> acc = Jm.data * qddm[k].data;
    acc.head<3>() += v(jdm.vel);
    acc.tail<3>() += v(jdm.rot);
    const Eigen::Matrix3d R2 = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(Tm.M.data);
    const Eigen::Vector3d w = R2 * g.r, wd = R2 * g.r_dot, om = tw.tail<3>(), o = R2.col(2);
    const Eigen::Vector3d a2 = acc.head<3>(), al = acc.tail<3>();
    Eigen::Matrix<double, 6, 1> b;
    b.head<3>() = a2 + al.cross(w) + om.cross(om.cross(w)) + 2 * om.cross(wd) + R2 * g.r_ddot;
    b.tail<3>() = al + g.theta_ddot * o + g.theta_dot * om.cross(o);
    const Eigen::Matrix3d Rb = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(base.M.data);
    Eigen::Matrix<double, 6, 1> b1;
    b1.head<3>() = Rb.transpose() * b.head<3>() - v(jds.vel);
    b1.tail<3>() = Rb.transpose() * b.tail<3>() - v(jds.rot);
    (void)Ts;
    return Eigen::Matrix<double, 6, 6>(Js.data).partialPivLu().solve(b1);
  }
  /// Velocity and acceleration of one tick, composed as a KDL user would share the work: FK, Jacobian and
  /// JntToJacDot once per arm, one LU factorisation of J_s, two solves.
  void slave_rates(std::size_t k, const Grasp<double>& g, Eigen::Matrix<double, 6, 1>& qd,
                   Eigen::Matrix<double, 6, 1>& qdd) {
    KDL::Frame Tm;
    KDL::Jacobian Jm(6), Js(6);
    KDL::Twist jdm, jds;
    fk_m.JntToCart(qm[k], Tm);
    jac_m.JntToJac(qm[k], Jm);
    jd_m.JntToJacDot(KDL::JntArrayVel(qm[k], qdm[k]), jdm);
    jac_s.JntToJac(qs[k], Js);
    jd_s.JntToJacDot(KDL::JntArrayVel(qs[k], qds[k]), jds);
    const Eigen::Matrix<double, 6, 1> tw = Jm.data * qdm[k].data;
    Eigen::Matrix<double, 6, 1> acc = Jm.data * qddm[k].data;
    acc.head<3>() += v(jdm.vel);
    acc.tail<3>() += v(jdm.rot);
    const Eigen::Matrix3d R2 = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(Tm.M.data);
    const Eigen::Vector3d w = R2 * g.r, wd = R2 * g.r_dot, om = tw.tail<3>(), o = R2.col(2);
    const Eigen::Vector3d a2 = acc.head<3>(), al = acc.tail<3>();
    Eigen::Matrix<double, 6, 1> b, bv;
    bv.head<3>() = tw.head<3>() + om.cross(w) + wd;
    bv.tail<3>() = om + g.theta_dot * o;
    b.head<3>() = a2 + al.cross(w) + om.cross(om.cross(w)) + 2 * om.cross(wd) + R2 * g.r_ddot;
    b.tail<3>() = al + g.theta_ddot * o + g.theta_dot * om.cross(o);
    const Eigen::Matrix3d Rb = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(base.M.data);
    Eigen::Matrix<double, 6, 1> b1, bv1;
    bv1.head<3>() = Rb.transpose() * bv.head<3>();
    bv1.tail<3>() = Rb.transpose() * bv.tail<3>();
    b1.head<3>() = Rb.transpose() * b.head<3>() - v(jds.vel);
    b1.tail<3>() = Rb.transpose() * b.tail<3>() - v(jds.rot);
    const Eigen::PartialPivLU<Eigen::Matrix<double, 6, 6>> lu(Js.data);
    qd = lu.solve(bv1);
    qdd = lu.solve(b1);
  }
};

/// The symmetric solve composed from KDL pieces, as a KDL user would write it (docs/math.md, "The symmetric
/// formulation"): FK, Jacobian and JntToJacDot of both arms, the 12x12 task Jacobian with the modified Rodrigues
/// parameters of the aligned relative rotation, one LU, two solves (velocity and acceleration; no damping).
void kdl_dual_rates(Kdl& K, std::size_t k, const Eigen::Matrix3d& C, const DualTaskMotion<double>& cmd,
                    Eigen::Matrix<double, 12, 1>& qd, Eigen::Matrix<double, 12, 1>& qdd) {
  using M3 = Eigen::Matrix3d;
  using V3 = Eigen::Vector3d;
  KDL::Frame Tm, Ts;
  KDL::Jacobian Jm(6), Js(6);
  KDL::Twist jdm, jds;
  K.fk_m.JntToCart(K.qm[k], Tm);
  K.jac_m.JntToJac(K.qm[k], Jm);
  K.jd_m.JntToJacDot(KDL::JntArrayVel(K.qm[k], K.qdm[k]), jdm);
  K.fk_s.JntToCart(K.qs[k], Ts);
  K.jac_s.JntToJac(K.qs[k], Js);
  K.jd_s.JntToJacDot(KDL::JntArrayVel(K.qs[k], K.qds[k]), jds);
  const M3 R2 = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(Tm.M.data);
  const M3 Rb = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(K.base.M.data);
  const KDL::Frame T1k = K.base * Ts;
  const M3 R1 = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(T1k.M.data);
  const V3 p12 = Kdl::v(T1k.p) - Kdl::v(Tm.p);
  Eigen::Quaterniond q(M3(R1 * C * R2.transpose()));
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const V3 sg = q.vec() / (1 + q.w());
  auto skew = [](const V3& v) {
    M3 S;
    S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
    return S;
  };
  const M3 S = skew(sg), I = M3::Identity();
  Eigen::Matrix<double, 6, 6> J1;
  J1.topRows<3>() = Rb * Js.data.topRows<3>();
  J1.bottomRows<3>() = Rb * Js.data.bottomRows<3>();
  const Eigen::Matrix<double, 6, 6> J2 = Jm.data;
  Eigen::Matrix<double, 12, 12> J;
  J.block<3, 6>(0, 0) = 0.5 * J2.topRows<3>();
  J.block<3, 6>(3, 0) = 0.5 * (I + S) * J2.bottomRows<3>();
  J.block<3, 6>(6, 0) = -J2.topRows<3>() + skew(p12) * J2.bottomRows<3>();
  J.block<3, 6>(9, 0) = -J2.bottomRows<3>();
  J.block<3, 6>(0, 6) = 0.5 * J1.topRows<3>();
  J.block<3, 6>(3, 6) = 0.5 * (I - S) * J1.bottomRows<3>();
  J.block<3, 6>(6, 6) = J1.topRows<3>();
  J.block<3, 6>(9, 6) = J1.bottomRows<3>();
  // Tool twists and bias accelerations (O2), then the task's bias (its acceleration at qddot = 0).
  const Eigen::Matrix<double, 6, 1> t2 = J2 * K.qdm[k].data, t1 = J1 * K.qds[k].data;
  const V3 w1 = t1.tail<3>(), w2 = t2.tail<3>(), b2v = Kdl::v(jdm.vel), b2w = Kdl::v(jdm.rot);
  const V3 b1v = Rb * Kdl::v(jds.vel), b1w = Rb * Kdl::v(jds.rot);
  const V3 wq = w1 - q.toRotationMatrix() * w2;
  const double s2 = sg.squaredNorm();
  const V3 sdot = 0.25 * ((1 - s2) * wq - 2 * sg.cross(wq) + 2 * sg * sg.dot(wq));
  Eigen::Matrix<double, 12, 1> bias, b, bd;
  bias << 0.5 * (b1v + b2v), 0.5 * (b1w + b2w) + 0.5 * (b1w - b2w).cross(sg) + 0.5 * (w1 - w2).cross(sdot),
      b1v - b2v - b2w.cross(p12) - w2.cross(t1.head<3>() - t2.head<3>()), b1w - b2w;
  const V3 rv = R2 * cmd.relative.twist.head<3>(), rw = R2 * cmd.relative.twist.tail<3>();
  b << cmd.absolute.twist, rv, rw;
  bd << cmd.absolute.acceleration, w2.cross(rv) + R2 * cmd.relative.acceleration.head<3>(),
      w2.cross(rw) + R2 * cmd.relative.acceleration.tail<3>();
  const Eigen::PartialPivLU<Eigen::Matrix<double, 12, 12>> lu(J);
  qd = lu.solve(b);
  qdd = lu.solve(Eigen::Matrix<double, 12, 1>(bd - bias));
}
void BM_kdl_dual_task_rates(benchmark::State& state) {
  auto& K = Kdl::get();
  const auto& in = Inputs<double>::get();
  Eigen::Matrix<double, 12, 1> qd, qdd;
  RING_LOOP(K) {
    kdl_dual_rates(K, k, in.dual_options[k].alignment, in.dual_command[k], qd, qdd);
    benchmark::DoNotOptimize(qd);
    benchmark::DoNotOptimize(qdd);
  }
}

void BM_kdl_forward_kinematics(benchmark::State& state) {
  auto& K = Kdl::get();
  KDL::Frame T;
  RING_LOOP(K) {
    K.fk_m.JntToCart(K.qm[k], T);
    benchmark::DoNotOptimize(T);
  }
}
void BM_kdl_jacobian(benchmark::State& state) {
  auto& K = Kdl::get();
  KDL::Jacobian J(6);
  RING_LOOP(K) {
    K.jac_m.JntToJac(K.qm[k], J);
    benchmark::DoNotOptimize(J.data);
  }
}
void BM_kdl_pose_and_jacobian(benchmark::State& state) {
  auto& K = Kdl::get();
  KDL::Frame T;
  KDL::Jacobian J(6);
  RING_LOOP(K) {
    K.fk_m.JntToCart(K.qm[k], T);
    K.jac_m.JntToJac(K.qm[k], J);
    benchmark::DoNotOptimize(T);
    benchmark::DoNotOptimize(J.data);
  }
}
void BM_kdl_jacobian_dot_times_qdot(benchmark::State& state) {
  auto& K = Kdl::get();
  KDL::Twist t;
  RING_LOOP(K) {
    K.jd_m.JntToJacDot(KDL::JntArrayVel(K.qm[k], K.qdm[k]), t);
    benchmark::DoNotOptimize(t);
  }
}
void BM_kdl_slave_velocity(benchmark::State& state) {
  auto& K = Kdl::get();
  const auto& in = Inputs<double>::get();
  RING_LOOP(K) { benchmark::DoNotOptimize(K.slave_velocity(k, in.grasp[k])); }
}
void BM_kdl_slave_acceleration(benchmark::State& state) {
  auto& K = Kdl::get();
  const auto& in = Inputs<double>::get();
  RING_LOOP(K) { benchmark::DoNotOptimize(K.slave_acceleration(k, in.grasp[k])); }
}
void BM_kdl_slave_rates(benchmark::State& state) {
  auto& K = Kdl::get();
  const auto& in = Inputs<double>::get();
  Eigen::Matrix<double, 6, 1> qd, qdd;
  RING_LOOP(K) {
    K.slave_rates(k, in.grasp[k], qd, qdd);
    benchmark::DoNotOptimize(qd);
    benchmark::DoNotOptimize(qdd);
  }
}
void BM_kdl_constraint_residual(benchmark::State& state) {
  auto& K = Kdl::get();
  const auto& in = Inputs<double>::get();
  KDL::Frame Tm, Ts;
  RING_LOOP(K) {
    K.fk_m.JntToCart(K.qm[k], Tm);
    K.fk_s.JntToCart(K.qs[k], Ts);
    const auto& g = in.grasp[k];
    const KDL::Frame rel(KDL::Rotation::RotZ(g.theta + M_PI) * KDL::Rotation::RotX(M_PI),
                         KDL::Vector(g.r.x(), g.r.y(), g.r.z()));
    benchmark::DoNotOptimize(KDL::diff(K.base * Ts, Tm * rel));
  }
}
void BM_kdl_ik_lma(benchmark::State& state) {
  auto& K = Kdl::get();
  const auto& in = Inputs<double>::get();
  KDL::JntArray out(6);
  long ok = 0;
  RING_LOOP(K) {
    const int rc = K.lma.CartToJnt(K.seed[k], to_kdl(in.target[k]), out);
    ok += rc >= 0 ? 1 : 0;
    benchmark::DoNotOptimize(out.data);
  }
  state.counters["success"] = benchmark::Counter(double(ok), benchmark::Counter::kAvgIterations);
}
void BM_kdl_rmrc_step(benchmark::State& state) {
  auto& K = Kdl::get();
  const auto& in = Inputs<double>::get();
  KDL::Jacobian J(6);
  RING_LOOP(K) {
    K.jac_m.JntToJac(K.qm[k], J);
    benchmark::DoNotOptimize(Eigen::Matrix<double, 6, 6>(J.data).partialPivLu().solve(in.err[k]));
  }
}
void BM_kdl_cooperation_tick(benchmark::State& state) {
  auto& K = Kdl::get();
  const auto& in = Inputs<double>::get();
  KDL::Frame T;
  KDL::JntArray out(6);
  RING_LOOP(K) {
    // master IK by LMA from the previous tick's joints, then the slave velocity and acceleration
    K.fk_m.JntToCart(K.qm[k], T);
    KDL::ChainIkSolverPos_LMA& lma = K.lma;  // same chain geometry for both arms
    benchmark::DoNotOptimize(lma.CartToJnt(K.qm[(k + 1) % kRing], T, out));
    benchmark::DoNotOptimize(K.slave_velocity(k, in.grasp[k]));
    benchmark::DoNotOptimize(K.slave_acceleration(k, in.grasp[k]));
  }
}
BENCHMARK(BM_kdl_forward_kinematics)->Name("BM_forward_kinematics/kdl");
BENCHMARK(BM_kdl_jacobian)->Name("BM_jacobian/kdl");
BENCHMARK(BM_kdl_pose_and_jacobian)->Name("BM_pose_and_jacobian/kdl");
BENCHMARK(BM_kdl_jacobian_dot_times_qdot)->Name("BM_jacobian_dot_times_qdot/kdl");
BENCHMARK(BM_kdl_slave_velocity)->Name("BM_slave_velocity/kdl");
BENCHMARK(BM_kdl_slave_acceleration)->Name("BM_slave_acceleration/kdl");
BENCHMARK(BM_kdl_slave_rates)->Name("BM_slave_rates/kdl");
BENCHMARK(BM_kdl_slave_rates)->Name("BM_slave_velocity_and_acceleration/kdl");
BENCHMARK(BM_kdl_slave_velocity)->Name("BM_slave_velocity_dynamic/kdl");
BENCHMARK(BM_kdl_constraint_residual)->Name("BM_constraint_residual/kdl");
BENCHMARK(BM_kdl_ik_lma)->Name("BM_powercube_ik/kdl");
BENCHMARK(BM_kdl_ik_lma)->Name("BM_inverse_kinematics/kdl");
BENCHMARK(BM_kdl_rmrc_step)->Name("BM_rmrc_step/kdl");
BENCHMARK(BM_kdl_cooperation_tick)->Name("BM_cooperation_tick/kdl");
BENCHMARK(BM_kdl_dual_task_rates)->Name("BM_dual_task_rates/kdl");

/// Both libraries give the same numbers on the benchmark inputs.
int check() {
  auto& K = Kdl::get();
  const auto& in = Inputs<double>::get();
  double e_fk = 0, e_j = 0, e_jd = 0, e_v = 0, e_a = 0, e_ik = 0, e_ik_res = 0, e_ik_res_kdl = 0, e_dual = 0;
  for (std::size_t k = 0; k < kRing; ++k) {
    KDL::Frame T;
    K.fk_m.JntToCart(K.qm[k], T);
    const Pose<double> P = forward_kinematics(in.cell.master(), in.qm[k]);
    for (int r = 0; r < 3; ++r) {
      e_fk = std::max(e_fk, std::fabs(T.p(r) - P(r, 3)));
      for (int c = 0; c < 3; ++c) e_fk = std::max(e_fk, std::fabs(T.M(r, c) - P(r, c)));
    }
    KDL::Jacobian J(6);
    K.jac_m.JntToJac(K.qm[k], J);
    e_j = std::max(e_j, (J.data - jacobian(in.cell.master(), in.qm[k])).cwiseAbs().maxCoeff());
    KDL::Twist t;
    K.jd_m.JntToJacDot(KDL::JntArrayVel(K.qm[k], K.qdm[k]), t);
    const auto jd = jacobian_dot_times_qdot(in.cell.master(), in.qm[k], in.qdm[k]);
    for (int r = 0; r < 3; ++r) e_jd = std::max({e_jd, std::fabs(t.vel(r) - jd(r)), std::fabs(t.rot(r) - jd(3 + r))});
    e_v = std::max(
        e_v, (K.slave_velocity(k, in.grasp[k]) - slave_velocity(in.cell, in.master[k], in.slave[k], in.grasp[k]).qdot)
                 .cwiseAbs()
                 .maxCoeff());
    Eigen::Matrix<double, 6, 1> qd_k, qdd_k;
    K.slave_rates(k, in.grasp[k], qd_k, qdd_k);
    const auto rates = slave_rates(in.cell, in.master[k], in.slave[k], in.grasp[k]);
    e_v = std::max(e_v, (qd_k - rates.qdot).cwiseAbs().maxCoeff());
    e_a = std::max(e_a, (qdd_k - rates.qddot).cwiseAbs().maxCoeff());
    e_v = std::max(e_v, (K.slave_velocity(k, in.grasp[k]) -
                         slave_velocity(in.dyn, in.master_d[k], in.slave_d[k], in.grasp[k]).qdot)
                            .cwiseAbs()
                            .maxCoeff());
    e_a = std::max(e_a, (K.slave_acceleration(k, in.grasp[k]) -
                         slave_acceleration(in.cell, in.master[k], in.slave[k], in.grasp[k]).qddot)
                            .cwiseAbs()
                            .maxCoeff());
    Eigen::Matrix<double, 12, 1> dqd, dqdd;
    kdl_dual_rates(K, k, in.dual_options[k].alignment, in.dual_command[k], dqd, dqdd);
    const auto dual = dual_task_rates(in.cell, in.master[k], in.slave[k], in.dual_command[k], in.dual_options[k]);
    Eigen::Matrix<double, 12, 1> ours_qd, ours_qdd;
    ours_qd << dual.master.qdot, dual.slave.qdot;
    ours_qdd << dual.master.qddot, dual.slave.qddot;
    e_dual = std::max({e_dual, (dqd - ours_qd).cwiseAbs().maxCoeff(), (dqdd - ours_qdd).cwiseAbs().maxCoeff()});
    DualTaskOptions<double> first = in.dual_options[k];
    first.priority = DualTaskPriority::relative_first;
    const auto dual_first = dual_task_rates(in.cell, in.master[k], in.slave[k], in.dual_command[k], first);
    ours_qd << dual_first.master.qdot, dual_first.slave.qdot;
    ours_qdd << dual_first.master.qddot, dual_first.slave.qddot;
    e_dual = std::max({e_dual, (dqd - ours_qd).cwiseAbs().maxCoeff(), (dqdd - ours_qdd).cwiseAbs().maxCoeff()});
    KDL::JntArray out(6);
    K.lma.CartToJnt(K.seed[k], to_kdl(in.target[k]), out);
    const Eigen::Matrix<double, 6, 1> q_kdl = out.data;
    const auto ours = models::powercube_ik_nearest(in.cell.slave(), in.target[k], in.seed[k]);
    e_ik = std::max(e_ik, (q_kdl - ours.q).cwiseAbs().maxCoeff());
    e_ik_res_kdl = std::max(e_ik_res_kdl, pose_error(forward_kinematics(in.cell.slave(), q_kdl), in.target[k]).norm());
    e_ik_res = std::max(e_ik_res, ours.diagnostics.residual_norm);
  }
  std::printf(
      "coopkin vs KDL on the %d benchmark inputs (max abs difference): FK %.1e, Jacobian %.1e, Jdot*qdot %.1e, "
      "slave velocity %.1e, slave acceleration %.1e (fixed, dynamic, fused), IK joints (LMA vs closed form) %.1e; IK "
      "pose residual "
      "closed form %.1e, KDL LMA %.1e; symmetric solve (both arms' rates, weighted and relative first) %.1e\n",
      kRing, e_fk, e_j, e_jd, e_v, e_a, e_ik, e_ik_res, e_ik_res_kdl, e_dual);
  const bool ok = e_fk < 1e-12 && e_j < 1e-12 && e_jd < 1e-11 && e_v < 1e-9 && e_a < 1e-8 && e_ik < 1e-4 &&
                  e_ik_res < 1e-12 && e_ik_res_kdl < 1e-5 && e_dual < 1e-8;
  std::printf("check: %s\n", ok ? "1 passed, 0 failed" : "0 passed, 1 failed");
  return ok ? 0 : 1;
}
#else
int check() {
  std::printf("check: built without KDL, nothing to compare\n");
  return 0;
}
#endif

/// Instruction-count mode (benchmarks/count runs it under callgrind): `--count OP N` runs OP N times over the input
/// ring and nothing else, so that (Ir(2N) - Ir(N)) / N is the instruction count of one OP.
template <typename S>
bool count_coopkin(const std::string& op, long n) {
  const auto& in = Inputs<S>::get();
  const char* names[] = {"slave_velocity", "slave_acceleration", "slave_rates", "slave_velocity_dynamic",
                         "powercube_ik", "powercube_ik_all", "forward_kinematics", "jacobian", "rmrc_step",
                         // run-time sizes: the free function, and the solver objects (built before the loop)
                         "slave_rates_dynamic", "slave_rates_solver_dynamic", "dual_task_rates",
                         "dual_task_rates_dynamic", "dual_task_rates_solver_dynamic", "rmrc_step_dynamic",
                         "rmrc_step_solver_dynamic", "inverse_kinematics", "inverse_kinematics_dynamic",
                         "inverse_kinematics_solver_dynamic"};
  int which = -1;
  for (int i = 0; i < int(sizeof names / sizeof names[0]); ++i)
    if (op == names[i]) which = i;
  if (which < 0) return false;
  SlaveSolver<S, Eigen::Dynamic, Eigen::Dynamic> slave_solver(in.dyn);
  DualTaskSolver<S, Eigen::Dynamic, Eigen::Dynamic> dual_solver(in.dyn);
  RmrcSolver<S, Eigen::Dynamic> rmrc_solver(in.dyn.master());
  IkSolver<S, Eigen::Dynamic> ik_solver(in.dyn.slave());
  for (long i = 0; i < n; ++i) {  // the operation is chosen once, outside the counted loop body
    const std::size_t k = std::size_t(i % kRing);
    switch (which) {
      case 0:
        benchmark::DoNotOptimize(slave_velocity(in.cell, in.master[k], in.slave[k], in.grasp[k]));
        break;
      case 1:
        benchmark::DoNotOptimize(slave_acceleration(in.cell, in.master[k], in.slave[k], in.grasp[k]));
        break;
      case 2:
        benchmark::DoNotOptimize(slave_rates(in.cell, in.master[k], in.slave[k], in.grasp[k]));
        break;
      case 3:
        benchmark::DoNotOptimize(slave_velocity(in.dyn, in.master_d[k], in.slave_d[k], in.grasp[k]));
        break;
      case 4:
        benchmark::DoNotOptimize(models::powercube_ik_nearest(in.cell.slave(), in.target[k], in.seed[k]));
        break;
      case 5:
        benchmark::DoNotOptimize(models::powercube_ik_all(in.cell.slave(), in.target[k]));
        break;
      case 6:
        benchmark::DoNotOptimize(forward_kinematics(in.cell.master(), in.qm[k]));
        break;
      case 7:
        benchmark::DoNotOptimize(jacobian(in.cell.master(), in.qm[k]));
        break;
      case 8:
        benchmark::DoNotOptimize(rmrc_step(in.cell.master(), in.qm[k], in.err[k]));
        break;
      case 9:
        benchmark::DoNotOptimize(slave_rates(in.dyn, in.master_d[k], in.slave_d[k], in.grasp[k]));
        break;
      case 10:
        benchmark::DoNotOptimize(slave_solver.rates(in.master_d[k], in.slave_d[k], in.grasp[k]).qdot.data());
        break;
      case 11:
        benchmark::DoNotOptimize(
            dual_task_rates(in.cell, in.master[k], in.slave[k], in.dual_command[k], in.dual_options[k]));
        break;
      case 12:
        benchmark::DoNotOptimize(
            dual_task_rates(in.dyn, in.master_d[k], in.slave_d[k], in.dual_command[k], in.dual_options[k]));
        break;
      case 13:
        benchmark::DoNotOptimize(
            dual_solver.rates(in.master_d[k], in.slave_d[k], in.dual_command[k], in.dual_options[k])
                .master.qdot.data());
        break;
      case 14:
        benchmark::DoNotOptimize(rmrc_step(in.dyn.master(), in.qm_d[k], in.err[k]));
        break;
      case 15:
        benchmark::DoNotOptimize(rmrc_solver.step(in.qm_d[k], in.err[k]).q_next.data());
        break;
      case 16:
        benchmark::DoNotOptimize(inverse_kinematics(in.cell.slave(), in.seed[k], in.target[k]));
        break;
      case 17:
        benchmark::DoNotOptimize(
            inverse_kinematics(in.dyn.slave(), Eigen::Matrix<S, Eigen::Dynamic, 1>(in.seed[k]), in.target[k]));
        break;
      default:
        benchmark::DoNotOptimize(ik_solver.solve(in.seed[k], in.target[k]).q.data());
        break;
    }
  }
  return true;
}
int count(const std::string& op, long n) {
  const auto slash = op.find('/');
  const std::string name = op.substr(0, slash), kind = slash == std::string::npos ? "double" : op.substr(slash + 1);
  Inputs<double>::get();  // built before the counted loop in both runs
  Inputs<float>::get();
  bool known = false;
  if (kind == "double")
    known = count_coopkin<double>(name, n);
  else if (kind == "float")
    known = count_coopkin<float>(name, n);
#ifdef COOPKIN_BENCH_WITH_KDL
  else if (kind == "kdl") {
    auto& K = Kdl::get();
    const auto& in = Inputs<double>::get();
    Eigen::Matrix<double, 6, 1> qd, qdd;
    known = name == "slave_velocity" || name == "slave_rates";
    const bool rates = name == "slave_rates";
    for (long i = 0; known && i < n; ++i) {
      const std::size_t k = std::size_t(i % kRing);
      if (!rates) {
        benchmark::DoNotOptimize(K.slave_velocity(k, in.grasp[k]));
      } else {
        K.slave_rates(k, in.grasp[k], qd, qdd);
        benchmark::DoNotOptimize(qdd);
      }
    }
  }
#endif
  if (!known) {
    std::fprintf(stderr, "bench_coopkin --count: unknown operation '%s'\n", op.c_str());
    return 2;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--check") == 0) return check();
    if (std::strcmp(argv[i], "--count") == 0) {
      if (i + 2 >= argc) {
        std::fprintf(stderr, "usage: bench_coopkin --count OP[/double|/float|/kdl] N (N in [1, 1e9])\n");
        return 2;
      }
      const long n = std::atol(argv[i + 2]);
      if (n < 1 || n > 1000000000L) {
        std::fprintf(stderr, "bench_coopkin --count: N must be in [1, 1e9], got '%s'\n", argv[i + 2]);
        return 2;
      }
      return count(argv[i + 1], n);
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
