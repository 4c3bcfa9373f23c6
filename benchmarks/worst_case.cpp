// SPDX-License-Identifier: BSD-3-Clause
// The worst case of a tick: the most instructions any path of slave_rates and dual_task_rates takes, found by a
// search over hard inputs (docs/firmware.md, "The worst-case tick"): the largest count it finds, not a proof of a
// bound. Each class is one path: ok (the fast path, or the SVD where its certificate fails), damped or singular near
// a singularity (the SVD), limits held with joints saturating, the task scaled; the symmetric solve weighted and
// relative first, the limits held. For each class the program draws candidates, keeps those that take the class's path
// (their status and task scale say so), and runs the kept ones once more between callgrind's client requests
// (CALLGRIND_ZERO_STATS before, CALLGRIND_DUMP_STATS_AT(class) after). benchmarks/worst_case runs it under callgrind
// and prints the largest and the median count per class. Natively the requests do nothing, and the program fails
// when a class found too few candidates (the test run checks that every class still reaches its path).
//   bench_worst_case [candidates per class (default 60)]
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#elif defined(COOPKIN_REQUIRE_CALLGRIND)  // bench_worst_case_count: without the requests it would count nothing
#error "bench_worst_case_count needs <valgrind/callgrind.h> (apt-get install valgrind)"
#else
#define CALLGRIND_ZERO_STATS
#define CALLGRIND_DUMP_STATS_AT(x) ((void)(x))
#endif

#include "coopkin/coopkin.hpp"
#include "coopkin/models/powercube.hpp"
#include "inputs.hpp"  // examples/firmware: the firmware's inputs, counted here too (the host-to-target ratio)
#include "robots.hpp"

namespace {

using namespace coopkin;

template <typename S, int N>
Eigen::Matrix<S, N, 1> uniform_q(const Chain<S, N>& c, std::mt19937& rng, double margin) {
  Eigen::Matrix<S, N, 1> q(c.size());
  for (Eigen::Index i = 0; i < c.size(); ++i) {
    const double lo = double(c.joint(i).limits().lower), hi = double(c.joint(i).limits().upper);
    std::uniform_real_distribution<double> u(lo + margin * (hi - lo), hi - margin * (hi - lo));
    q(i) = S(u(rng));
  }
  return q;
}

template <typename S, int N>
Eigen::Matrix<S, N, 1> uniform_vec(Eigen::Index n, std::mt19937& rng, double amplitude) {
  std::uniform_real_distribution<double> u(-amplitude, amplitude);
  Eigen::Matrix<S, N, 1> v(n);
  for (Eigen::Index i = 0; i < n; ++i) v(i) = S(u(rng));
  return v;
}

/// One class: its name (the dump's label), the candidates kept and drawn.
struct Tally {
  std::string name;
  int kept{0}, drawn{0};
};

int g_failures = 0;
volatile double g_sink = 0;

/// Draws candidates with make(rng) -> (bool takes_the_path, measure()) until `want` are kept (at most 200 x want
/// draws), and runs measure() of each kept one between the client requests.
template <typename Make>
void search(const std::string& name, int want, std::mt19937& rng, Make make) {
  Tally t{name};
  while (t.kept < want && t.drawn < 200 * want) {
    ++t.drawn;
    auto c = make(rng);
    if (!c.first) continue;
    ++t.kept;
    CALLGRIND_ZERO_STATS;
    c.second();
    CALLGRIND_DUMP_STATS_AT(name.c_str());
  }
  std::printf("%-58s %4d kept of %6d drawn\n", name.c_str(), t.kept, t.drawn);
  if (t.kept < want) ++g_failures;
}

bool damped_or_singular(Status s) { return s == Status::damped || s == Status::singular; }

/// slave_rates on a pair, its classes.
template <typename S, int NM, int NS>
void slave_rates_classes(const std::string& pair_name, const CooperativePair<S, NM, NS>& pair, int wrist,
                         const std::string& scalar, int want, std::mt19937& rng) {
  const Chain<S, NM>& m = pair.master();
  const Chain<S, NS>& s = pair.slave();
  CooperationOptions<S> plain;
  if constexpr (NS > 6) {
    plain.null_space.objective = NullSpaceObjective::joint_limit_avoidance;
    plain.null_space.gain = S(1);
  }
  struct Tick {
    ArmState<S, NM> master;
    ArmState<S, NS> slave;
    Grasp<S> grasp;
  };
  // A tick of the pair: master joints, speeds and accelerations of the given size, the slave at qs, the grasp that
  // closes the chain there, moving.
  auto tick = [&](std::mt19937& r, const Eigen::Matrix<S, NS, 1>& qs, double speed) {
    const Eigen::Matrix<S, NM, 1> qm = uniform_q(m, r, 0.1);
    Tick t{ArmState<S, NM>(qm, uniform_vec<S, NM>(m.size(), r, speed), uniform_vec<S, NM>(m.size(), r, 2 * speed)),
           ArmState<S, NS>(qs, uniform_vec<S, NS>(s.size(), r, 0.2 * speed)), Grasp<S>{}};
    t.grasp = closing_grasp(pair, ArmState<S, NM>(qm), ArmState<S, NS>(qs));
    t.grasp.r_dot = uniform_vec<S, 3>(3, r, 0.02);
    t.grasp.theta_dot = S(0.2);
    return t;
  };
  auto measure = [&](const Tick& t, const CooperationOptions<S>& o) {
    return [&pair, t, o] { g_sink = g_sink + double(slave_rates(pair, t.master, t.slave, t.grasp, o).qddot(0)); };
  };
  const std::string p = "slave_rates " + pair_name + " " + scalar + ": ";
  search(p + "ok", want, rng, [&](std::mt19937& r) {
    const Tick t = tick(r, uniform_q(s, r, 0.1), 0.3);
    return std::make_pair(slave_rates(pair, t.master, t.slave, t.grasp, plain).status == Status::ok, measure(t, plain));
  });
  search(p + "damped or singular (SVD)", want, rng, [&](std::mt19937& r) {
    Eigen::Matrix<S, NS, 1> qs = uniform_q(s, r, 0.1);
    qs(wrist) = S(std::uniform_real_distribution<double>(-0.02, 0.02)(r));
    const Tick t = tick(r, qs, 0.3);
    return std::make_pair(damped_or_singular(slave_rates(pair, t.master, t.slave, t.grasp, plain).status),
                          measure(t, plain));
  });
  CooperationOptions<S> hold = plain;
  hold.hold_limits = true;
  // Holding the limits: a fast master (up to 2.5 rad/s) and a slave near its limits (margin 2 %).
  auto held_tick = [&](std::mt19937& r) { return tick(r, uniform_q(s, r, 0.02), 2.5); };
  if constexpr (NS > 6) {
    search(p + "hold_limits, joints saturated, whole task", want, rng, [&](std::mt19937& r) {
      const Tick t = held_tick(r);
      const auto free_run = slave_rates(pair, t.master, t.slave, t.grasp, plain);
      const auto held = slave_rates(pair, t.master, t.slave, t.grasp, hold);
      const bool path = free_run.status == Status::ok && free_run.limits.any() && held.diagnostics.task_scale == S(1) &&
                        held.diagnostics.acceleration_task_scale == S(1);
      return std::make_pair(path, measure(t, hold));
    });
  }
  search(p + "hold_limits, task scaled", want, rng, [&](std::mt19937& r) {
    const Tick t = held_tick(r);
    const auto held = slave_rates(pair, t.master, t.slave, t.grasp, hold);
    return std::make_pair(held.status == Status::ok && held.diagnostics.task_scale < S(1), measure(t, hold));
  });
  search(p + "hold_limits, task scaled, near a singularity", want, rng, [&](std::mt19937& r) {
    Eigen::Matrix<S, NS, 1> qs = uniform_q(s, r, 0.02);
    qs(wrist) = S(std::uniform_real_distribution<double>(-0.02, 0.02)(r));
    const Tick t = tick(r, qs, 2.5);
    const auto held = slave_rates(pair, t.master, t.slave, t.grasp, hold);
    return std::make_pair(damped_or_singular(held.status) && held.diagnostics.task_scale < S(1), measure(t, hold));
  });
}

/// dual_task_rates on a pair, weighted and relative first, its classes.
template <typename S, int NM, int NS>
void dual_task_classes(const std::string& pair_name, const CooperativePair<S, NM, NS>& pair, int wrist,
                       const std::string& scalar, int want, std::mt19937& rng) {
  const Chain<S, NM>& m = pair.master();
  const Chain<S, NS>& s = pair.slave();
  for (const DualTaskPriority priority : {DualTaskPriority::weighted, DualTaskPriority::relative_first}) {
    DualTaskOptions<S> o;
    o.priority = priority;
    o.pose_gain = S(5);
    if constexpr (NM + NS > 12) {
      o.null_space.objective = NullSpaceObjective::joint_limit_avoidance;
      o.null_space.gain = S(1);
    }
    struct Tick {
      ArmState<S, NM> master;
      ArmState<S, NS> slave;
      DualTaskMotion<S> command;
      DualTaskOptions<S> options;
    };
    auto tick = [&](std::mt19937& r, const Eigen::Matrix<S, NS, 1>& qs) {
      const Eigen::Matrix<S, NM, 1> qm = uniform_q(m, r, 0.1);
      Tick t{ArmState<S, NM>(qm, uniform_vec<S, NM>(m.size(), r, 0.3)),
             ArmState<S, NS>(qs, uniform_vec<S, NS>(s.size(), r, 0.3)),
             {},
             o};
      const Pose<S> T2 = forward_kinematics(m, qm), T1 = pair.slave_base() * forward_kinematics(s, qs);
      t.options.alignment = (T2.linear().transpose() * T1.linear()).transpose();
      t.command = dual_task_motion(pair, t.master, t.slave, t.options);
      t.command.absolute.twist = uniform_vec<S, 6>(6, r, 0.2);
      t.command.relative.twist = uniform_vec<S, 6>(6, r, 0.05);
      return t;
    };
    auto measure = [&](const Tick& t) {
      return [&pair, t] {
        g_sink = g_sink + double(dual_task_rates(pair, t.master, t.slave, t.command, t.options).slave.qddot(0));
      };
    };
    const std::string p = "dual_task_rates " + pair_name + " " + scalar +
                          (priority == DualTaskPriority::weighted ? " weighted: " : " relative first: ");
    search(p + "ok", want, rng, [&](std::mt19937& r) {
      const Tick t = tick(r, uniform_q(s, r, 0.1));
      return std::make_pair(dual_task_rates(pair, t.master, t.slave, t.command, t.options).status == Status::ok,
                            measure(t));
    });
    search(p + "damped or singular (SVD)", want, rng, [&](std::mt19937& r) {
      Eigen::Matrix<S, NS, 1> qs = uniform_q(s, r, 0.1);
      qs(wrist) = S(std::uniform_real_distribution<double>(-0.02, 0.02)(r));
      const Tick t = tick(r, qs);
      return std::make_pair(damped_or_singular(dual_task_rates(pair, t.master, t.slave, t.command, t.options).status),
                            measure(t));
    });
    if (priority != DualTaskPriority::weighted) continue;
    // The limits held (weighted priority only): commands lo to hi times as fast, so that joints of both arms saturate
    // (1-4: often with a joint set that meets the task; 2-30: mostly scaled).
    auto held_tick = [&](std::mt19937& r, const Eigen::Matrix<S, NS, 1>& qs, double lo = 2, double hi = 30) {
      Tick t = tick(r, qs);
      t.options.hold_limits = true;
      t.command.absolute.twist *= S(std::uniform_real_distribution<double>(lo, hi)(r));
      return t;
    };
    if constexpr (NM + NS > 12) {  // a 6+6 pair has no freedom: it scales at once
      search(p + "hold_limits, joints saturated, whole task", want, rng, [&](std::mt19937& r) {
        const Tick t = held_tick(r, uniform_q(s, r, 0.1), 1, 4);
        DualTaskOptions<S> plain = t.options;
        plain.hold_limits = false;
        const auto held = dual_task_rates(pair, t.master, t.slave, t.command, t.options);
        const auto free = dual_task_rates(pair, t.master, t.slave, t.command, plain);
        const bool path = held.status == Status::ok && held.diagnostics.task_scale == S(1) &&
                          (free.master.limits.any() || free.slave.limits.any());
        return std::make_pair(path, measure(t));
      });
    }
    search(p + "hold_limits, task scaled", want, rng, [&](std::mt19937& r) {
      const Tick t = held_tick(r, uniform_q(s, r, 0.1));
      const auto held = dual_task_rates(pair, t.master, t.slave, t.command, t.options);
      return std::make_pair(held.status == Status::ok && held.diagnostics.task_scale < S(1), measure(t));
    });
    search(p + "hold_limits, task scaled, near a singularity", want, rng, [&](std::mt19937& r) {
      Eigen::Matrix<S, NS, 1> qs = uniform_q(s, r, 0.1);
      qs(wrist) = S(std::uniform_real_distribution<double>(-0.02, 0.02)(r));
      const Tick t = held_tick(r, qs);
      const auto held = dual_task_rates(pair, t.master, t.slave, t.command, t.options);
      return std::make_pair(damped_or_singular(held.status) && held.diagnostics.task_scale < S(1), measure(t));
    });
  }
}

template <typename S>
void run(const std::string& scalar, int want) {
  std::mt19937 rng(2026);
  const CooperativePair<S, 6, 6> cell = models::powercube_cell<S>();
  Pose<S> base = Pose<S>::Identity();  // the iiwa14's base 0.9 m from the UR5e's, turned to face it
  base.translation() << S(0.9), S(0.1), S(0);
  base.linear() = Eigen::AngleAxis<S>(S(3), Vector3<S>::UnitZ()).toRotationMatrix();
  const CooperativePair<S, 6, 7> ur_iiwa(test::robots::ur5e<S>(), test::robots::iiwa14<S>(), base);
  // The wrist joint whose zero is a singularity: the PowerCube's fifth, the iiwa14's sixth.
  slave_rates_classes<S, 6, 6>("6+6 PowerCube cell", cell, 4, scalar, want, rng);
  slave_rates_classes<S, 6, 7>("6+7 UR5e -> iiwa14", ur_iiwa, 5, scalar, want, rng);
  dual_task_classes<S, 6, 6>("6+6 PowerCube cell", cell, 4, scalar, want, rng);
  dual_task_classes<S, 6, 7>("6+7 UR5e + iiwa14", ur_iiwa, 5, scalar, want, rng);
}

/// The firmware's own inputs (examples/firmware/inputs.hpp, float), one call each: docs/firmware.md relates the
/// target's count of each to the host's, and so scales the host's worst case to the target.
void firmware_inputs() {
  const auto cell = models::powercube_cell<float>();
  const fw::Inputs<float> in;
  auto once = [](const char* name, auto f) {
    CALLGRIND_ZERO_STATS;
    f();
    CALLGRIND_DUMP_STATS_AT(name);
  };
  const ArmState<float, 6> m(in.qm, in.qdm, in.qddm), mf(in.qm, in.qdm_fast, in.qddm_fast), s(in.qs, in.qds),
      sw(in.qs_wrist, in.qds);
  CooperationOptions<float> hold;
  hold.hold_limits = true;
  DualTaskOptions<float> first = in.dual_options_wrist;
  first.priority = DualTaskPriority::relative_first;
  const auto held = slave_rates(cell, mf, sw, in.grasp_wrist, hold);
  const Status st[6] = {slave_rates(cell, m, s, in.grasp).status,
                        slave_rates(cell, m, sw, in.grasp_wrist).status,
                        held.status,
                        dual_task_rates(cell, m, s, in.dual_command, in.dual_options).status,
                        dual_task_rates(cell, m, sw, in.dual_command_wrist, in.dual_options_wrist).status,
                        dual_task_rates(cell, m, sw, in.dual_command_wrist, first).status};
  once("firmware input: slave_rates", [&] { g_sink = g_sink + slave_rates(cell, m, s, in.grasp).qddot(0); });
  once("firmware input: slave_rates_svd", [&] { g_sink = g_sink + slave_rates(cell, m, sw, in.grasp_wrist).qddot(0); });
  once("firmware input: slave_rates_hold_scaled_svd",
       [&] { g_sink = g_sink + slave_rates(cell, mf, sw, in.grasp_wrist, hold).qddot(0); });
  once("firmware input: dual_task_rates",
       [&] { g_sink = g_sink + dual_task_rates(cell, m, s, in.dual_command, in.dual_options).slave.qddot(0); });
  once("firmware input: dual_task_rates_svd", [&] {
    g_sink = g_sink + dual_task_rates(cell, m, sw, in.dual_command_wrist, in.dual_options_wrist).slave.qddot(0);
  });
  once("firmware input: dual_task_rates_relative_first_svd",
       [&] { g_sink = g_sink + dual_task_rates(cell, m, sw, in.dual_command_wrist, first).slave.qddot(0); });
  // The paths they are named for: ok, then damped or singular (the SVD) for the others.
  std::printf("firmware inputs: statuses %s %s %s %s %s %s\n", to_string(st[0]), to_string(st[1]), to_string(st[2]),
              to_string(st[3]), to_string(st[4]), to_string(st[5]));
  if (st[0] != Status::ok || st[3] != Status::ok || !(held.diagnostics.task_scale < 1.0f)) ++g_failures;
  for (int i : {1, 2, 4, 5})
    if (!damped_or_singular(st[i])) ++g_failures;
}

}  // namespace

int main(int argc, char** argv) {
  const int want = argc > 1 ? std::atoi(argv[1]) : 60;
  if (want < 1 || want > 100000) {
    std::fprintf(stderr, "bench_worst_case: candidates per class is '%s': valid 1..100000\n", argv[1]);
    return 2;
  }
  run<double>("double", want);
  run<float>("float", want);
  firmware_inputs();
  if (g_failures) std::printf("FAILED: %d classes found fewer than %d candidates\n", g_failures, want);
  return g_failures ? 1 : 0;
}
