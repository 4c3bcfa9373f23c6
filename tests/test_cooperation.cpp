// SPDX-License-Identifier: BSD-3-Clause
// The master/slave constraints (eqs 5-13), checked formula-free: the slave is solved by inverse kinematics along a
// smooth master trajectory with r and theta both changing, and its finite-difference velocity and acceleration must
// match slave_velocity and slave_acceleration. Also: integration drift, the paper's theta_dot sign, bad inputs.
#include <type_traits>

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
  Eigen::Matrix<S, 3, 3> rotation_offset{Vec3<S>(S(-1), S(1), S(-1)).asDiagonal()};  ///< eq 7 by default
  Vec3<S> spin_axis{Vec3<S>::UnitZ()};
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
    g.rotation_offset = rotation_offset;
    g.spin_axis = spin_axis;
    return g;
  }
};

/// Builds a pair from two chains so that the chain is closed at t = 0 with slave joints q1_0: the slave base is
/// placed where it must be (works for any two chains).
template <typename S, int NM, int NS>
CooperativePair<S, NM, NS> closed_pair(const Chain<S, NM>& m, const Chain<S, NS>& s, const Scenario<S, NM>& sc,
                                       const Eigen::Matrix<S, NS, 1>& q1_0) {
  const Pose<S> base =
      forward_kinematics(m, sc.q(S(0))) * sc.grasp(S(0)).pose() * forward_kinematics(s, q1_0).inverse();
  return CooperativePair<S, NM, NS>(m, s, base);
}

/// Slave joints along the trajectory by IK continuation from q1_0 at t = 0.
template <typename S, int NM, int NS>
Eigen::Matrix<S, NS, 1> slave_at(const CooperativePair<S, NM, NS>& pair, const Scenario<S, NM>& sc,
                                 Eigen::Matrix<S, NS, 1> seed, S t) {
  auto r = slave_position(pair, ArmState(sc.q(t)), ArmState(seed), sc.grasp(t));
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
    const Eigen::Matrix<S, 6, 1> a_fd =
        (-qs[0] + S(16) * qs[1] - S(30) * qs[2] + S(16) * qs[3] - qs[4]) / (S(12) * h * h);

    const auto g = sc.grasp(t);
    const auto v = slave_velocity(pair, ArmState(sc.q(t), sc.qd(t)), ArmState(qs[2]), g);
    ASSERT_EQ(v.status, Status::ok) << to_string(v.status);
    EXPECT_LT(rel_err(v.qdot, v_fd), Tol<S>::traj_velocity) << "t=" << t << "\n"
                                                            << v.qdot.transpose() << "\n"
                                                            << v_fd.transpose();
    const auto a = slave_acceleration(pair, ArmState(sc.q(t), sc.qd(t), sc.qdd(t)), ArmState(qs[2], v.qdot), g);
    ASSERT_EQ(a.status, Status::ok) << to_string(a.status);
    EXPECT_LT(rel_err(a.qddot, a_fd), Tol<S>::traj_acceleration) << "t=" << t << "\n"
                                                                 << a.qddot.transpose() << "\n"
                                                                 << a_fd.transpose();
    if (paper_sign_must_fail) {
      // The paper's eqs 9-11 print -theta_dot: that slave velocity breaks eq 6 while theta changes.
      Grasp<S> paper = g;
      paper.theta_dot = -g.theta_dot;
      const auto vp = slave_velocity(pair, ArmState(sc.q(t), sc.qd(t)), ArmState(qs[2]), paper);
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

/// A general grasp: an offset rotation that is not eq 7's and a tilted spin axis, solved formula-free by
/// IK continuation like the paper's grasp above.
TYPED_TEST(Cooperation, FormulaFreeGeneralGrasp) {
  using S = TypeParam;
  auto sc = scenario_6<S>();
  sc.rotation_offset = (Eigen::AngleAxis<S>(S(0.7), Vec3<S>(S(1), S(2), S(-1)).normalized()) *
                        Eigen::AngleAxis<S>(S(2.1), Vec3<S>::UnitY()))
                           .toRotationMatrix();
  sc.spin_axis = Vec3<S>(S(0.3), S(-0.5), S(0.8)).normalized();
  formula_free(skew_6r<S>(), sc, false);
}

/// The grasp's helpers: the defaults are eq 7 bit for bit, rotation() and pose() compose as documented,
/// grasp_from_tool_poses and closing_grasp close the chain, and malformed grasps are refused by every solve.
TYPED_TEST(Cooperation, GeneralGraspHelpersAndRefusals) {
  using S = TypeParam;
  Grasp<S> g;
  g.theta = S(0.8);
  EXPECT_TRUE(g.is_eq7());
  EXPECT_TRUE(g.valid());
  EXPECT_EQ(g.rotation(), relative_rotation(g.theta));  // bit for bit: the paper's numbers are unchanged
  g.spin_axis = Vec3<S>(S(0), S(0.6), S(0.8));
  g.rotation_offset = Eigen::AngleAxis<S>(S(1.1), Vec3<S>::UnitX()).toRotationMatrix();
  EXPECT_FALSE(g.is_eq7());
  const Eigen::Matrix<S, 3, 3> expected =
      (Eigen::AngleAxis<S>(g.theta, g.spin_axis) * Eigen::AngleAxis<S>(S(1.1), Vec3<S>::UnitX())).toRotationMatrix();
  EXPECT_LT(rel_err(g.rotation(), expected), S(10) * Constants<S>::epsilon());
  g.r = Vec3<S>(S(0.1), S(-0.2), S(0.3));
  EXPECT_LT(rel_err(g.pose().translation(), g.r), S(0) + Constants<S>::epsilon());
  EXPECT_LT(rel_err(g.pose().linear(), expected), S(10) * Constants<S>::epsilon());

  // closing_grasp at any two configurations closes the chain there.
  const auto master = skew_6r<S>();
  const auto slave = models::powercube6<S>();
  Pose<S> base = Pose<S>::Identity();
  base.translation() = Vec3<S>(S(1.2), S(0.1), S(0));
  base.linear() = Eigen::AngleAxis<S>(S(2.5), Vec3<S>::UnitZ()).toRotationMatrix();
  const CooperativePair<S, 6, 6> pair(master, slave, base);
  Eigen::Matrix<S, 6, 1> qm, qs;
  qm << S(0.2), S(-0.5), S(0.9), S(0.3), S(0.8), S(-0.4);
  qs << S(-0.3), S(0.6), S(-1.5), S(0.4), S(-1.2), S(0.5);
  const Grasp<S> c = closing_grasp(pair, ArmState(qm), ArmState(qs), Vec3<S>::UnitX());
  EXPECT_TRUE(c.valid());
  EXPECT_EQ(c.spin_axis, Vec3<S>::UnitX());
  EXPECT_LT(constraint_residual(pair, ArmState(qm), ArmState(qs), c).norm(), Tol<S>::residual);
  const Pose<S> T2 = forward_kinematics(master, qm), T1 = base * forward_kinematics(slave, qs);
  EXPECT_LT(rel_err((T2 * c.pose()).matrix(), T1.matrix()), Tol<S>::residual);
  EXPECT_LT(rel_err(grasp_from_tool_poses(T2, T1).pose().matrix(), c.pose().matrix()), Tol<S>::residual);
  // With a spin rate the slave turns about the chosen axis: its angular velocity is omega2 + theta_dot R2 a.
  Grasp<S> spin = c;
  spin.theta_dot = S(0.5);
  const auto v = slave_velocity(pair, ArmState(qm, Eigen::Matrix<S, 6, 1>::Zero().eval()), ArmState(qs), spin);
  ASSERT_EQ(v.status, Status::ok);
  const Vec6<S> twist1 = jacobian(slave, qs) * v.qdot;  // O1 coordinates
  EXPECT_LT(rel_err(Vec3<S>(base.linear() * twist1.template tail<3>()), Vec3<S>(S(0.5) * (T2.linear() * c.spin_axis))),
            Tol<S>::residual);
  EXPECT_LT(twist1.template head<3>().norm(), Tol<S>::residual);  // the spin axis passes through T1's origin

  // Malformed grasps: every solve refuses them (a rotation that is not one, an axis that is not unit, NaN).
  const ArmState<S, 6> ms(qm, Eigen::Matrix<S, 6, 1>::Zero().eval()), ss(qs, Eigen::Matrix<S, 6, 1>::Zero().eval());
  Grasp<S> bad_axis = c, bad_rotation = c, nan_offset = c;
  bad_axis.spin_axis = Vec3<S>(S(0), S(0), S(1.1));
  bad_rotation.rotation_offset(0, 0) += S(0.01);
  nan_offset.rotation_offset(1, 2) = std::numeric_limits<S>::quiet_NaN();
  for (const auto& [bad, expect] : {std::pair<Grasp<S>, Status>{bad_axis, Status::invalid_input},
                                    std::pair<Grasp<S>, Status>{bad_rotation, Status::invalid_input},
                                    std::pair<Grasp<S>, Status>{nan_offset, Status::non_finite_input}}) {
    EXPECT_FALSE(bad.valid());
    EXPECT_EQ(slave_velocity(pair, ms, ArmState(qs), bad).status, expect);
    EXPECT_EQ(slave_acceleration(pair, ms, ss, bad).status, expect);
    const auto rates = slave_rates(pair, ms, ss, bad);
    EXPECT_EQ(rates.status, expect);
    EXPECT_TRUE(rates.qdot.isZero() && rates.qddot.isZero());
    EXPECT_EQ(slave_position(pair, ArmState(qm), ArmState(qs), bad).status, expect);
    const ScrewFeedProfile<S> feed(ScrewCoupling<S>(S(0.002)), bad, S(0.01), S(0.001));
    EXPECT_FALSE(feed.valid());
  }
  // The screw feed runs along the grasp's spin axis.
  const ScrewFeedProfile<S> feed(ScrewCoupling<S>(S(0.002)), c, S(0.01), S(0.001));
  ASSERT_TRUE(feed.valid());
  const Grasp<S> fed = feed.grasp(feed.duration());
  EXPECT_LT(rel_err(Vec3<S>(c.r - fed.r), Vec3<S>(S(0.01) * c.spin_axis)), S(100) * Constants<S>::epsilon());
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
  EXPECT_LT(constraint_residual(pair, ArmState(sc.q(S(0))), ArmState(q1_0), sc.grasp(S(0))).norm(), Tol<S>::residual);
  // slave_target is FK of the slave at the closing configuration.
  const Pose<S> T = slave_target(pair, ArmState(sc.q(S(0))), sc.grasp(S(0)));
  EXPECT_LT(rel_err(T.matrix(), forward_kinematics(pair.slave(), q1_0).matrix()), Tol<S>::residual);
  // A disturbed slave shows up in the residual with the right sign: position part = target - actual.
  Eigen::Matrix<S, 6, 1> q1 = q1_0;
  q1(0) += S(0.01);
  const auto e = constraint_residual(pair, ArmState(sc.q(S(0))), ArmState(q1), sc.grasp(S(0)));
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
      const auto v = slave_velocity(pair, ArmState(sc.q(t), sc.qd(t)), ArmState(q1), sc.grasp(t), opt);
      // Without feedback the chain drifts open (by millimetres at dt = 10 ms): `closed` says so, the rest holds.
      EXPECT_TRUE(usable(v.status) && v.limits.none())
          << to_string(v.status) << " t=" << t << " sigma " << v.diagnostics.min_singular_value << " limits "
          << to_string(v.limits.kinds()) << " " << v.qdot.transpose();
      const Eigen::Matrix<S, 6, 1> e = constraint_residual(pair, ArmState(sc.q(t)), ArmState(q1), sc.grasp(t));
      EXPECT_NEAR(v.diagnostics.closure_position, e.template head<3>().norm(), 1e-12);
      EXPECT_NEAR(v.diagnostics.closure_rotation, e.template tail<3>().norm(), 1e-9);
      EXPECT_EQ(v.closed, v.diagnostics.closure_position <= opt.closure_tolerance.position &&
                              v.diagnostics.closure_rotation <= opt.closure_tolerance.rotation);
      EXPECT_EQ(v.ok(), v.closed);
      q1 += dt * v.qdot;
      worst = std::max(worst, constraint_residual(pair, ArmState(sc.q(t + dt)), ArmState(q1), sc.grasp(t + dt)).norm());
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
  for (S bad :
       {std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity(), -std::numeric_limits<S>::infinity()}) {
    Eigen::Matrix<S, 6, 1> qb = q;
    qb(2) = bad;
    const auto v1 = slave_velocity(pair, ArmState(qb, qd), ArmState(q), g);
    EXPECT_EQ(v1.status, Status::non_finite_input);
    EXPECT_TRUE(detail::all_finite(v1.qdot));
    EXPECT_FALSE(v1.ok());
    const auto v2 = slave_velocity(pair, ArmState(q, qb), ArmState(q), g);
    EXPECT_EQ(v2.status, Status::non_finite_input);
    Grasp<S> gb = g;
    gb.theta_dot = bad;
    EXPECT_EQ(slave_velocity(pair, ArmState(q, qd), ArmState(q), gb).status, Status::non_finite_input);
    const auto a = slave_acceleration(pair, ArmState(q, qd, qd), ArmState(qb, qd), g);
    EXPECT_EQ(a.status, Status::non_finite_input);
    EXPECT_TRUE(detail::all_finite(a.qddot));
    const auto ik = inverse_kinematics(pair.slave(), qb, forward_kinematics(pair.slave(), q));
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
  Grasp<S> g = closing_grasp(pair, ArmState(qm), ArmState(qs));
  g.theta_dot = S(1);
  const auto v = slave_velocity(pair, ArmState(qm, qd), ArmState(qs), g);
  EXPECT_NE(v.status, Status::ok);
  EXPECT_TRUE(v.status == Status::singular || v.status == Status::damped) << to_string(v.status);
  EXPECT_TRUE(detail::all_finite(v.qdot));
  EXPECT_LT(v.diagnostics.min_singular_value, S(1e-3));
  EXPECT_GT(v.diagnostics.damping, S(0));
  EXPECT_LT(v.qdot.cwiseAbs().maxCoeff(), S(1e3));
  const auto a = slave_acceleration(pair, ArmState(qm, qd, qd), ArmState(qs, qd), g);
  EXPECT_NE(a.status, Status::ok);
  EXPECT_TRUE(detail::all_finite(a.qddot));
  // Near (not at) the singularity the solve is damped but usable.
  qs(4) = S(0.015);
  Grasp<S> gn = closing_grasp(pair, ArmState(qm), ArmState(qs));
  gn.theta_dot = S(1);
  const auto vn = slave_velocity(pair, ArmState(qm, qd), ArmState(qs), gn);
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
  Grasp<S> g = closing_grasp(pair, ArmState(qm), ArmState(qs));
  g.theta_dot = S(40);  // far beyond any wrist speed
  const auto v = slave_velocity(pair, ArmState(qm, Eigen::Matrix<S, 6, 1>::Zero()), ArmState(qs), g);
  EXPECT_EQ(v.status, Status::ok);             // numerically exact ...
  EXPECT_TRUE(v.limits.any(Limit::velocity));  // ... and over a speed limit: both facts are reported
  EXPECT_FALSE(v.ok());
  EXPECT_GT(v.qdot.cwiseAbs().maxCoeff(), S(6.3));  // not clamped
  CooperationOptions<S> o;
  o.check_limits = false;
  EXPECT_TRUE(slave_velocity(pair, ArmState(qm, Eigen::Matrix<S, 6, 1>::Zero()), ArmState(qs), g, o).ok());
}

TYPED_TEST(Cooperation, InvalidModelIsReported) {
  using S = TypeParam;
  const auto good = models::powercube6<S>();
  auto js = good.joints();
  js[1] = Joint<S>::revolute(Pose<S>::Identity(), Vec3<S>::Zero());
  const CooperativePair<S, 6, 6> pair(good, Chain<S, 6>(js, good.tool()), Pose<S>::Identity());
  const Eigen::Matrix<S, 6, 1> q = Eigen::Matrix<S, 6, 1>::Constant(S(0.3));
  const auto v = slave_velocity(pair, ArmState(q, q), ArmState(q), Grasp<S>{});
  EXPECT_EQ(v.status, Status::invalid_input);
  EXPECT_TRUE(detail::all_finite(v.qdot));
}

// ---- Regressions: statuses that never lie ------------ -----------------------------------------------------------

// A damped (inexact) solution over a speed limit used to report only joint_limit. Now the status says how exact the
// numbers are and `limits` which limits they break, in every combination.
TYPED_TEST(Cooperation, DampedOverSpeedLimitReportsBoth) {
  using S = TypeParam;
  const auto pair = models::powercube_cell<S>();
  Eigen::Matrix<S, 6, 1> qm, qs;
  qm << S(0.1), S(0.3), S(-0.8), S(0.2), S(0.9), S(0.1);
  qs << S(-0.2), S(0.4), S(-0.9), S(0.3), S(0.7), S(0.2);
  const Eigen::Matrix<S, 6, 1> zero = Eigen::Matrix<S, 6, 1>::Zero();
  Grasp<S> slow, fast;
  slow.r = fast.r = Vec3<S>(0, 0, S(0.05));
  slow.theta_dot = S(0.1);
  fast.theta_dot = S(40);  // far beyond the wrist's 2 pi rad/s
  struct Case {
    S q5;
    const Grasp<S>* g;
    Status status;
    bool over_speed;
  };
  const Case cases[] = {{S(0.7), &slow, Status::ok, false},
                        {S(0.7), &fast, Status::ok, true},
                        {S(0.015), &slow, Status::damped, false},
                        {S(0.015), &fast, Status::damped, true},
                        {S(1e-9), &slow, Status::singular, false}};
  for (const Case& c : cases) {
    Eigen::Matrix<S, 6, 1> q = qs;
    q(4) = c.q5;
    Grasp<S> gc =
        closing_grasp(pair, ArmState(qm), ArmState(q));  // a closed chain: only the status and the limits decide ok()
    gc.theta_dot = c.g->theta_dot;
    const auto v = slave_velocity(pair, ArmState(qm, zero), ArmState(q), gc);
    EXPECT_EQ(v.status, c.status) << "q5 " << c.q5 << " theta_dot " << c.g->theta_dot;
    EXPECT_EQ(v.limits.any(Limit::velocity), c.over_speed) << "q5 " << c.q5 << " theta_dot " << c.g->theta_dot;
    EXPECT_EQ(v.ok(), usable(c.status) && !c.over_speed);
    EXPECT_TRUE(detail::all_finite(v.qdot));
    if (c.over_speed) {  // the joint named is the one over its limit, and the values are not clamped
      const int j = v.limits.first();
      ASSERT_GE(j, 0);
      EXPECT_GT(std::abs(v.qdot(j)), pair.slave().joint(j).limits().velocity);
    }
    // The acceleration solve reports the same way: an acceleration over its limit, and the state's speed.
    Grasp<S> ga = gc;
    ga.theta_ddot = c.over_speed ? S(1e3) : S(0);
    const auto a = slave_acceleration(pair, ArmState(qm, zero, zero), ArmState(q, v.qdot), ga);
    EXPECT_EQ(a.status, c.status);
    EXPECT_EQ(a.limits.any(Limit::acceleration), c.over_speed);
    EXPECT_EQ(a.limits.any(Limit::velocity), c.over_speed);
  }
  // Position limits at velocity level: a joint heading for its bound is flagged within the look-ahead horizon.
  Eigen::Matrix<S, 6, 1> q = qs;
  const auto v0 = slave_velocity(pair, ArmState(qm, zero), ArmState(q), fast);
  int j = 0;
  for (int i = 1; i < 6; ++i)
    if (std::abs(v0.qdot(i)) > std::abs(v0.qdot(j))) j = i;
  const S room = std::abs(v0.qdot(j)) * S(0.05);  // reached after 50 ms at this speed
  auto js = pair.slave().joints();
  JointLimits<S> l = js[static_cast<std::size_t>(j)].limits();
  if (v0.qdot(j) > 0)
    l.upper = q(j) + room;
  else
    l.lower = q(j) - room;
  js[static_cast<std::size_t>(j)] =
      Joint<S>::revolute(js[static_cast<std::size_t>(j)].origin(), js[static_cast<std::size_t>(j)].axis(), l);
  const CooperativePair<S, 6, 6> tight(pair.master(), Chain<S, 6>(js, pair.slave().tool()), pair.slave_base());
  CooperationOptions<S> o;
  o.limit_horizon = S(0.1);
  EXPECT_TRUE(slave_velocity(tight, ArmState(qm, zero), ArmState(q), fast, o).limits.has(j, Limit::position));
  o.limit_horizon = S(0.01);
  EXPECT_FALSE(slave_velocity(tight, ArmState(qm, zero), ArmState(q), fast, o).limits.has(j, Limit::position));
  o.limit_horizon = S(-1);
  EXPECT_EQ(slave_velocity(tight, ArmState(qm, zero), ArmState(q), fast, o).status, Status::invalid_input);
  o.limit_horizon = std::numeric_limits<S>::quiet_NaN();
  EXPECT_EQ(slave_velocity(tight, ArmState(qm, zero), ArmState(q), fast, o).status, Status::invalid_input);
}

// With damping_threshold = 0 (valid) the fast path never compared with singular_threshold: a PowerCube wrist at
// q5 = 1e-9 returned ok with ~1e8 rad/s, and rmrc_step moved instead of holding.
TYPED_TEST(Cooperation, SingularWithZeroDampingThresholdIsSingularOnEveryPath) {
  using S = TypeParam;
  const auto pair = models::powercube_cell<S>();
  Eigen::Matrix<S, 6, 1> qm, qs;
  qm << S(0.1), S(0.3), S(-0.8), S(0.2), S(0.9), S(0.1);
  qs << S(-0.2), S(0.4), S(-0.9), S(0.3), S(1e-9), S(0.2);
  const Eigen::Matrix<S, 6, 1> qdm = Eigen::Matrix<S, 6, 1>::Constant(S(0.1));
  Grasp<S> g;
  g.r = Vec3<S>(0, 0, S(0.05));
  g.theta_dot = S(0.3);
  CooperationOptions<S> o;
  o.damping.damping_threshold = S(0);
  ASSERT_TRUE(o.valid());
  const auto v = slave_velocity(pair, ArmState(qm, qdm), ArmState(qs), g, o);
  EXPECT_EQ(v.status, Status::singular) << "qdot " << v.qdot.transpose();
  EXPECT_TRUE(detail::all_finite(v.qdot));
  const auto a = slave_acceleration(pair, ArmState(qm, qdm, qdm), ArmState(qs, v.qdot), g, o);
  EXPECT_EQ(a.status, Status::singular);
  // The same pair with run-time sized chains agrees.
  typename Chain<S, Eigen::Dynamic>::Joints jm(pair.master().joints().begin(), pair.master().joints().end());
  typename Chain<S, Eigen::Dynamic>::Joints jsl(pair.slave().joints().begin(), pair.slave().joints().end());
  const CooperativePair<S, Eigen::Dynamic, Eigen::Dynamic> dyn(Chain<S, Eigen::Dynamic>(jm, pair.master().tool()),
                                                               Chain<S, Eigen::Dynamic>(jsl, pair.slave().tool()),
                                                               pair.slave_base());
  const Eigen::Matrix<S, Eigen::Dynamic, 1> qmx = qm, qdmx = qdm, qsx = qs;
  EXPECT_EQ(slave_velocity(dyn, ArmState(qmx, qdmx), ArmState(qsx), g, o).status, Status::singular);
  // rmrc_step holds still at a singularity, on the fast path too.
  RmrcOptions<S> ro;
  ro.damping.damping_threshold = S(0);
  Eigen::Matrix<S, 6, 1> e;
  e << S(0.001), S(0.002), S(-0.001), S(0.01), S(-0.02), S(0.01);
  const auto st = rmrc_step(pair.slave(), qs, e, ro);
  EXPECT_EQ(st.status, Status::singular);
  EXPECT_EQ(st.dq, (Eigen::Matrix<S, 6, 1>::Zero()));
  EXPECT_EQ(st.q_next, qs);
}

/// A 40-joint serial chain (axes cycling z, x, y, short links): for the "every joint is checked" regressions.
template <typename S>
Chain<S, Eigen::Dynamic> long_chain(int n, JointLimits<S> lim) {
  typename Chain<S, Eigen::Dynamic>::Joints js;
  const Vec3<S> axes[3] = {Vec3<S>::UnitZ(), Vec3<S>::UnitX(), Vec3<S>::UnitY()};
  for (int i = 0; i < n; ++i) js.push_back(Joint<S>::revolute(pose_xyz_rpy<S>(0, 0, 0.04, 0, 0, 0), axes[i % 3], lim));
  return Chain<S, Eigen::Dynamic>(js, pose_xyz_rpy<S>(0, 0, 0.05, 0, 0, 0));
}

// Chains over 32 joints: every joint is checked (a 40-joint slave over its speed limit on joint 35), at run-time
// and fixed size, by the slave solve and by rmrc_step's step bound and clamp.
TYPED_TEST(Cooperation, FortyJointChainReportsJoint35) {
  using S = TypeParam;
  using VecX = Eigen::Matrix<S, Eigen::Dynamic, 1>;
  const int n = 40, j = 35;
  JointLimits<S> lim{S(-3), S(3), S(2), S(10)};
  auto chain = long_chain<S>(n, lim);
  std::mt19937 rng(11);
  const VecX q = random_q(chain, rng, 0.5) * S(0.3);
  // A master that moves; the slave solved from it.
  const auto master = models::powercube6<S>();
  Eigen::Matrix<S, 6, 1> qm, qdm;
  qm << S(0.1), S(0.3), S(-0.8), S(0.2), S(0.9), S(0.1);
  qdm << S(0.2), S(-0.1), S(0.1), S(0.3), S(0.2), S(-0.2);
  Grasp<S> g;
  const Pose<S> base = forward_kinematics(master, qm) * forward_kinematics(chain, q).inverse();
  // Joint 35 gets a speed limit the min-norm solution must exceed.
  const CooperativePair<S, 6, Eigen::Dynamic> free_pair(master, chain, base);
  const auto v_free = slave_velocity(free_pair, ArmState(qm, qdm), ArmState(q), g);
  ASSERT_TRUE(usable(v_free.status)) << to_string(v_free.status);
  ASSERT_TRUE(v_free.limits.none());
  ASSERT_GT(std::abs(v_free.qdot(j)), S(1e-4));
  auto js = chain.joints();
  JointLimits<S> slow = lim;
  slow.velocity = std::abs(v_free.qdot(j)) / S(2);
  js[j] = Joint<S>::revolute(js[j].origin(), js[j].axis(), slow);
  const Chain<S, Eigen::Dynamic> limited(js, chain.tool());
  const CooperativePair<S, 6, Eigen::Dynamic> pair(master, limited, base);
  const auto v = slave_velocity(pair, ArmState(qm, qdm), ArmState(q), g);
  EXPECT_EQ(v.status, v_free.status);
  EXPECT_FALSE(v.ok());
  EXPECT_EQ(v.limits.size(), n);
  EXPECT_EQ(v.limits.count(), 1);
  EXPECT_EQ(v.limits.first(), j);
  EXPECT_TRUE(v.limits.has(j, Limit::velocity));
  // The same chain at a fixed size of 40 joints (the J J^T fast path) flags the same joint and agrees with the
  // run-time-sized solve.
  if constexpr (std::is_same_v<S, double>) {
    typename Chain<S, 40>::Joints jf{};
    for (int i = 0; i < n; ++i) jf[static_cast<std::size_t>(i)] = js[i];
    const CooperativePair<S, 6, 40> fixed_pair(master, Chain<S, 40>(jf, chain.tool()), base);
    const Eigen::Matrix<S, 40, 1> qf = q;
    const auto vf = slave_velocity(fixed_pair, ArmState(qm, qdm), ArmState(qf), g);
    EXPECT_EQ(vf.status, v.status);
    EXPECT_EQ(vf.limits.count(), 1);
    EXPECT_EQ(vf.limits.first(), j);
    EXPECT_TRUE(vf.limits.has(j, Limit::velocity));
    EXPECT_FALSE(vf.ok());
    EXPECT_LT((vf.qdot - v.qdot).norm(), 1e-12 * (1 + v.qdot.norm()));
  }
  // rmrc_step: the speed-limit step bound and the position clamp both name joint 35.
  const Eigen::Matrix<S, 6, Eigen::Dynamic> J = jacobian(limited, q);
  const Vec6<S> push = S(0.02) * J.col(j);  // min-norm step has a positive component on joint 35
  RmrcOptions<S> ro;
  ro.period = S(0.01);
  ro.max_joint_step = S(1);
  const auto b = rmrc_step(limited, q, push, ro);
  EXPECT_TRUE(b.limits.has(j, Limit::velocity)) << to_string(b.limits[j]);
  EXPECT_LE(std::abs(b.dq(j)), slow.velocity * ro.period * (S(1) + S(1e-4)));
  js[j] = Joint<S>::revolute(js[j].origin(), js[j].axis(), JointLimits<S>{S(-3), q(j), S(2), S(10)});
  const Chain<S, Eigen::Dynamic> at_upper(js, chain.tool());
  const auto c = rmrc_step(at_upper, q, push);
  EXPECT_TRUE(c.limits.has(j, Limit::position)) << to_string(c.limits[j]);
  EXPECT_FALSE(c.ok());
  EXPECT_LE(c.q_next(j), q(j));
}

// For a 7-DOF slave, slave_acceleration was not the time derivative of slave_velocity's minimum-norm solution
// (median 7-9 % off, all in the null space). Integrating qddot for 1 s at 1 ms (RK4) from qdot(0) must reproduce
// slave_velocity at 1 s, and the chain must stay closed.
TEST(CooperationRedundant, AccelerationIntegratesToTheVelocitySolution) {
  using S = double;
  using V7 = Eigen::Matrix<S, 7, 1>;
  const auto sc = scenario_6<S>();
  V7 q1_0;
  q1_0 << 0.3, 0.6, -0.4, -1.4, 0.5, 0.8, -0.2;
  const auto pair = closed_pair(models::powercube6<S>(), arm_7r<S>(), sc, q1_0);
  CooperationOptions<S> o;
  o.check_limits = false;
  auto accel = [&](S t, const V7& q, const V7& qd) {
    const auto a = slave_acceleration(pair, ArmState(sc.q(t), sc.qd(t), sc.qdd(t)), ArmState(q, qd), sc.grasp(t), o);
    EXPECT_EQ(a.status, Status::ok) << "t " << t;
    return V7(a.qddot);
  };
  V7 q = q1_0;
  V7 qd = slave_velocity(pair, ArmState(sc.q(0), sc.qd(0)), ArmState(q), sc.grasp(0), o).qdot;
  const S dt = 1e-3;
  S worst_residual = 0;
  for (int k = 0; k < 1000; ++k) {
    const S t = k * dt;
    const V7 k1v = qd, k1a = accel(t, q, qd);
    const V7 k2v = qd + 0.5 * dt * k1a, k2a = accel(t + 0.5 * dt, q + 0.5 * dt * k1v, k2v);
    const V7 k3v = qd + 0.5 * dt * k2a, k3a = accel(t + 0.5 * dt, q + 0.5 * dt * k2v, k3v);
    const V7 k4v = qd + dt * k3a, k4a = accel(t + dt, q + dt * k3v, k4v);
    q += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    qd += dt / 6 * (k1a + 2 * k2a + 2 * k3a + k4a);
    worst_residual = std::max(worst_residual,
                              constraint_residual(pair, ArmState(sc.q(t + dt)), ArmState(q), sc.grasp(t + dt)).norm());
  }
  const auto v1 = slave_velocity(pair, ArmState(sc.q(1.0), sc.qd(1.0)), ArmState(q), sc.grasp(1.0), o);
  ASSERT_EQ(v1.status, Status::ok);
  const S rel = (qd - v1.qdot).norm() / v1.qdot.norm();
  std::printf("[ redundant ] integrated qdot vs slave_velocity at 1 s: %.3g relative; max residual %.3g\n", rel,
              worst_residual);
  EXPECT_LT(rel, 1e-3);
  EXPECT_LT(worst_residual, 1e-6);
}

// inverse_kinematics never returned with IkOptions::initial_damping = 0 once a step was rejected (mu *= 10 of 0).
TYPED_TEST(Cooperation, IkWithZeroInitialDampingTerminates) {
  using S = TypeParam;
  const auto arm = skew_6r<S>();
  IkOptions<S> o;
  o.initial_damping = S(0);
  o.max_iterations = 200;
  ASSERT_TRUE(o.valid());
  std::mt19937 rng(3);
  int finished = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const auto q_goal = random_q(arm, rng);
    const auto seed = random_q(arm, rng);  // far seeds: Gauss-Newton steps get rejected
    const auto r = inverse_kinematics(arm, seed, forward_kinematics(arm, q_goal), o);
    EXPECT_LE(r.diagnostics.iterations, o.max_total_iterations);
    EXPECT_TRUE(detail::all_finite(r.q));
    ++finished;
  }
  EXPECT_EQ(finished, 50);
}

// ---- Statuses at option bounds --------------------------------------------------------------------------------------

/// A 6R whose Jacobian is exactly rank-deficient at q = 0 (two parallel coincident axes: joints 3 and 5 about z
/// through the same point). With both thresholds 0 (valid options), the rank-deficient solve returns a
/// pseudo-inverse that does not solve J qdot = b, yet says ok ("exact solution (to rounding)").
TEST(CooperationStatus, OkWithZeroThresholdsOnAnExactlySingularJacobianMeansSolved) {
  using S = double;
  const auto pair = models::powercube_cell<S>();
  Eigen::Matrix<S, 6, 1> qm, qs;
  qm << 0.1, 0.3, -0.8, 0.2, 0.9, 0.1;
  qs << -0.2, 0.4, -0.9, 0.3, 0.0, 0.2;  // PowerCube wrist exactly straight: q5 = 0, J exactly rank 5
  const Eigen::Matrix<S, 6, 1> qdm = Eigen::Matrix<S, 6, 1>::Constant(0.1);
  Grasp<S> g;
  g.r = Vec3<S>(0, 0, 0.05);
  g.theta_dot = 0.3;
  CooperationOptions<S> o;
  o.damping.damping_threshold = 0;
  o.damping.singular_threshold = 0;
  ASSERT_TRUE(o.valid());
  const auto v = slave_velocity(pair, ArmState(qm, qdm), ArmState(qs), g, o);
  std::printf("[ review ] zero thresholds, exact singularity: status %s sigma_min %.3g residual %.3g\n",
              to_string(v.status), v.diagnostics.min_singular_value, v.diagnostics.residual_norm);
  if (v.status == Status::ok) {
    EXPECT_LT(v.diagnostics.residual_norm, 1e-9) << "ok although J qdot != b";
  }
}

/// max_damping has no upper bound in DampingOptions::valid(): with max_damping = 1e200 (finite, valid) a slave just
/// under damping_threshold (well above singular_threshold) gets lambda^2 = inf, qdot = 0, and the status "damped"
/// (usable: "a damped, slightly inexact solution") while the residual is the whole demanded twist.
TEST(CooperationStatus, MaxDampingAbove1e3IsRefused) {
  using S = double;
  const auto pair = models::powercube_cell<S>();
  Eigen::Matrix<S, 6, 1> qm, qs;
  qm << 0.1, 0.3, -0.8, 0.2, 0.9, 0.1;
  qs << -0.2, 0.4, -0.9, 0.3, 0.03, 0.2;  // wrist near straight: sigma_min between the thresholds
  const Eigen::Matrix<S, 6, 1> qdm = Eigen::Matrix<S, 6, 1>::Constant(0.1);
  Grasp<S> g;
  CooperationOptions<S> o;
  o.damping.max_damping = 1e200;  // beyond DampingOptions::max_damping_bound: refused
  EXPECT_FALSE(o.valid());
  EXPECT_EQ(slave_velocity(pair, ArmState(qm, qdm), ArmState(qs), g, o).status, Status::invalid_input);
  o.damping.max_damping = DampingOptions<S>::max_damping_bound;  // the largest valid value
  ASSERT_TRUE(o.valid());
  const auto v = slave_velocity(pair, ArmState(qm, qdm), ArmState(qs), g, o);
  std::printf("[ review ] max_damping 1e200: status %s sigma_min %.3g |qdot| %.3g residual %.3g\n", to_string(v.status),
              v.diagnostics.min_singular_value, v.qdot.norm(), v.diagnostics.residual_norm);
  if (usable(v.status)) {
    // the demanded twist is ~0.1 m/s / rad/s: a usable answer should remove most of it
    const auto v_default = slave_velocity(pair, ArmState(qm, qdm), ArmState(qs), g);
    EXPECT_GT(v.qdot.norm(), 0.1 * v_default.qdot.norm())
        << "usable status for a (near) zero answer; default options give |qdot| " << v_default.qdot.norm();
  }
}

}  // namespace
}  // namespace test
}  // namespace coopkin
