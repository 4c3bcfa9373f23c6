// SPDX-License-Identifier: BSD-3-Clause
// The master/slave constraints (eqs 5-13), checked formula-free: the slave is solved by inverse kinematics along a
// smooth master trajectory with r and theta both changing, and its finite-difference velocity and acceleration must
// match slave_velocity and slave_acceleration. Also: integration drift, the paper's theta_dot sign, bad inputs.
#include "support.hpp"

namespace coopkin {
namespace test {
namespace {

template <typename S>
class Cooperation : public ::testing::Test {};
TYPED_TEST_SUITE(Cooperation, Scalars, ScalarName);

/// A master trajectory and a grasp trajectory, smooth, with r and theta both changing.
template <typename S, int NM>
struct Scenario {
  Eigen::Matrix<S, NM, 1> q0, amp, freq;
  Vec3<S> r0;
  Eigen::Matrix<S, NM, 1> q(S t) const { return q0 + amp.cwiseProduct((freq * t).array().sin().matrix()); }
  Eigen::Matrix<S, NM, 1> qd(S t) const {
    return amp.cwiseProduct(freq).cwiseProduct((freq * t).array().cos().matrix());
  }
  Eigen::Matrix<S, NM, 1> qdd(S t) const {
    return -amp.cwiseProduct(freq).cwiseProduct(freq).cwiseProduct((freq * t).array().sin().matrix());
  }
  Grasp<S> grasp(S t) const {
    using std::cos;
    using std::sin;
    Grasp<S> g;
    g.r = r0 + Vec3<S>(S(0.01) * sin(S(1.3) * t), S(0.02) * sin(S(0.7) * t), S(-0.03) * t);
    g.r_dot = Vec3<S>(S(0.013) * cos(S(1.3) * t), S(0.014) * cos(S(0.7) * t), S(-0.03));
    g.r_ddot = Vec3<S>(S(-0.0169) * sin(S(1.3) * t), S(-0.0098) * sin(S(0.7) * t), S(0));
    g.theta = S(0.3) + S(0.6) * sin(S(0.9) * t);  // theta_dot peaks at 0.54 rad/s, as in MATH.md's check
    g.theta_dot = S(0.54) * cos(S(0.9) * t);
    g.theta_ddot = S(-0.486) * sin(S(0.9) * t);
    return g;
  }
};

/// Builds a pair from two chains so that the chain is closed at t = 0 with slave joints q1_0: the slave base is
/// placed where it must be (works for any two chains).
template <typename S, int NM, int NS>
CooperativePair<S, NM, NS> closed_pair(const Chain<S, NM>& m, const Chain<S, NS>& s, const Scenario<S, NM>& sc,
                                       const Eigen::Matrix<S, NS, 1>& q1_0) {
  const Grasp<S> g = sc.grasp(S(0));
  Pose<S> T21 = Pose<S>::Identity();
  T21.linear() = relative_rotation(g.theta);
  T21.translation() = g.r;
  const Pose<S> base = forward_kinematics(m, sc.q(S(0))) * T21 * forward_kinematics(s, q1_0).inverse();
  return CooperativePair<S, NM, NS>(m, s, base);
}

/// Slave joints along the trajectory by IK continuation from q1_0 at t = 0.
template <typename S, int NM, int NS>
Eigen::Matrix<S, NS, 1> slave_at(const CooperativePair<S, NM, NS>& pair, const Scenario<S, NM>& sc,
                                 Eigen::Matrix<S, NS, 1> seed, S t) {
  auto r = slave_position(pair, sc.q(t), sc.grasp(t), seed);
  EXPECT_TRUE(r.ok()) << to_string(r.status) << " at t=" << t << " residual " << r.diagnostics.residual_norm;
  return r.q;
}

template <typename S>
Scenario<S, 6> scenario_6() {
  Scenario<S, 6> sc;
  sc.q0 << S(0.2), S(-0.5), S(0.9), S(0.3), S(0.8), S(-0.4);
  sc.amp << S(0.08), S(0.06), S(0.05), S(0.12), S(0.08), S(0.1);
  sc.freq << S(0.8), S(1.1), S(0.6), S(1.3), S(0.9), S(0.7);
  sc.r0 = Vec3<S>(S(0.01), S(-0.02), S(0.08));
  return sc;
}

template <typename S, int NM>
void formula_free(const Chain<S, NM>& master, const Scenario<S, NM>& sc, bool paper_sign_must_fail) {
  const auto slave = models::powercube6<S>();
  Eigen::Matrix<S, 6, 1> q1_0;
  q1_0 << S(-0.3), S(0.6), S(-1.5), S(0.4), S(-1.2), S(0.5);
  const auto pair = closed_pair(master, slave, sc, q1_0);
  const S h = Tol<S>::traj_step;
  for (S t : {S(0.5), S(1.2), S(2.0)}) {
    // Continue from t = 0 to t, then solve the 5-point stencil around t.
    Eigen::Matrix<S, 6, 1> seed = q1_0;
    const int steps = 20;
    for (int k = 1; k <= steps; ++k) seed = slave_at(pair, sc, seed, t * S(k) / S(steps));
    Eigen::Matrix<S, 6, 1> qs[5];
    for (int m = -2; m <= 2; ++m) qs[m + 2] = slave_at(pair, sc, seed, t + S(m) * h);
    const Eigen::Matrix<S, 6, 1> v_fd = (qs[0] - S(8) * qs[1] + S(8) * qs[3] - qs[4]) / (S(12) * h);
    const Eigen::Matrix<S, 6, 1> a_fd = (-qs[0] + S(16) * qs[1] - S(30) * qs[2] + S(16) * qs[3] - qs[4]) / (S(12) * h * h);

    const auto g = sc.grasp(t);
    const auto v = slave_velocity(pair, sc.q(t), sc.qd(t), qs[2], g);
    ASSERT_EQ(v.status, Status::ok) << to_string(v.status);
    EXPECT_LT(rel_err(v.qdot, v_fd), Tol<S>::traj_velocity) << "t=" << t << "\n" << v.qdot.transpose() << "\n"
                                                           << v_fd.transpose();
    const auto a = slave_acceleration(pair, sc.q(t), sc.qd(t), sc.qdd(t), qs[2], v.qdot, g);
    ASSERT_EQ(a.status, Status::ok) << to_string(a.status);
    EXPECT_LT(rel_err(a.qddot, a_fd), Tol<S>::traj_acceleration) << "t=" << t << "\n" << a.qddot.transpose() << "\n"
                                                                << a_fd.transpose();
    if (paper_sign_must_fail) {
      // The paper's eqs 9-11 print -theta_dot: that slave velocity breaks eq 6 while theta changes.
      Grasp<S> paper = g;
      paper.theta_dot = -g.theta_dot;
      const auto vp = slave_velocity(pair, sc.q(t), sc.qd(t), qs[2], paper);
      EXPECT_GT(rel_err(vp.qdot, v_fd), S(0.05)) << "the -theta_dot variant should not match";
    }
  }
}

TYPED_TEST(Cooperation, FormulaFreeVelocityAndAccelerationPowerCubeMaster) {
  formula_free(models::powercube6<TypeParam>(), scenario_6<TypeParam>(), true);
}

TYPED_TEST(Cooperation, FormulaFreeVelocityAndAccelerationSkewMaster) {
  formula_free(skew_6r<TypeParam>(), scenario_6<TypeParam>(), false);
}

TYPED_TEST(Cooperation, FormulaFreeSevenJointMaster) {
  using S = TypeParam;
  Scenario<S, 7> sc;
  sc.q0 << S(0.2), S(0.5), S(-0.3), S(-1.2), S(0.4), S(0.7), S(0.1);
  sc.amp << S(0.08), S(0.06), S(0.05), S(0.12), S(0.08), S(0.1), S(0.05);
  sc.freq << S(0.8), S(1.1), S(0.6), S(1.3), S(0.9), S(0.7), S(1.0);
  sc.r0 = Vec3<S>(S(0.0), S(0.03), S(0.06));
  formula_free(arm_7r<S>(), sc, false);
}

TYPED_TEST(Cooperation, RelativeRotationIsEq7) {
  using S = TypeParam;
  for (S th : {S(-2.0), S(0.0), S(0.4), S(3.0)}) {
    const Eigen::Matrix<S, 3, 3> expected =
        (Eigen::AngleAxis<S>(th + S(M_PI), Vec3<S>::UnitZ()) * Eigen::AngleAxis<S>(S(M_PI), Vec3<S>::UnitX()))
            .toRotationMatrix();
    EXPECT_LT(rel_err(relative_rotation(th), expected), S(10) * Constants<S>::epsilon());
    EXPECT_NEAR(relative_rotation(th)(2, 2), S(-1), S(0));
  }
}

TYPED_TEST(Cooperation, SlaveTargetClosesTheChain) {
  using S = TypeParam;
  const auto sc = scenario_6<S>();
  Eigen::Matrix<S, 6, 1> q1_0;
  q1_0 << S(-0.3), S(0.6), S(-1.5), S(0.4), S(-1.2), S(0.5);
  const auto pair = closed_pair(models::powercube6<S>(), models::powercube6<S>(), sc, q1_0);
  EXPECT_LT(constraint_residual(pair, sc.q(S(0)), q1_0, sc.grasp(S(0))).norm(), Tol<S>::residual);
  // slave_target is FK of the slave at the closing configuration.
  const Pose<S> T = slave_target(pair, sc.q(S(0)), sc.grasp(S(0)));
  EXPECT_LT(rel_err(T.matrix(), forward_kinematics(pair.slave(), q1_0).matrix()), Tol<S>::residual);
  // A disturbed slave shows up in the residual with the right sign: position part = target - actual.
  Eigen::Matrix<S, 6, 1> q1 = q1_0;
  q1(0) += S(0.01);
  const auto e = constraint_residual(pair, sc.q(S(0)), q1, sc.grasp(S(0)));
  const Pose<S> T1 = pair.slave_base() * forward_kinematics(pair.slave(), q1);
  const Pose<S> Tt = pair.slave_base() * T;
  EXPECT_LT(rel_err(e.template head<3>(), Vec3<S>(Tt.translation() - T1.translation())), Tol<S>::residual);
  EXPECT_LT(rel_err(e.template tail<3>(), detail::log_so3(Tt.linear() * T1.linear().transpose())), Tol<S>::residual);
}

// Integrating eq 11 keeps the chain closed: without feedback the drift shrinks at the integrator's order (explicit
// Euler: halving the step halves the drift); with pose_gain it stays at a small bound.
TEST(CooperationIntegration, DriftOrderAndFeedback) {
  using S = double;
  const auto sc = scenario_6<S>();
  Eigen::Matrix<S, 6, 1> q1_0;
  q1_0 << -0.3, 0.6, -1.5, 0.4, -1.2, 0.5;
  const auto pair = closed_pair(models::powercube6<S>(), models::powercube6<S>(), sc, q1_0);
  auto run = [&](S dt, S gain) {
    CooperationOptions<S> opt;
    opt.pose_gain = gain;
    Eigen::Matrix<S, 6, 1> q1 = q1_0;
    S worst = 0;
    const int steps = static_cast<int>(std::lround(2.0 / dt));
    for (int k = 0; k < steps; ++k) {
      const S t = k * dt;
      const auto v = slave_velocity(pair, sc.q(t), sc.qd(t), q1, sc.grasp(t), opt);
      EXPECT_TRUE(v.ok()) << to_string(v.status) << " t=" << t << " sigma " << v.diagnostics.min_singular_value << " mask " << v.diagnostics.limit_mask << " " << v.qdot.transpose();
      q1 += dt * v.qdot;
      worst = std::max(worst, constraint_residual(pair, sc.q(t + dt), q1, sc.grasp(t + dt)).norm());
    }
    return worst;
  };
  const S d1 = run(0.01, 0), d2 = run(0.005, 0), d4 = run(0.0025, 0);
  EXPECT_GT(d1, 1e-6);
  EXPECT_NEAR(d1 / d2, 2.0, 0.3);
  EXPECT_NEAR(d2 / d4, 2.0, 0.3);
  const S f = run(0.01, 20.0);
  EXPECT_LT(f, d1 / 5) << "feedback should hold the chain closed";
}

TYPED_TEST(Cooperation, NonFiniteInputsAreReported) {
  using S = TypeParam;
  const auto pair = models::powercube_cell<S>();
  Eigen::Matrix<S, 6, 1> q = Eigen::Matrix<S, 6, 1>::Constant(S(0.3));
  Eigen::Matrix<S, 6, 1> qd = Eigen::Matrix<S, 6, 1>::Constant(S(0.1));
  Grasp<S> g;
  g.r = Vec3<S>(0, 0, S(0.05));
  for (S bad : {std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity(),
                -std::numeric_limits<S>::infinity()}) {
    Eigen::Matrix<S, 6, 1> qb = q;
    qb(2) = bad;
    const auto v1 = slave_velocity(pair, qb, qd, q, g);
    EXPECT_EQ(v1.status, Status::non_finite_input);
    EXPECT_TRUE(detail::all_finite(v1.qdot));
    EXPECT_FALSE(v1.ok());
    const auto v2 = slave_velocity(pair, q, qb, q, g);
    EXPECT_EQ(v2.status, Status::non_finite_input);
    Grasp<S> gb = g;
    gb.theta_dot = bad;
    EXPECT_EQ(slave_velocity(pair, q, qd, q, gb).status, Status::non_finite_input);
    const auto a = slave_acceleration(pair, q, qd, qd, qb, qd, g);
    EXPECT_EQ(a.status, Status::non_finite_input);
    EXPECT_TRUE(detail::all_finite(a.qddot));
    const auto ik = inverse_kinematics(pair.slave(), forward_kinematics(pair.slave(), q), qb);
    EXPECT_EQ(ik.status, Status::non_finite_input);
    EXPECT_TRUE(detail::all_finite(ik.q));
  }
}

// A slave at its wrist singularity (PowerCube q5 = 0: forearm roll j4 and wrist roll j6 aligned): never plain ok,
// finite, damped; and the diagnostics say how singular it is.
TYPED_TEST(Cooperation, WristSingularSlaveIsDampedAndFinite) {
  using S = TypeParam;
  const auto pair = models::powercube_cell<S>();
  Eigen::Matrix<S, 6, 1> qm;
  qm << S(0.1), S(0.3), S(-0.8), S(0.2), S(0.9), S(0.1);
  Eigen::Matrix<S, 6, 1> qs;
  qs << S(-0.2), S(0.4), S(-0.9), S(0.3), S(0.0), S(0.2);
  Eigen::Matrix<S, 6, 1> qd = Eigen::Matrix<S, 6, 1>::Constant(S(0.2));
  Grasp<S> g;
  g.r = Vec3<S>(0, 0, S(0.05));
  g.theta_dot = S(1);
  const auto v = slave_velocity(pair, qm, qd, qs, g);
  EXPECT_NE(v.status, Status::ok);
  EXPECT_TRUE(v.status == Status::singular || v.status == Status::damped) << to_string(v.status);
  EXPECT_TRUE(detail::all_finite(v.qdot));
  EXPECT_LT(v.diagnostics.min_singular_value, S(1e-3));
  EXPECT_GT(v.diagnostics.damping, S(0));
  EXPECT_LT(v.qdot.cwiseAbs().maxCoeff(), S(1e3));
  const auto a = slave_acceleration(pair, qm, qd, qd, qs, qd, g);
  EXPECT_NE(a.status, Status::ok);
  EXPECT_TRUE(detail::all_finite(a.qddot));
  // Near (not at) the singularity the solve is damped but usable.
  qs(4) = S(0.015);
  const auto vn = slave_velocity(pair, qm, qd, qs, g);
  EXPECT_EQ(vn.status, Status::damped) << to_string(vn.status) << " sigma " << vn.diagnostics.min_singular_value;
  EXPECT_TRUE(vn.ok());
}

TYPED_TEST(Cooperation, SpeedLimitsAreReportedNotClamped) {
  using S = TypeParam;
  const auto pair = models::powercube_cell<S>();
  Eigen::Matrix<S, 6, 1> qm;
  qm << S(0.1), S(0.3), S(-0.8), S(0.2), S(0.9), S(0.1);
  Eigen::Matrix<S, 6, 1> qs;
  qs << S(-0.2), S(0.4), S(-0.9), S(0.3), S(0.7), S(0.2);
  Grasp<S> g;
  g.r = Vec3<S>(0, 0, S(0.05));
  g.theta_dot = S(40);  // far beyond any wrist speed
  const auto v = slave_velocity(pair, qm, Eigen::Matrix<S, 6, 1>::Zero(), qs, g);
  EXPECT_EQ(v.status, Status::joint_limit);
  EXPECT_NE(v.diagnostics.limit_mask, 0u);
  EXPECT_GT(v.qdot.cwiseAbs().maxCoeff(), S(6.3));  // not clamped
  CooperationOptions<S> o;
  o.check_limits = false;
  EXPECT_TRUE(slave_velocity(pair, qm, Eigen::Matrix<S, 6, 1>::Zero(), qs, g, o).ok());
}

TYPED_TEST(Cooperation, InvalidModelIsReported) {
  using S = TypeParam;
  const auto good = models::powercube6<S>();
  auto js = good.joints();
  js[1] = Joint<S>::revolute(Pose<S>::Identity(), Vec3<S>::Zero());
  const CooperativePair<S, 6, 6> pair(good, Chain<S, 6>(js, good.tool()), Pose<S>::Identity());
  const Eigen::Matrix<S, 6, 1> q = Eigen::Matrix<S, 6, 1>::Constant(S(0.3));
  const auto v = slave_velocity(pair, q, q, q, Grasp<S>{});
  EXPECT_EQ(v.status, Status::invalid_input);
  EXPECT_TRUE(detail::all_finite(v.qdot));
}

}  // namespace
}  // namespace test
}  // namespace coopkin
