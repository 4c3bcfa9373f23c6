// SPDX-License-Identifier: BSD-3-Clause
// Solver objects (solvers.hpp): on run-time-sized chains (Eigen::Dynamic, as load_urdf returns them) they answer
// bit for bit what the free functions answer, and what the fixed-size calls answer on the same robots; a call
// resets everything it reports (nothing of the previous call shows through); states of the wrong size, NaN and the
// SVD path get their statuses; sizes 6, 7, 8, 40. Allocation counts: test_alloc_count and test_no_malloc.
#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <random>

#include "robots.hpp"
#include "support.hpp"

namespace coopkin {
namespace test {
namespace {

template <typename S, int N>
Chain<S, Eigen::Dynamic> dynamic_copy(const Chain<S, N>& c) {
  typename Chain<S, Eigen::Dynamic>::Joints js(c.joints().begin(), c.joints().end());
  return Chain<S, Eigen::Dynamic>(js, c.tool());
}

template <typename S>
class Solvers : public ::testing::Test {};
TYPED_TEST_SUITE(Solvers, Scalars, ScalarName);

/// A UR5e master and an iiwa14 slave, fixed-size and run-time-sized, at a closed configuration.
template <typename S>
struct Cell {
  using PairF = CooperativePair<S, 6, 7>;
  using PairD = CooperativePair<S, Eigen::Dynamic, Eigen::Dynamic>;
  PairF fixed;
  PairD dyn;
  Eigen::Matrix<S, 6, 1> qm;
  Eigen::Matrix<S, 7, 1> qs;
  Grasp<S> grasp;
  Cell() {
    Pose<S> B = Pose<S>::Identity();
    B.translation() = Vec3<S>(S(0.9), S(0.1), S(0));
    B.linear() = Eigen::AngleAxis<S>(S(3.0), Vec3<S>::UnitZ()).toRotationMatrix();
    fixed = PairF(robots::ur5e<S>(), robots::iiwa14<S>(), B);
    dyn = PairD(dynamic_copy(robots::ur5e<S>()), dynamic_copy(robots::iiwa14<S>()), B);
    qm << S(0.1), S(-1.2), S(1.3), S(-0.4), S(0.5), S(0.6);
    qs << S(0.2), S(0.5), S(-0.3), S(-1.2), S(0.4), S(0.7), S(0.1);
    grasp = closing_grasp(fixed, ArmState(qm), ArmState(qs));
    grasp.theta_dot = S(0.3);
    grasp.r_dot = Vec3<S>(S(0.01), S(0), S(-0.02));
  }
};

/// Relative agreement to `tol` (the SVD path: Eigen's JacobiSVD on bounded and on fixed storage rounds differently).
template <typename A, typename B>
bool close(const A& a, const B& b, double tol) {
  if (a.size() != b.size()) return false;
  const double scale = std::max(1.0, double(b.cwiseAbs().maxCoeff()));
  return double((a - b).cwiseAbs().maxCoeff()) <= tol * scale;
}

template <typename A, typename B>
bool same(const A& a, const B& b) {
  if (a.size() != b.size()) return false;
  for (Eigen::Index i = 0; i < a.size(); ++i)
    if (!(a(i) == b(i))) return false;
  return true;
}

TYPED_TEST(Solvers, SlaveSolverIsTheFreeFunctionAndTheFixedSizeCall) {
  using S = TypeParam;
  const Cell<S> c;
  SlaveSolver<S, Eigen::Dynamic, Eigen::Dynamic> solver(c.dyn);
  ASSERT_TRUE(solver.pair().valid());
  CooperationOptions<S> o;
  o.pose_gain = S(5);
  o.accel_stiffness = S(20);
  o.accel_damping = S(5);
  for (const NullSpaceObjective obj : {NullSpaceObjective::none, NullSpaceObjective::joint_limit_avoidance}) {
    o.null_space.objective = obj;
    o.null_space.gain = S(1);
    for (int k = 0; k < 20; ++k) {
      Eigen::Matrix<S, 6, 1> qm = c.qm, qdm = Eigen::Matrix<S, 6, 1>::Constant(S(0.05) * S(k)), qddm = -qdm;
      Eigen::Matrix<S, 7, 1> qs = c.qs + Eigen::Matrix<S, 7, 1>::Constant(S(1e-4) * S(k));
      if (k == 19) qs(3) = S(0);  // the iiwa stretched out (elbow straight): near singular, the SVD path
      const Eigen::Matrix<S, 7, 1> qds = Eigen::Matrix<S, 7, 1>::Constant(S(0.02));
      const ArmState<S, 6> mf(qm, qdm, qddm);
      const ArmState<S, 7> sf(qs, qds);
      const ArmState<S, Eigen::Dynamic> md(qm, qdm, qddm), sd(qs, qds);
      const auto& r = solver.rates(md, sd, c.grasp, o);
      const auto free_d = slave_rates(c.dyn, md, sd, c.grasp, o);
      const auto free_f = slave_rates(c.fixed, mf, sf, c.grasp, o);
      EXPECT_EQ(r.status, free_d.status);
      EXPECT_EQ(r.status, free_f.status) << k;
      // The solver runs the fixed-size code for arms of 6 and 7 joints (its fixed-size twin): the fixed-size
      // call's answer, bit for bit, on every path.
      EXPECT_TRUE(same(r.qdot, free_f.qdot) && same(r.qddot, free_f.qddot)) << "k " << k << ": solver and fixed differ";
      EXPECT_EQ(r.diagnostics.min_singular_value, free_f.diagnostics.min_singular_value);
      EXPECT_EQ(r.diagnostics.acceleration_residual_norm, free_f.diagnostics.acceleration_residual_norm);
      // Against the run-time-size free function: bit for bit on the fast paths (double, away from the
      // singularity); the SVD path (and float's redundant slaves, which mostly take it) to rounding.
      const bool svd_path = k == 19 || std::is_same<S, float>::value;
      const double tol = std::is_same<S, float>::value ? 2e-4 : 1e-11;
      if (!svd_path) {
        EXPECT_TRUE(same(r.qdot, free_d.qdot) && same(r.qddot, free_d.qddot))
            << "k " << k << ": fixed and Dynamic differ";
        EXPECT_EQ(r.diagnostics.min_singular_value, free_d.diagnostics.min_singular_value);
      } else {
        EXPECT_TRUE(close(r.qdot, free_d.qdot, tol) && close(r.qddot, free_d.qddot, tol)) << "k " << k;
      }
      EXPECT_EQ(r.closed, free_f.closed);
      EXPECT_EQ(r.diagnostics.closure_position, free_f.diagnostics.closure_position);
      const auto& v = solver.velocity(md, sd, c.grasp, o);
      const auto vf = slave_velocity(c.fixed, mf, ArmState(qs), c.grasp, o);
      EXPECT_EQ(v.status, vf.status);
      EXPECT_TRUE(same(v.qdot, vf.qdot)) << k;
      const auto& a = solver.acceleration(md, sd, c.grasp, o);
      const auto af = slave_acceleration(c.fixed, mf, sf, c.grasp, o);
      EXPECT_EQ(a.status, af.status);
      EXPECT_TRUE(same(a.qddot, af.qddot)) << k;
    }
  }
}

TYPED_TEST(Solvers, ACallReportsOnlyItself) {
  using S = TypeParam;
  const Cell<S> c;
  SlaveSolver<S, Eigen::Dynamic, Eigen::Dynamic> solver(c.dyn);
  const ArmState<S, Eigen::Dynamic> md(c.qm, Eigen::Matrix<S, 6, 1>::Constant(S(0.1))),
      sd(c.qs, Eigen::Matrix<S, 7, 1>::Zero());
  Grasp<S> fast = c.grasp;
  fast.theta_dot = S(100);  // over the wrist's speed limit
  EXPECT_FALSE(solver.rates(md, sd, fast).limits.none());
  const auto& ok = solver.rates(md, sd, c.grasp);
  EXPECT_TRUE(ok.ok()) << to_string(ok.status);
  EXPECT_TRUE(ok.limits.none());
  // Wrong sizes and NaN: a status, zero outputs of the slave's size, no stale diagnostics.
  const ArmState<S, Eigen::Dynamic> short_state(Eigen::Matrix<S, 5, 1>::Zero(), Eigen::Matrix<S, 5, 1>::Zero());
  const auto& bad = solver.rates(short_state, sd, c.grasp);
  EXPECT_EQ(bad.status, Status::invalid_input);
  EXPECT_EQ(bad.qdot.size(), 7);
  EXPECT_TRUE(bad.qdot.isZero(0) && bad.qddot.isZero(0));
  EXPECT_EQ(bad.diagnostics.min_singular_value, S(0));
  EXPECT_EQ(bad.diagnostics.closure_position, S(0));
  EXPECT_FALSE(bad.closed);
  ArmState<S, Eigen::Dynamic> nan_state = sd;
  nan_state.q(2) = std::numeric_limits<S>::quiet_NaN();
  EXPECT_EQ(solver.velocity(md, nan_state, c.grasp).status, Status::non_finite_input);
  EXPECT_EQ(solver.acceleration(md, nan_state, c.grasp).status, Status::non_finite_input);
  EXPECT_EQ(solver.rates(md, sd, c.grasp).status, ok.status);  // and it recovers
}

TYPED_TEST(Solvers, DualTaskSolverIsTheFreeFunctionAndTheFixedSizeCall) {
  using S = TypeParam;
  const Cell<S> c;
  DualTaskSolver<S, Eigen::Dynamic, Eigen::Dynamic> solver(c.dyn);
  DualTaskOptions<S> o;
  o.alignment = c.grasp.rotation().transpose();
  o.pose_gain = S(2);
  o.null_space.objective = NullSpaceObjective::joint_centering;
  o.null_space.gain = S(0.5);
  const ArmState<S, 6> m0(c.qm, Eigen::Matrix<S, 6, 1>::Zero());
  const ArmState<S, 7> s0(c.qs, Eigen::Matrix<S, 7, 1>::Zero());
  DualTaskMotion<S> cmd = dual_task_motion(c.fixed, m0, s0, o);
  cmd.absolute.twist << S(0.05), S(0), S(-0.02), S(0), S(0.1), S(0);
  for (int k = 0; k < 10; ++k) {
    Eigen::Matrix<S, 7, 1> qs = c.qs;
    qs(0) += S(1e-3) * S(k);
    if (k == 9) qs(3) = S(0);  // near singular: the SVD path (13 columns, bounded storage)
    const Eigen::Matrix<S, 6, 1> qdm = Eigen::Matrix<S, 6, 1>::Constant(S(0.01) * S(k));
    const Eigen::Matrix<S, 7, 1> qds = Eigen::Matrix<S, 7, 1>::Constant(S(-0.01));
    const auto& r = solver.rates(ArmState<S, Eigen::Dynamic>(c.qm, qdm), ArmState<S, Eigen::Dynamic>(qs, qds), cmd, o);
    const auto f = dual_task_rates(c.fixed, ArmState<S, 6>(c.qm, qdm), ArmState<S, 7>(qs, qds), cmd, o);
    const auto d =
        dual_task_rates(c.dyn, ArmState<S, Eigen::Dynamic>(c.qm, qdm), ArmState<S, Eigen::Dynamic>(qs, qds), cmd, o);
    EXPECT_EQ(r.status, f.status) << k;
    EXPECT_EQ(r.status, d.status) << k;
    // The solver runs the fixed-size code for arms of 6 and 7 joints (its fixed-size twin): the fixed-size call's
    // answer, bit for bit, on every path.
    EXPECT_TRUE(same(r.master.qdot, f.master.qdot) && same(r.slave.qdot, f.slave.qdot) &&
                same(r.master.qddot, f.master.qddot) && same(r.slave.qddot, f.slave.qddot))
        << "k " << k << ": solver and fixed differ";
    EXPECT_EQ(r.diagnostics.min_singular_value, f.diagnostics.min_singular_value);
    EXPECT_EQ(r.diagnostics.residual_norm, f.diagnostics.residual_norm);
    EXPECT_TRUE(r.master.limits.kinds() == f.master.limits.kinds() && r.slave.limits.count() == f.slave.limits.count());
    // Against the run-time-size free function: bit for bit on the fast path (double), to rounding on the SVD path
    // (float's 13-joint pair mostly takes it).
    if (k < 9 && std::is_same<S, double>::value) {
      EXPECT_TRUE(same(r.master.qdot, d.master.qdot) && same(r.slave.qdot, d.slave.qdot) &&
                  same(r.master.qddot, d.master.qddot) && same(r.slave.qddot, d.slave.qddot))
          << "k " << k << ": fixed and Dynamic differ";
    } else {
      const double tol = std::is_same<S, float>::value ? 2e-4 : 1e-11;
      EXPECT_TRUE(close(r.master.qdot, d.master.qdot, tol) && close(r.slave.qdot, d.slave.qdot, tol) &&
                  close(r.master.qddot, d.master.qddot, tol) && close(r.slave.qddot, d.slave.qddot, tol))
          << "k " << k;
    }
    EXPECT_EQ(r.closed, f.closed);
    EXPECT_EQ(r.aligned_angle, f.aligned_angle);
  }
  // A refused call leaves no stale numbers.
  ArmState<S, Eigen::Dynamic> bad(Eigen::Matrix<S, 7, 1>::Zero(), Eigen::Matrix<S, 7, 1>::Zero());
  bad.q(0) = std::numeric_limits<S>::infinity();
  const auto& r = solver.rates(ArmState<S, Eigen::Dynamic>(c.qm, Eigen::Matrix<S, 6, 1>::Zero()), bad, cmd, o);
  EXPECT_EQ(r.status, Status::non_finite_input);
  EXPECT_EQ(r.aligned_angle, S(0));
  EXPECT_EQ(r.diagnostics.min_singular_value, S(0));
  EXPECT_TRUE(r.slave.qdot.isZero(0));
  EXPECT_FALSE(r.closed);
}

TYPED_TEST(Solvers, RmrcSolverIsTheFreeFunctionAndTheFixedSizeCall) {
  using S = TypeParam;
  const auto fixed = robots::iiwa14<S>();
  RmrcSolver<S, Eigen::Dynamic> solver(dynamic_copy(fixed));
  RmrcOptions<S> o;
  o.period = S(0.01);
  Eigen::Matrix<S, 7, 1> q;
  q << S(0.2), S(0.5), S(-0.3), S(-1.2), S(0.4), S(0.7), S(0.1);
  for (int k = 0; k < 10; ++k) {
    Vector6<S> e;
    e << S(0.01), S(-0.02) * S(k), S(0.005), S(0.01), S(0.02), S(-0.03);
    if (k == 9) q(3) = S(0);
    const Eigen::Matrix<S, Eigen::Dynamic, 1> qd = q;
    const auto& r = solver.step(qd, e, o);
    const auto f = rmrc_step(fixed, q, e, o);
    EXPECT_EQ(r.status, f.status) << k;
    if (k < 9 && std::is_same<S, double>::value) {
      EXPECT_TRUE(same(r.q_next, f.q_next) && same(r.dq, f.dq)) << k;
      EXPECT_EQ(r.step_scale, f.step_scale);
    } else {  // the SVD path (float's redundant chains mostly take it): to rounding
      const double tol = std::is_same<S, float>::value ? 2e-4 : 1e-11;
      EXPECT_TRUE(close(r.q_next, f.q_next, tol) && close(r.dq, f.dq, tol)) << k;
    }
    EXPECT_EQ(r.limits.kinds(), f.limits.kinds());
    q = f.q_next;
  }
  const Eigen::Matrix<S, Eigen::Dynamic, 1> wrong = Eigen::Matrix<S, Eigen::Dynamic, 1>::Zero(6);
  const auto& bad = solver.step(wrong, Vector6<S>::Zero(), o);
  EXPECT_EQ(bad.status, Status::invalid_input);
  EXPECT_EQ(bad.q_next.size(), 7);
  EXPECT_EQ(bad.step_scale, S(1));
}

// The case: from the same seed the run-time-size IK and the fixed-size IK used to return different (both
// exact) solutions on about half of the targets of a 7R arm. Now the iterates are the same arithmetic.
TYPED_TEST(Solvers, IkSolverIsTheFixedSizeIkOnEveryTarget) {
  using S = TypeParam;
  for (const auto& fixed : {robots::iiwa14<S>(), robots::panda<S>(), robots::hostile7<S>()}) {
    IkSolver<S, Eigen::Dynamic> solver(dynamic_copy(fixed));
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1, 1);
    IkOptions<S> o;
    o.max_restarts = 3;
    int differ = 0, converged = 0;
    for (int k = 0; k < 200; ++k) {
      Eigen::Matrix<S, 7, 1> qt, seed;
      for (int i = 0; i < 7; ++i) {
        const auto& l = fixed.joint(i).limits();
        const bool bounded = std::isfinite(double(l.lower)) && std::isfinite(double(l.upper));
        const S lo = bounded ? l.lower : S(-3), hi = bounded ? l.upper : S(3);
        qt(i) = S(0.5) * (lo + hi) + S(0.4) * S(u(rng)) * (hi - lo);
        seed(i) = qt(i) + S(0.3) * S(u(rng));
      }
      const Pose<S> T = forward_kinematics(fixed, qt);
      const Eigen::Matrix<S, Eigen::Dynamic, 1> seed_d = seed;
      const auto& r = solver.solve(seed_d, T, o);
      const auto f = inverse_kinematics(fixed, seed, T, o);
      const auto d = inverse_kinematics(solver.chain(), seed_d, T, o);
      if (!(r.status == f.status && same(r.q, f.q) && same(d.q, f.q) &&
            r.diagnostics.iterations == f.diagnostics.iterations))
        ++differ;
      converged += f.ok() ? 1 : 0;
    }
    EXPECT_EQ(differ, 0);
    EXPECT_GE(converged, 190);
  }
}

// Sizes: a 6-joint slave (square), an 8-joint one with a prismatic torso, and a 40-joint one (wider than the SVD's
// bounded storage): the solver agrees with the free function on each.
TEST(SolversSizes, SixEightAndFortyJoints) {
  using S = double;
  const Cell<S> c;
  for (const int n : {6, 8, 40}) {
    ChainXd::Joints js;
    js.push_back(Joint<S>::prismatic(Pose<S>::Identity(), Vec3<S>::UnitZ(), JointLimits<S>{0, 0.5, 0.1, 1}));
    for (int i = 1; i < n; ++i) {
      Pose<S> o = Pose<S>::Identity();
      o.translation() = Vec3<S>(S(0.6) / S(n), 0, 0.02);
      o.linear() = Eigen::AngleAxis<S>(0.4 * i, Vec3<S>(1, 0.5 * (i % 3), 0.2).normalized()).toRotationMatrix();
      js.push_back(Joint<S>::revolute(o, i % 2 ? Vec3<S>::UnitZ() : Vec3<S>::UnitY()));
    }
    const ChainXd slave(js, Pose<S>::Identity());
    const CooperativePair<S, Eigen::Dynamic, Eigen::Dynamic> pair(c.dyn.master(), slave, c.dyn.slave_base());
    ASSERT_TRUE(pair.valid());
    SlaveSolver<S, Eigen::Dynamic, Eigen::Dynamic> solver(pair);
    const Eigen::VectorXd qs = Eigen::VectorXd::LinSpaced(n, 0.1, 0.4);
    const ArmState<S, Eigen::Dynamic> md(c.qm, Eigen::Matrix<S, 6, 1>::Constant(0.1)), sd(qs, Eigen::VectorXd::Zero(n));
    const Grasp<S> g = closing_grasp(pair, md, sd);
    const auto& r = solver.rates(md, sd, g);
    const auto f = slave_rates(pair, md, sd, g);
    EXPECT_TRUE(usable(r.status)) << n << " " << to_string(r.status);
    EXPECT_EQ(r.status, f.status) << n;
    if (n == 6) {  // the solver's fixed-size twin: the fixed-size call bit for bit, the run-time-size one to rounding
      Chain<S, 6> m6, s6;
      ASSERT_TRUE(to_fixed<6>(pair.master(), m6) && to_fixed<6>(pair.slave(), s6));
      const CooperativePair<S, 6, 6> fixed(m6, s6, pair.slave_base());
      const auto ff = slave_rates(fixed, ArmState<S, 6>(md.q, md.qdot, md.qddot), ArmState<S, 6>(sd.q, sd.qdot), g);
      EXPECT_TRUE(same(r.qdot, ff.qdot) && same(r.qddot, ff.qddot));
      EXPECT_TRUE(close(r.qdot, f.qdot, 1e-12) && close(r.qddot, f.qddot, 1e-12));
    } else {  // 8 and 40 joints: the run-time-size code, the free function bit for bit
      EXPECT_TRUE(same(r.qdot, f.qdot) && same(r.qddot, f.qddot)) << n;
    }
    EXPECT_TRUE(r.closed) << n;
  }
}

}  // namespace
}  // namespace test
}  // namespace coopkin
