// SPDX-License-Identifier: BSD-3-Clause
// Zero heap allocations on the real-time paths, fixed and run-time sizes: Eigen's run-time allocation guard is
// switched off around every call (an allocation aborts the test through eigen_assert). The solves come from the
// guarded instances (tests/CMakeLists.txt: EIGEN_RUNTIME_NO_MALLOC and -UNDEBUG), or are compiled here with the
// same flags when the suite is built without shared instances.
#ifndef EIGEN_RUNTIME_NO_MALLOC
#define EIGEN_RUNTIME_NO_MALLOC
#endif
#include <cstdio>

#include "robots.hpp"
#include "support.hpp"

namespace coopkin {
namespace test {
namespace {

/// Inputs of the symmetric solves for a pair at (qm, qs): an alignment C that makes the aligned relative rotation a
/// 0.5 rad turn there, and a command at the current absolute and relative poses with non-zero rates.
template <typename S>
struct DualInputs {
  Eigen::Matrix<S, 3, 3> C;
  DualTaskMotion<S> command;
};
template <typename S, int NM, int NS>
DualInputs<S> dual_inputs(const CooperativePair<S, NM, NS>& pair, const Eigen::Matrix<S, NM, 1>& qm,
                          const Eigen::Matrix<S, NS, 1>& qs) {
  const Pose<S> T2 = forward_kinematics(pair.master(), qm);
  const Pose<S> T1 = pair.slave_base() * forward_kinematics(pair.slave(), qs);
  const Eigen::Matrix<S, 3, 3> turn =
      Eigen::AngleAxis<S>(S(0.5), Vec3<S>(S(1), S(2), S(3)).normalized()).toRotationMatrix();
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
class NoMalloc : public ::testing::Test {};
TYPED_TEST_SUITE(NoMalloc, Scalars, ScalarName);

TYPED_TEST(NoMalloc, RealTimePaths) {
  using S = TypeParam;
  const auto pair = models::powercube_cell<S>();
  const auto skew = skew_6r<S>();
  const auto c7 = arm_7r<S>();
  Eigen::Matrix<S, 6, 1> qm, qs, qd, qdd;
  qm << S(0.1), S(0.3), S(-0.8), S(0.2), S(0.9), S(0.1);
  qs << S(-0.2), S(0.4), S(-0.9), S(0.3), S(0.7), S(0.2);
  qd.setConstant(S(0.1));
  qdd.setConstant(S(-0.2));
  Eigen::Matrix<S, 6, 1> qsing = qs;
  qsing(4) = S(0);  // wrist singular: takes the SVD path
  Eigen::Matrix<S, 7, 1> q7 = Eigen::Matrix<S, 7, 1>::Constant(S(0.3));
  Grasp<S> g;
  g.r = Vec3<S>(0, 0, S(0.05));
  g.theta_dot = S(0.5);
  const Pose<S> target = forward_kinematics(pair.slave(), qs);
  const Pose<S> target7 = forward_kinematics(c7, q7);
  const Eigen::Matrix<S, 7, 1> seed7 = q7 + Eigen::Matrix<S, 7, 1>::Constant(S(0.1));
  // The symmetric formulation (dual_task.hpp): the square 6+6 cell and a redundant 6+7 pair (UR5e + iiwa14), with
  // feedback, the joint-limit objective, and singular cases (the cell's wrist-singular slave, a UR5e master with
  // q5 = 0) that take the SVD path.
  const CooperativePair<S, 6, 7> pair67(robots::ur5e<S>(), robots::iiwa14<S>(), pose_xyz_rpy<S>(0.9, 0.1, 0, 0, 0, 3));
  Eigen::Matrix<S, 6, 1> qu;
  qu << S(0.2), S(-1.2), S(1.4), S(-0.9), S(1.1), S(0.3);
  Eigen::Matrix<S, 6, 1> qusing = qu;
  qusing(4) = S(0);  // UR5e wrist singular
  Eigen::Matrix<S, 7, 1> qi, qdi;
  qi << S(0.3), S(0.6), S(-0.2), S(-1.2), S(0.4), S(0.8), S(-0.3);
  qdi.setConstant(S(-0.1));
  const DualInputs<S> d66 = dual_inputs(pair, qm, qs), d67 = dual_inputs(pair67, qu, qi);
  DualTaskOptions<S> o66;
  o66.pose_gain = S(20);
  o66.accel_stiffness = S(100);
  o66.accel_damping = S(20);
  o66.alignment = d66.C;
  DualTaskOptions<S> o67 = o66, o67n = o66;
  o67.alignment = o67n.alignment = d67.C;
  o67n.null_space.objective = NullSpaceObjective::joint_limit_avoidance;
  o67n.null_space.gain = S(2);
  const ArmState<S, 6> dms(qm, qd), dss(qs, qd), dssing(qsing, qd), ums(qu, qd), umsing(qusing, qd);
  const ArmState<S, 7> iss(qi, qdi);
  // The paths: the regular cases solve ok, the singular ones do not (the SVD ran).
  EXPECT_EQ(dual_task_rates(pair, dms, dss, d66.command, o66).status, Status::ok);
  EXPECT_EQ(dual_task_rates(pair67, ums, iss, d67.command, o67).status, Status::ok);
  EXPECT_EQ(dual_task_rates(pair67, ums, iss, d67.command, o67n).status, Status::ok);
  for (const Status st :
       {dual_task_rates(pair, dms, dssing, d66.command, o66).status,
        dual_task_rates(pair67, umsing, iss, d67.command, o67).status,
        dual_task_time_scaling(pair67, ArmState(qusing), ArmState(qi), d67.command, S(0.7), o67).status}) {
    EXPECT_TRUE(st == Status::damped || st == Status::singular) << static_cast<int>(st);
  }
  DualTaskOptions<S> o67p = o67n;
  o67p.priority = DualTaskPriority::relative_first;
  EXPECT_EQ(dual_task_rates(pair67, ums, iss, d67.command, o67p).status, Status::ok);
  EXPECT_EQ(dual_task_rates(pair67, umsing, iss, d67.command, o67p).relative_status, Status::ok);
  // Limits held (hold_limits), the command fast enough to saturate joints and scale the task: both arms, 6+6 and 6+7.
  DualTaskOptions<S> o66h = o66, o67h = o67n;
  o66h.hold_limits = o67h.hold_limits = true;
  DualInputs<S> f66 = d66, f67 = d67;
  f66.command.absolute.twist *= S(40);
  f67.command.absolute.twist *= S(40);
  EXPECT_LT(dual_task_rates(pair, dms, dss, f66.command, o66h).diagnostics.task_scale, S(1));
  EXPECT_LT(dual_task_rates(pair67, ums, iss, f67.command, o67h).diagnostics.task_scale, S(1));
  S sink = 0;

  Eigen::internal::set_is_malloc_allowed(false);
  for (int rep = 0; rep < 3; ++rep) {
    sink += forward_kinematics(pair.master(), qm).translation().sum();
    sink += forward_kinematics(skew, qm).translation().sum();
    sink += jacobian(pair.master(), qm).sum();
    sink += pose_and_jacobian(skew, qm).jacobian.sum();
    sink += jacobian_dot_times_qdot(pair.master(), qm, qd).sum();
    sink += jacobian_dot_times_qdot(c7, q7, q7).sum();
    sink += tool_acceleration(pair.master(), qm, qd, qdd).sum();
    sink += slave_target(pair, ArmState(qm), g).translation().sum();
    sink += constraint_residual(pair, ArmState(qm), ArmState(qs), g).sum();
    sink += slave_velocity(pair, ArmState(qm, qd), ArmState(qs), g).qdot.sum();
    sink += slave_velocity(pair, ArmState(qm, qd), ArmState(qsing), g).qdot.sum();
    sink += slave_acceleration(pair, ArmState(qm, qd, qdd), ArmState(qs, qd), g).qddot.sum();
    sink += slave_acceleration(pair, ArmState(qm, qd, qdd), ArmState(qsing, qd), g).qddot.sum();
    {
      const ArmState<S, 6> ms(qm, qd, qdd), ss(qs, qd), ssing(qsing, qd);
      sink += slave_rates(pair, ms, ss, g).qddot.sum();
      sink += slave_rates(pair, ms, ssing, g).qddot.sum();
      sink += slave_acceleration(pair, ms, ss, g).qddot.sum();
      const auto ts = slave_time_scaling(pair, ms, ArmState(qs), g, S(0.7));
      sink += ts.qddot_nominal.sum() + ts.max_scale + ts.sdot_max;
      sink += slave_time_scaling(pair, ms, ArmState(qsing), g, S(0.7)).qdot_nominal.sum();  // singular: the SVD path
    }
    {  // the symmetric formulation
      sink += dual_task_jacobian(pair, ArmState(qm), ArmState(qs), coopkin::test::aligned_options(d66.C)).sum();
      sink += dual_task_jacobian(pair67, ArmState(qu), ArmState(qi), coopkin::test::aligned_options(d67.C)).sum();
      sink += dual_task_motion(pair67, ArmState<S, 6>(qu, qd, qdd), iss, coopkin::test::aligned_options(d67.C))
                  .absolute.acceleration.sum();
      sink += dual_task_rates(pair, dms, dss, d66.command, o66).master.qddot.sum();
      sink += dual_task_rates(pair, dms, dssing, d66.command, o66).slave.qddot.sum();  // singular: the SVD path
      sink += dual_task_rates(pair67, ums, iss, d67.command, o67).slave.qddot.sum();
      sink += dual_task_rates(pair67, ums, iss, d67.command, o67n).slave.qddot.sum();      // null-space objective
      sink += dual_task_rates(pair67, umsing, iss, d67.command, o67n).master.qdot.sum();   // singular: SVD
      sink += dual_task_rates(pair67, ums, iss, d67.command, o67p).slave.qddot.sum();      // relative first
      sink += dual_task_rates(pair67, umsing, iss, d67.command, o67p).master.qddot.sum();  // relative first, singular
      sink += dual_task_rates(pair, dms, dss, f66.command, o66h).master.qddot.sum();       // limits held, task scaled
      sink += dual_task_rates(pair67, ums, iss, f67.command, o67h).slave.qddot.sum();      // limits held, null space
      sink += dual_task_rates(pair67, ums, iss, d67.command, o67h).slave.qdot.sum();       // limits held, none active
      const auto ts = dual_task_time_scaling(pair67, ArmState(qu), ArmState(qi), d67.command, S(0.7), o67);
      sink += ts.slave.qddot_nominal.sum() + ts.max_scale + S(ts.feasible);  // sdot bounds: +-inf, no accel limits
      sink += dual_task_time_scaling(pair67, ArmState(qusing), ArmState(qi), d67.command, S(0.7), o67)
                  .master.qdot_nominal.sum();
      sink += dual_task_time_scaling(pair, ArmState(qm), ArmState(qsing), d66.command, S(0.7), o66)
                  .slave.qdot_nominal.sum();
    }
    sink += inverse_kinematics(pair.slave(), Eigen::Matrix<S, 6, 1>(qs + qd), target).q.sum();
    sink += inverse_kinematics(c7, seed7, target7).q.sum();
    sink += slave_position(pair, ArmState(qm), ArmState(qs), g).q.sum();
    {  // the restart path: a tolerance never met, so every restart runs (bounded by the total)
      IkOptions<S> o;
      o.position_tolerance = std::numeric_limits<S>::min();
      o.max_total_iterations = 60;
      sink += inverse_kinematics(c7, Eigen::Matrix<S, 7, 1>::Zero().eval(), target7, o).q.sum();
    }
  }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_TRUE(std::isfinite(double(sink)));
}

// Run-time sizes (Eigen::Dynamic, as load_urdf gives them): every per-tick call through its solver object, built
// with the heap allowed; then the heap is forbidden for the calls: the fast paths, the SVD path (forced by a
// damping threshold above every singular value), the null-space objective, IK with restarts.
TYPED_TEST(NoMalloc, RunTimeSizesThroughSolvers) {
  using S = TypeParam;
  constexpr int X = Eigen::Dynamic;
  auto dyn = [](const auto& c) {
    typename Chain<S, X>::Joints js(c.joints().begin(), c.joints().end());
    return Chain<S, X>(js, c.tool());
  };
  Pose<S> B = Pose<S>::Identity();
  B.translation() = Vec3<S>(S(0.9), S(0.1), S(0));
  const CooperativePair<S, X, X> pair(dyn(robots::ur5e<S>()), dyn(robots::panda<S>()), B);
  Eigen::Matrix<S, X, 1> qm(6), qs(7);
  qm << S(0.1), S(-1.2), S(1.3), S(-0.4), S(0.5), S(0.6);
  qs << S(0.2), S(0.5), S(-0.3), S(-1.2), S(0.4), S(1.7), S(0.1);
  const ArmState<S, X> ms(qm, Eigen::Matrix<S, X, 1>::Constant(6, S(0.1)),
                          Eigen::Matrix<S, X, 1>::Constant(6, S(-0.2)));
  const ArmState<S, X> ss(qs, Eigen::Matrix<S, X, 1>::Constant(7, S(0.05)));
  const Grasp<S> g = closing_grasp(pair, ArmState(qm), ArmState(qs));
  CooperationOptions<S> avoid, svd;
  avoid.null_space.objective = NullSpaceObjective::joint_limit_avoidance;
  avoid.null_space.gain = S(1);
  svd = avoid;
  svd.damping.damping_threshold = S(1e3);
  DualTaskOptions<S> dopt;
  dopt.alignment = g.rotation().transpose();
  DualTaskOptions<S> dsvd = dopt;
  dsvd.damping = svd.damping;
  const DualTaskMotion<S> cmd = dual_task_motion(pair, ms, ss, dopt);
  Vector6<S> e;
  e << S(0.004), S(-0.002), S(0.001), S(0.01), S(0.02), S(-0.01);
  RmrcOptions<S> rsvd;
  rsvd.damping = svd.damping;
  IkOptions<S> io;
  io.position_tolerance = std::numeric_limits<S>::min();  // never met: every restart runs
  io.max_restarts = 3;
  io.max_total_iterations = 60;
  const Pose<S> target = forward_kinematics(pair.slave(), qs);
  SlaveSolver<S, X, X> slave(pair);
  DualTaskSolver<S, X, X> dual(pair);
  DualTaskOptions<S> dfirst = dopt, dfirst_svd = dsvd;
  dfirst.priority = dfirst_svd.priority = DualTaskPriority::relative_first;
  RmrcSolver<S, X> rmrc(pair.slave());
  IkSolver<S, X> ik(pair.slave());
  CooperationOptions<S> hold = avoid;  // joints saturating: a master that breaks the slave's speed limits
  hold.hold_limits = true;
  const ArmState<S, X> fast(qm, Eigen::Matrix<S, X, 1>::Constant(6, S(2.5)), Eigen::Matrix<S, X, 1>::Constant(6, S(3)));
  S sink = 0;
  Eigen::internal::set_is_malloc_allowed(false);
  for (int rep = 0; rep < 3; ++rep) {
    sink += slave.rates(fast, ss, g, hold).qddot.sum() + slave.acceleration(fast, ss, g, hold).qddot.sum();
    sink += slave.rates(ms, ss, g, avoid).qddot.sum() + slave.rates(ms, ss, g, svd).qdot.sum();
    sink += slave.velocity(ms, ss, g, svd).qdot.sum() + slave.acceleration(ms, ss, g, avoid).qddot.sum();
    sink += dual.rates(ms, ss, cmd, dopt).slave.qdot.sum() + dual.rates(ms, ss, cmd, dsvd).master.qddot.sum();
    sink += dual.rates(ms, ss, cmd, dfirst).slave.qddot.sum() + dual.rates(ms, ss, cmd, dfirst_svd).master.qdot.sum();
    sink += rmrc.step(qs, e).q_next.sum() + rmrc.step(qs, e, rsvd).dq.sum();
    sink += ik.solve(qs, target).q.sum() + ik.solve(qs, target, io).q.sum();
  }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(slave.rates(ms, ss, g, svd).status, Status::damped);
  EXPECT_TRUE(std::isfinite(double(sink)));
}

// The positive control: the guard is compiled into the solves this binary calls. The free slave_rates on run-time
// sizes sizes its scratch inside the call (a precompiled instance when the suite links the guarded instances), and
// the guard stops it.
TYPED_TEST(NoMalloc, GuardStopsAnAllocationInsideASolve) {
  using S = TypeParam;
  constexpr int X = Eigen::Dynamic;
  const auto c = robots::ur5e<S>();
  typename Chain<S, X>::Joints js(c.joints().begin(), c.joints().end());
  const CooperativePair<S, X, X> pair(Chain<S, X>(js, c.tool()), Chain<S, X>(js, c.tool()),
                                      pose_xyz_rpy<S>(1, 0, 0, 0, 0, 3));
  Eigen::Matrix<S, X, 1> qm(6), qs(6);
  qm << S(0.1), S(-1.2), S(1.3), S(-0.4), S(0.5), S(0.6);
  qs << S(0.3), S(-1.1), S(1.2), S(-0.5), S(0.6), S(0.2);
  const ArmState<S, X> ms(qm, Eigen::Matrix<S, X, 1>::Constant(6, S(0.1)), Eigen::Matrix<S, X, 1>::Constant(6, S(0)));
  const ArmState<S, X> ss(qs, Eigen::Matrix<S, X, 1>::Zero(6));
  const Grasp<S> g = closing_grasp(pair, ArmState(qm), ArmState(qs));
  EXPECT_EQ(slave_rates(pair, ms, ss, g).status, Status::ok);  // allowed: it answers
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        const auto r = slave_rates(pair, ms, ss, g);
        Eigen::internal::set_is_malloc_allowed(true);
        std::printf("%d\n", static_cast<int>(r.status));
      },
      "heap allocation is forbidden");
}

}  // namespace
}  // namespace test
}  // namespace coopkin
