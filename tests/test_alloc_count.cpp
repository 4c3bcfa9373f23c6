// SPDX-License-Identifier: BSD-3-Clause
// Zero heap allocations, counted: this binary replaces the global operator new/delete and interposes malloc,
// calloc, realloc and free (forwarding to glibc's __libc_* entry points), then calls every real-time function in
// loops for both scalars and both the fast and the singular (SVD) paths. In addition to EIGEN_RUNTIME_NO_MALLOC
// (test_no_malloc), this also catches allocations outside Eigen (std containers, exceptions, iostreams).
#include <atomic>
#include <limits>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <string>
#include <vector>

#include "coopkin/coopkin.hpp"
#include "coopkin/replay.hpp"
#include "robots.hpp"

#include "alloc_counter.hpp"

namespace {
int failures = 0, passes = 0;

template <typename S, typename F>
void expect_no_alloc(const char* what, F&& f) {
  g_allocs = 0;
  g_counting = true;
  for (int rep = 0; rep < 100; ++rep) f();
  g_counting = false;
  const long n = g_allocs.load();
  if (n != 0) {
    ++failures;
    std::printf("FAILED %s<%s>: %ld allocations in 100 calls\n", what, sizeof(S) == 8 ? "double" : "float", n);
  } else {
    ++passes;
  }
}

/// Inputs of the symmetric solves for a pair at (qm, qs): an alignment C that makes the aligned relative rotation a
/// 0.5 rad turn there, and a command at the current absolute and relative poses with non-zero rates.
template <typename S>
struct DualInputs {
  Eigen::Matrix<S, 3, 3> C;
  coopkin::DualTaskMotion<S> command;
};
template <typename S, int NM, int NS>
DualInputs<S> dual_inputs(const coopkin::CooperativePair<S, NM, NS>& pair, const Eigen::Matrix<S, NM, 1>& qm,
                          const Eigen::Matrix<S, NS, 1>& qs) {
  using namespace coopkin;
  using V3 = Eigen::Matrix<S, 3, 1>;
  const Pose<S> T2 = forward_kinematics(pair.master(), qm);
  const Pose<S> T1 = pair.slave_base() * forward_kinematics(pair.slave(), qs);
  const Eigen::Matrix<S, 3, 3> turn = Eigen::AngleAxis<S>(S(0.5), V3(S(1), S(2), S(3)).normalized()).toRotationMatrix();
  DualInputs<S> in;
  in.C = Eigen::Quaternion<S>(Eigen::Matrix<S, 3, 3>(T1.linear().transpose() * T2.linear() * turn))
             .normalized()
             .toRotationMatrix();
  in.command =
      dual_task_motion(pair, ArmState<S, NM>(qm, Eigen::Matrix<S, NM, 1>::Zero()),
                       ArmState<S, NS>(qs, Eigen::Matrix<S, NS, 1>::Zero()), coopkin::test::aligned_options(in.C));
  in.command.absolute.twist << S(0.05), S(-0.02), S(0.01), S(0.1), S(0), S(-0.1);
  in.command.relative.twist << S(0.01), S(0), S(-0.01), S(0), S(0.05), S(0);
  in.command.absolute.acceleration << S(0.1), S(0), S(0), S(0), S(-0.2), S(0.1);
  in.command.relative.acceleration << S(0), S(0.02), S(0), S(0.1), S(0), S(0);
  return in;
}

template <typename S>
void run() {
  using namespace coopkin;
  using Q = Eigen::Matrix<S, 6, 1>;
  const auto cell = models::powercube_cell<S>();
  Q qm, qs, qd, qdd;
  qm << S(-0.613556), S(1.82229), S(-1.12872), S(0.833694), S(-0.890901), S(-0.605725);
  qs << S(0.329947), S(1.29054), S(-0.588701), S(-0.487702), S(-0.763439), S(0.365961);
  qd.setConstant(S(0.1));
  qdd.setConstant(S(-0.2));
  Q qsing = qs;
  qsing(4) = S(0);
  Grasp<S> g;
  g.r = Eigen::Matrix<S, 3, 1>(0, 0, S(0.05));
  g.theta_dot = S(3.14);
  CooperationOptions<S> co;
  co.pose_gain = S(20);
  co.accel_stiffness = S(100);
  co.accel_damping = S(20);
  const Pose<S> T = forward_kinematics(cell.slave(), qs);
  Eigen::Matrix<S, 6, 1> e;
  e << S(0.004), S(-0.002), S(0.001), S(0.01), S(0.02), S(-0.01);
  const ScrewCoupling<S> screw(S(0.002));
  const ScrewFeedProfile<S> feed(screw, g, S(0.01), S(0.001), S(0.5));
  Eigen::Matrix<S, 3, 4> body, meas;
  body << S(0.033), S(-0.02), S(0.01), S(0.0), S(-0.034), S(0.03), S(0.02), S(-0.03), S(-0.004), S(0.01), S(0.04),
      S(0.02);
  for (int i = 0; i < 4; ++i) meas.col(i) = T * Eigen::Matrix<S, 3, 1>(body.col(i));
  S sink = 0;
  expect_no_alloc<S>("forward_kinematics", [&] { sink += forward_kinematics(cell.master(), qm).translation().sum(); });
  expect_no_alloc<S>("jacobian", [&] { sink += jacobian(cell.master(), qm).sum(); });
  expect_no_alloc<S>("pose_and_jacobian", [&] { sink += pose_and_jacobian(cell.master(), qm).jacobian.sum(); });
  expect_no_alloc<S>("jacobian_dot_times_qdot", [&] { sink += jacobian_dot_times_qdot(cell.master(), qm, qd).sum(); });
  expect_no_alloc<S>("slave_target", [&] { sink += slave_target(cell, ArmState(qm), g).translation().sum(); });
  expect_no_alloc<S>("constraint_residual",
                     [&] { sink += constraint_residual(cell, ArmState(qm), ArmState(qs), g).sum(); });
  expect_no_alloc<S>("slave_velocity",
                     [&] { sink += slave_velocity(cell, ArmState(qm, qd), ArmState(qs), g, co).qdot.sum(); });
  expect_no_alloc<S>("slave_velocity (singular)",
                     [&] { sink += slave_velocity(cell, ArmState(qm, qd), ArmState(qsing), g, co).qdot.sum(); });
  expect_no_alloc<S>("slave_acceleration", [&] {
    sink += slave_acceleration(cell, ArmState(qm, qd, qdd), ArmState(qs, qd), g, co).qddot.sum();
  });
  expect_no_alloc<S>("slave_acceleration (singular)", [&] {
    sink += slave_acceleration(cell, ArmState(qm, qd, qdd), ArmState(qsing, qd), g, co).qddot.sum();
  });
  const ArmState<S, 6> ms(qm, qd, qdd), ss(qs, qd), ssing(qsing, qd);
  expect_no_alloc<S>("slave_rates", [&] { sink += slave_rates(cell, ms, ss, g, co).qddot.sum(); });
  expect_no_alloc<S>("slave_rates (singular)", [&] { sink += slave_rates(cell, ms, ssing, g, co).qddot.sum(); });
  {
    CooperationOptions<S> hold = co;
    hold.hold_limits = true;
    const ArmState<S, 6> fast(qm, Q::Constant(S(4)), Q::Constant(S(2)));
    expect_no_alloc<S>("slave_rates, hold_limits (task scaled)",
                       [&] { sink += slave_rates(cell, fast, ss, g, hold).qdot.sum(); });
  }
  expect_no_alloc<S>("slave_time_scaling",
                     [&] { sink += slave_time_scaling(cell, ms, ArmState(qs), g, S(0.7), co).max_scale; });
  expect_no_alloc<S>("slave_time_scaling (singular)",
                     [&] { sink += slave_time_scaling(cell, ms, ArmState(qsing), g, S(0.7), co).qdot_nominal.sum(); });
  expect_no_alloc<S>("powercube_ik_nearest (far reference)",
                     [&] { sink += models::powercube_ik_nearest(cell.slave(), T, Q(qs + Q::Constant(S(2)))).q.sum(); });
  expect_no_alloc<S>("inverse_kinematics", [&] { sink += inverse_kinematics(cell.slave(), Q(qs + qd), T).q.sum(); });
  expect_no_alloc<S>("slave_position", [&] { sink += slave_position(cell, ArmState(qm), ArmState(qs), g).q.sum(); });
  IkOptions<S> never;  // a tolerance never met: every restart runs, bounded by the total
  never.position_tolerance = std::numeric_limits<S>::min();
  never.max_total_iterations = 60;
  expect_no_alloc<S>("inverse_kinematics (restarts)",
                     [&] { sink += inverse_kinematics(cell.slave(), Q::Zero().eval(), T, never).q.sum(); });
  expect_no_alloc<S>("powercube_ik_nearest",
                     [&] { sink += models::powercube_ik_nearest(cell.slave(), T, qs).q.sum(); });
  expect_no_alloc<S>("powercube_ik_all", [&] { sink += S(models::powercube_ik_all(cell.slave(), T, qs).count); });
  expect_no_alloc<S>("rmrc_step", [&] { sink += rmrc_step(cell.master(), qm, e).dq.sum(); });
  expect_no_alloc<S>("rmrc_loop", [&] {
    sink += S(rmrc_loop(cell.master(), qm, [&](const Q& q) {
                return pose_error(forward_kinematics(cell.master(), q), T);
              }).count);
  });
  expect_no_alloc<S>("screw feed profile", [&] { sink += feed.grasp(S(3)).theta; });
  expect_no_alloc<S>("axis_misalignment", [&] { sink += axis_misalignment(T, T).offset; });
  expect_no_alloc<S>("body_pose_from_markers", [&] { sink += body_pose_from_markers(body, meas).rms_error; });
  // The symmetric formulation (dual_task.hpp): the square 6+6 cell and a redundant 6+7 pair (UR5e + iiwa14), with
  // feedback, the joint-limit objective, and singular cases (the cell's wrist-singular slave, a UR5e master with
  // q5 = 0) that take the SVD path (checked: they do not solve ok).
  const CooperativePair<S, 6, 7> pair67(
      test::robots::ur5e<S>(), test::robots::iiwa14<S>(),
      make_pose<S>(Eigen::Matrix<S, 3, 1>(S(0.9), S(0.1), S(0)), Eigen::Matrix<S, 3, 1>(S(0), S(0), S(3))));
  Q qu;
  qu << S(0.2), S(-1.2), S(1.4), S(-0.9), S(1.1), S(0.3);
  Q qusing = qu;
  qusing(4) = S(0);  // UR5e wrist singular
  Eigen::Matrix<S, 7, 1> qi, qdi;
  qi << S(0.3), S(0.6), S(-0.2), S(-1.2), S(0.4), S(0.8), S(-0.3);
  qdi.setConstant(S(-0.1));
  const DualInputs<S> d66 = dual_inputs(cell, qm, qs), d67 = dual_inputs(pair67, qu, qi);
  DualTaskOptions<S> o66;
  o66.pose_gain = S(20);
  o66.accel_stiffness = S(100);
  o66.accel_damping = S(20);
  o66.alignment = d66.C;
  DualTaskOptions<S> o67 = o66, o67n = o66;
  o67.alignment = o67n.alignment = d67.C;
  o67n.null_space.objective = NullSpaceObjective::joint_limit_avoidance;
  o67n.null_space.gain = S(2);
  const ArmState<S, 6> ums(qu, qd), umsing(qusing, qd), umacc(qu, qd, qdd);
  const ArmState<S, 7> iss(qi, qdi);
  auto expect_status = [&](const char* what, Status st, bool singular) {
    const bool good = singular ? (st == Status::damped || st == Status::singular) : st == Status::ok;
    if (!good) {
      ++failures;
      std::printf("FAILED %s<%s>: status %d, wanted %s\n", what, sizeof(S) == 8 ? "double" : "float",
                  static_cast<int>(st), singular ? "damped or singular" : "ok");
    }
  };
  expect_status("dual_task_rates", dual_task_rates(cell, ms, ss, d66.command, o66).status, false);
  expect_status("dual_task_rates (singular)", dual_task_rates(cell, ms, ssing, d66.command, o66).status, true);
  expect_status("dual_task_rates 6+7", dual_task_rates(pair67, ums, iss, d67.command, o67).status, false);
  expect_status("dual_task_rates 6+7 (limit avoidance)", dual_task_rates(pair67, ums, iss, d67.command, o67n).status,
                false);
  expect_status("dual_task_rates 6+7 (singular)", dual_task_rates(pair67, umsing, iss, d67.command, o67n).status, true);
  DualTaskOptions<S> o67p = o67n;
  o67p.priority = DualTaskPriority::relative_first;
  expect_status("dual_task_rates 6+7 relative first", dual_task_rates(pair67, ums, iss, d67.command, o67p).status,
                false);
  expect_status("dual_task_rates 6+7 relative first (singular)",
                dual_task_rates(pair67, umsing, iss, d67.command, o67p).status, true);
  expect_status("dual_task_time_scaling 6+7 (singular)",
                dual_task_time_scaling(pair67, ArmState(qusing), ArmState(qi), d67.command, S(0.7), o67).status, true);
  expect_no_alloc<S>("dual_task_jacobian", [&] {
    sink += dual_task_jacobian(cell, ArmState(qm), ArmState(qs), coopkin::test::aligned_options(d66.C)).sum();
  });
  expect_no_alloc<S>("dual_task_jacobian 6+7", [&] {
    sink += dual_task_jacobian(pair67, ArmState(qu), ArmState(qi), coopkin::test::aligned_options(d67.C)).sum();
  });
  expect_no_alloc<S>("dual_task_motion 6+7", [&] {
    sink += dual_task_motion(pair67, umacc, iss, coopkin::test::aligned_options(d67.C)).absolute.acceleration.sum();
  });
  expect_no_alloc<S>("dual_task_rates",
                     [&] { sink += dual_task_rates(cell, ms, ss, d66.command, o66).master.qddot.sum(); });
  expect_no_alloc<S>("dual_task_rates (singular)",
                     [&] { sink += dual_task_rates(cell, ms, ssing, d66.command, o66).slave.qddot.sum(); });
  expect_no_alloc<S>("dual_task_rates 6+7",
                     [&] { sink += dual_task_rates(pair67, ums, iss, d67.command, o67).slave.qddot.sum(); });
  expect_no_alloc<S>("dual_task_rates 6+7 (limit avoidance)",
                     [&] { sink += dual_task_rates(pair67, ums, iss, d67.command, o67n).slave.qddot.sum(); });
  expect_no_alloc<S>("dual_task_rates 6+7 (singular)",
                     [&] { sink += dual_task_rates(pair67, umsing, iss, d67.command, o67n).master.qdot.sum(); });
  expect_no_alloc<S>("dual_task_rates 6+7 relative first",
                     [&] { sink += dual_task_rates(pair67, ums, iss, d67.command, o67p).slave.qddot.sum(); });
  expect_no_alloc<S>("dual_task_rates 6+7 relative first (singular)",
                     [&] { sink += dual_task_rates(pair67, umsing, iss, d67.command, o67p).master.qddot.sum(); });
  expect_no_alloc<S>("dual_task_time_scaling", [&] {
    const auto ts = dual_task_time_scaling(cell, ArmState(qm), ArmState(qs), d66.command, S(0.7), o66);
    sink += ts.max_scale + S(ts.feasible) + ts.master.qddot_nominal.sum();
  });
  expect_no_alloc<S>("dual_task_time_scaling 6+7", [&] {
    const auto ts = dual_task_time_scaling(pair67, ArmState(qu), ArmState(qi), d67.command, S(0.7), o67);
    sink += ts.max_scale + S(ts.feasible) + ts.slave.qddot_nominal.sum();  // sdot bounds: +-inf (no accel limits)
  });
  expect_no_alloc<S>("dual_task_time_scaling 6+7 (singular)", [&] {
    sink += dual_task_time_scaling(pair67, ArmState(qusing), ArmState(qi), d67.command, S(0.7), o67)
                .master.qdot_nominal.sum();
  });
  if (!(sink == sink)) std::printf("(sink NaN)\n");
}
template <typename S, int N>
coopkin::Chain<S, Eigen::Dynamic> dynamic_copy(const coopkin::Chain<S, N>& c) {
  typename coopkin::Chain<S, Eigen::Dynamic>::Joints js(c.joints().begin(), c.joints().end());
  return coopkin::Chain<S, Eigen::Dynamic>(js, c.tool());
}

/// Run-time sizes (Eigen::Dynamic chains, as load_urdf gives them): every per-tick call through its solver object,
/// after construction, on the fast paths and the SVD path (forced by a damping threshold above every singular
/// value), with a redundant slave's null-space objective, IK restarts, and a 40-joint slave.
template <typename S>
void run_dynamic() {
  using namespace coopkin;
  constexpr int X = Eigen::Dynamic;
  const char* scalar = sizeof(S) == 8 ? "double" : "float";
  Pose<S> B = Pose<S>::Identity();
  B.translation() = Eigen::Matrix<S, 3, 1>(S(0.9), S(0.1), S(0));
  const CooperativePair<S, X, X> pair(dynamic_copy(test::robots::ur5e<S>()), dynamic_copy(test::robots::iiwa14<S>()),
                                      B);
  Eigen::Matrix<S, X, 1> qm(6), qs(7);
  qm << S(0.1), S(-1.2), S(1.3), S(-0.4), S(0.5), S(0.6);
  qs << S(0.2), S(0.5), S(-0.3), S(-1.2), S(0.4), S(0.7), S(0.1);
  const ArmState<S, X> ms(qm, Eigen::Matrix<S, X, 1>::Constant(6, S(0.1)),
                          Eigen::Matrix<S, X, 1>::Constant(6, S(-0.2)));
  const ArmState<S, X> ss(qs, Eigen::Matrix<S, X, 1>::Constant(7, S(0.05)));
  const Grasp<S> g = closing_grasp(pair, ArmState(qm), ArmState(qs));
  CooperationOptions<S> fast, avoid, svd;
  fast.pose_gain = S(20);
  avoid = fast;
  avoid.null_space.objective = NullSpaceObjective::joint_limit_avoidance;
  avoid.null_space.gain = S(1);
  svd = avoid;
  svd.damping.damping_threshold = S(1e3);  // above every singular value: the SVD path, damped
  SlaveSolver<S, X, X> slave(pair);
  S sink = 0;
  int calls = 0;
  auto count = [&](const char* what, auto&& f) {
    std::string name = std::string(what) + " (Dynamic)";
    expect_no_alloc<S>(name.c_str(), f);
    ++calls;
  };
  count("SlaveSolver::rates", [&] { sink += slave.rates(ms, ss, g, fast).qddot.sum(); });
  count("SlaveSolver::rates, limit avoidance", [&] { sink += slave.rates(ms, ss, g, avoid).qddot.sum(); });
  count("SlaveSolver::rates, SVD path", [&] { sink += slave.rates(ms, ss, g, svd).qdot.sum(); });
  count("SlaveSolver::velocity", [&] { sink += slave.velocity(ms, ss, g, avoid).qdot.sum(); });
  count("SlaveSolver::acceleration", [&] { sink += slave.acceleration(ms, ss, g, svd).qddot.sum(); });
  // Holding the limits with joints saturating (a master fast enough to break the slave's speed limits).
  CooperationOptions<S> hold = avoid;
  hold.hold_limits = true;
  const ArmState<S, X> fast_m(qm, Eigen::Matrix<S, X, 1>::Constant(6, S(2.5)),
                              Eigen::Matrix<S, X, 1>::Constant(6, S(3)));
  count("SlaveSolver::rates, hold_limits", [&] { sink += slave.rates(fast_m, ss, g, hold).qddot.sum(); });
  count("SlaveSolver::acceleration, hold_limits", [&] { sink += slave.acceleration(fast_m, ss, g, hold).qddot.sum(); });
  if (!slave.rates(fast_m, ss, g, avoid).limits.any()) {
    ++failures;
    std::printf("FAILED the hold_limits case breaks no limit unconstrained <%s>\n", scalar);
  }
  if (slave.rates(ms, ss, g, svd).status != Status::damped && slave.rates(ms, ss, g, svd).status != Status::singular) {
    ++failures;
    std::printf("FAILED SVD path not taken <%s>\n", scalar);
  }
  DualTaskSolver<S, X, X> dual(pair);
  DualTaskOptions<S> dopt;
  dopt.alignment = g.rotation().transpose();
  dopt.null_space = avoid.null_space;
  const DualTaskMotion<S> cmd = dual_task_motion(pair, ms, ss, dopt);
  count("DualTaskSolver::rates", [&] { sink += dual.rates(ms, ss, cmd, dopt).slave.qddot.sum(); });
  // Limits held with joints saturating and the task scaled (a fast absolute twist).
  DualTaskOptions<S> dhold = dopt;
  dhold.hold_limits = true;
  DualTaskMotion<S> fast_cmd = cmd;
  fast_cmd.absolute.twist << S(0.5), S(-0.3), S(0.4), S(0.6), S(0.2), S(-0.5);
  count("DualTaskSolver::rates, hold_limits", [&] { sink += dual.rates(ms, ss, fast_cmd, dhold).slave.qddot.sum(); });
  if (!(dual.rates(ms, ss, fast_cmd, dhold).diagnostics.task_scale < S(1)) ||
      !dual.rates(ms, ss, fast_cmd, dopt).slave.limits.any()) {
    ++failures;
    std::printf("FAILED the symmetric hold_limits case does not saturate <%s>\n", scalar);
  }
  DualTaskOptions<S> dsvd = dopt;
  dsvd.damping = svd.damping;
  count("DualTaskSolver::rates, SVD path", [&] { sink += dual.rates(ms, ss, cmd, dsvd).master.qdot.sum(); });
  DualTaskOptions<S> dfirst = dopt, dfirst_svd = dsvd;
  dfirst.priority = dfirst_svd.priority = DualTaskPriority::relative_first;
  count("DualTaskSolver::rates, relative first", [&] { sink += dual.rates(ms, ss, cmd, dfirst).slave.qddot.sum(); });
  count("DualTaskSolver::rates, relative first, SVD path",
        [&] { sink += dual.rates(ms, ss, cmd, dfirst_svd).master.qddot.sum(); });
  RmrcSolver<S, X> rmrc(pair.slave());
  Vector6<S> e;
  e << S(0.004), S(-0.002), S(0.001), S(0.01), S(0.02), S(-0.01);
  RmrcOptions<S> ro;
  count("RmrcSolver::step", [&] { sink += rmrc.step(qs, e, ro).q_next.sum(); });
  ro.damping = svd.damping;
  count("RmrcSolver::step, SVD path", [&] { sink += rmrc.step(qs, e, ro).q_next.sum(); });
  IkSolver<S, X> ik(pair.slave());
  const Pose<S> target = forward_kinematics(pair.slave(), Eigen::Matrix<S, X, 1>(qs.array() + S(0.2)));
  Pose<S> far = target;
  far.translation() *= S(1.3);  // near the reach, not provably beyond it: restarts run
  IkOptions<S> io;
  io.max_restarts = 4;
  io.max_total_iterations = 200;
  count("IkSolver::solve", [&] { sink += ik.solve(qs, target, io).q.sum(); });
  count("IkSolver::solve with restarts",
        [&] { sink += ik.solve(qs, far, io).q.sum() + S(ik.solve(qs, far, io).diagnostics.restarts); });
  // 40 joints: wider than any real arm, the SVD path included.
  typename Chain<S, X>::Joints js;
  for (int i = 0; i < 40; ++i) {
    Pose<S> o = Pose<S>::Identity();
    o.translation() = Eigen::Matrix<S, 3, 1>(S(0.02), S(0), S(0.01));
    o.linear() = Eigen::AngleAxis<S>(S(0.3) * S(i), Eigen::Matrix<S, 3, 1>(S(1), S(0.5), S(0.2)).normalized())
                     .toRotationMatrix();
    js.push_back(Joint<S>::revolute(o, Eigen::Matrix<S, 3, 1>::UnitZ()));
  }
  const CooperativePair<S, X, X> long_pair(pair.master(), Chain<S, X>(js), B);
  const Eigen::Matrix<S, X, 1> q40 = Eigen::Matrix<S, X, 1>::Constant(40, S(0.1));
  const ArmState<S, X> s40(q40, Eigen::Matrix<S, X, 1>::Zero(40));
  const Grasp<S> g40 = closing_grasp(long_pair, ArmState(qm), ArmState(q40));
  SlaveSolver<S, X, X> long_slave(long_pair);
  count("SlaveSolver::rates, 40 joints", [&] { sink += long_slave.rates(ms, s40, g40, avoid).qdot.sum(); });
  count("SlaveSolver::rates, 40 joints, SVD path", [&] { sink += long_slave.rates(ms, s40, g40, svd).qdot.sum(); });
  count("SlaveSolver::rates, 40 joints, hold_limits",
        [&] { sink += long_slave.rates(fast_m, s40, g40, hold).qdot.sum(); });
  // The symmetric solve on 6 + 40 joints (run-time scratch: no fixed-size dispatch), weighted and relative first.
  DualTaskSolver<S, X, X> long_dual(long_pair);
  DualTaskOptions<S> dlong = dopt;
  dlong.alignment = g40.rotation().transpose();
  const DualTaskMotion<S> cmd40 = dual_task_motion(long_pair, ms, s40, dlong);
  count("DualTaskSolver::rates, 6 + 40 joints",
        [&] { sink += long_dual.rates(ms, s40, cmd40, dlong).slave.qdot.sum(); });
  dlong.priority = DualTaskPriority::relative_first;
  count("DualTaskSolver::rates, 6 + 40 joints, relative first",
        [&] { sink += long_dual.rates(ms, s40, cmd40, dlong).slave.qddot.sum(); });
  dlong.damping = svd.damping;
  count("DualTaskSolver::rates, 6 + 40 joints, relative first, SVD path",
        [&] { sink += long_dual.rates(ms, s40, cmd40, dlong).master.qdot.sum(); });
  if (!(sink == sink)) std::printf("(sink NaN)\n");
  std::printf("run-time sizes <%s>: %d solver calls counted\n", scalar, calls);
}

}  // namespace

int main() {
  // The counter itself works: a std::vector and a dynamic-size Eigen vector allocate.
  g_allocs = 0;
  g_counting = true;
  {
    std::vector<int> v(10);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(50);
    if (v.size() + std::size_t(x.size()) == 0) std::printf("?");
  }
  g_counting = false;
  if (g_allocs.load() < 2) {
    std::printf("FAILED: the allocation counter missed allocations (%ld)\n", g_allocs.load());
    ++failures;
  } else {
    ++passes;
  }
  run<double>();
  run_dynamic<double>();
  run_dynamic<float>();
  run<float>();
  {  // the recorder's frames are allocated at construction: record() allocates nothing, also when it refuses
    const auto pair = coopkin::models::powercube_cell<double>();
    coopkin::replay::Recorder rec(pair, 150);
    const Eigen::VectorXd q = Eigen::VectorXd::Constant(6, 0.1), qd = Eigen::VectorXd::Zero(6);
    coopkin::replay::Extras x;
    x.has_grasp = true;
    x.stage = 1;
    expect_no_alloc<double>("replay::Recorder::record", [&] { rec.record(0.0, q, qd, q, qd, x); });
    expect_no_alloc<double>("replay::Recorder::record, full", [&] { rec.record(0.0, q, qd, q, qd, x); });
    if (rec.size() != 150 || rec.dropped() != 50) {
      ++failures;
      std::printf("FAILED replay::Recorder: %zu frames, %zu dropped\n", rec.size(), rec.dropped());
    }
  }
  std::printf("alloc_count: %d passed, %d failed\n", passes, failures);
  return failures == 0 ? 0 : 1;
}
