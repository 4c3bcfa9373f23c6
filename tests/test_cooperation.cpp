// SPDX-License-Identifier: BSD-3-Clause
// The master/slave constraints (eqs 5-13), checked formula-free: the slave is solved by inverse kinematics along a
// smooth master trajectory with r and theta both changing, and its finite-difference velocity and acceleration must
// match slave_velocity and slave_acceleration. Also: integration drift, the paper's theta_dot sign, bad inputs.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <type_traits>
#include <vector>

#include "robots.hpp"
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

using namespace coopkin;
using namespace coopkin::test;

// ---- the one-tick solve (slave_rates), its ArmState and deprecated forms, and the damped inverse's fast paths -------
// (the run-time sized fast path, the spherical-wrist block inverse): each against the path it replaces.

namespace {

template <typename S, int N>
Chain<S, Eigen::Dynamic> to_dynamic(const Chain<S, N>& c) {
  std::vector<Joint<S>> j(c.joints().begin(), c.joints().end());
  return Chain<S, Eigen::Dynamic>(j, c.tool());
}

/// Largest |a - b| relative to max(1, |b|_max).
template <typename A, typename B>
double rel_diff(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  const double scale = std::max(1.0, double(b.cwiseAbs().maxCoeff()));
  return double((a - b).cwiseAbs().maxCoeff()) / scale;
}

template <typename S, int NM, int NS>
struct Case {
  ArmState<S, NM> master;
  ArmState<S, NS> slave;
  Grasp<S> grasp;
};

template <typename S, int NM, int NS>
Case<S, NM, NS> random_case(const CooperativePair<S, NM, NS>& pair, std::mt19937& rng) {
  Case<S, NM, NS> c;
  const int nm = pair.master().size(), ns = pair.slave().size();
  c.master =
      ArmState<S, NM>(random_q(pair.master(), rng), random_vec<S, NM>(nm, rng, 0.5), random_vec<S, NM>(nm, rng, 1.0));
  c.slave = ArmState<S, NS>(random_q(pair.slave(), rng), random_vec<S, NS>(ns, rng, 0.5));
  std::uniform_real_distribution<double> u(-1, 1);
  c.grasp.r = Vec3<S>(S(0.01 * u(rng)), S(0.01 * u(rng)), S(0.05 + 0.02 * u(rng)));
  c.grasp.r_dot = Vec3<S>(S(0.01 * u(rng)), S(0), S(-0.002));
  c.grasp.r_ddot = Vec3<S>(S(0.01 * u(rng)), S(0), S(0));
  c.grasp.theta = S(u(rng));
  c.grasp.theta_dot = S(3 * u(rng));
  c.grasp.theta_ddot = S(u(rng));
  return c;
}

template <typename S = double>
CooperationOptions<S> gains_on() {
  CooperationOptions<S> o;
  o.pose_gain = S(20);
  o.accel_stiffness = S(100);
  o.accel_damping = S(20);
  return o;
}

/// slave_rates returns what slave_velocity and slave_acceleration return on the same states, status, flags and
/// diagnostics included, for every case (ill-conditioned and singular ones too).
template <typename S, int NM, int NS>
void expect_rates_match_separate(const CooperativePair<S, NM, NS>& pair, const CooperationOptions<S>& opt, int cases,
                                 unsigned seed, int& non_ok_cases) {
  std::mt19937 rng(seed);
  const double tol = 8 * double(std::numeric_limits<S>::epsilon());
  for (int k = 0; k < cases; ++k) {
    const auto c = random_case(pair, rng);
    const auto r = slave_rates(pair, c.master, c.slave, c.grasp, opt);
    const auto v = slave_velocity(pair, c.master, ArmState(c.slave.q), c.grasp, opt);
    const auto a = slave_acceleration(pair, c.master, c.slave, c.grasp, opt);
    ASSERT_EQ(r.status, v.status) << k;
    ASSERT_EQ(r.status, a.status) << k;
    ASSERT_TRUE(detail::all_finite(r.qdot) && detail::all_finite(r.qddot)) << k;
    EXPECT_LE(rel_diff(r.qdot, v.qdot), tol) << k;
    EXPECT_LE(rel_diff(r.qddot, a.qddot), tol) << k;
    EXPECT_EQ(r.diagnostics.min_singular_value, v.diagnostics.min_singular_value) << k;
    EXPECT_EQ(r.diagnostics.damping, a.diagnostics.damping) << k;
    for (int i = 0; i < pair.slave().size(); ++i)
      EXPECT_EQ(r.limits[i], v.limits[i] | a.limits[i]) << k << " joint " << i;
    if (r.status != Status::ok) ++non_ok_cases;
  }
}

}  // namespace

TEST(SlaveRates, EqualsTheTwoCallsOnThePowerCubeCellAndTheCorpus) {
  int non_ok = 0;
  const auto cell = models::powercube_cell<double>();
  expect_rates_match_separate(cell, CooperationOptions<double>{}, 500, 1, non_ok);
  expect_rates_match_separate(cell, gains_on(), 500, 2, non_ok);
  expect_rates_match_separate(cell.cast<float>(), gains_on<float>(), 500, 3, non_ok);
  const Pose<double> base = pose_xyz_rpy<double>(0.9, 0.1, 0.0, 0.1, -0.2, 3.0);
  expect_rates_match_separate(CooperativePair<double, 6, 7>(robots::ur5e<double>(), robots::iiwa14<double>(), base),
                              gains_on(), 300, 4, non_ok);
  expect_rates_match_separate(CooperativePair<double, 7, 6>(robots::panda<double>(), robots::hostile6<double>(), base),
                              gains_on(), 300, 5, non_ok);
  expect_rates_match_separate(
      CooperativePair<double, 7, 7>(robots::hostile7<double>(), robots::prismatic7<double>(), base), gains_on(), 300, 6,
      non_ok);
  const CooperativePair<double, Eigen::Dynamic, Eigen::Dynamic> dyn(to_dynamic(robots::ur5e<double>()),
                                                                    to_dynamic(robots::panda<double>()), base);
  expect_rates_match_separate(dyn, gains_on(), 300, 7, non_ok);
  // Random in-limit configurations include damped and singular slaves: the comparison covered those paths too.
  EXPECT_GT(non_ok, 0);
}

TEST(SlaveRates, ArmStateSizesAndNonFiniteInputsAnswerWithAStatus) {
  const auto cell = models::powercube_cell<double>();
  const CooperativePair<double, Eigen::Dynamic, Eigen::Dynamic> dyn(to_dynamic(cell.master()), to_dynamic(cell.slave()),
                                                                    cell.slave_base());
  ArmState<double, Eigen::Dynamic> m(6), s(6);
  m.q << -0.61, 1.82, -1.13, 0.83, -0.89, -0.61;
  s.q << 0.2, 1.2, -1.5, 0.0, 0.3, 0.0;
  EXPECT_TRUE(usable(slave_rates(dyn, m, s, Graspd{}).status));
  for (int which = 0; which < 5; ++which) {  // one vector of one state too short
    ArmState<double, Eigen::Dynamic> mm = m, ss = s;
    Eigen::VectorXd* v[5] = {&mm.q, &mm.qdot, &mm.qddot, &ss.q, &ss.qdot};
    v[which]->conservativeResize(5);
    const auto r = slave_rates(dyn, mm, ss, Graspd{});
    EXPECT_EQ(r.status, Status::invalid_input) << which;
    EXPECT_EQ(r.qdot.size(), 6);
    EXPECT_EQ(r.qddot.size(), 6);
    EXPECT_TRUE(r.qdot.isZero() && r.qddot.isZero());
    EXPECT_FALSE(r.ok());
  }
  // The velocity level does not read the master's qddot nor the slave's qdot: their sizes do not matter there.
  ArmState<double, Eigen::Dynamic> m5 = m;
  m5.qddot.resize(0);
  EXPECT_TRUE(usable(slave_velocity(dyn, m5, ArmState(s.q), Graspd{}).status));
  for (int which = 0; which < 6; ++which) {
    ArmState<double, Eigen::Dynamic> mm = m, ss = s;
    Graspd g;
    const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
    switch (which) {
      case 0:
        mm.q(2) = nan;
        break;
      case 1:
        mm.qdot(0) = inf;
        break;
      case 2:
        mm.qddot(5) = nan;
        break;
      case 3:
        ss.q(1) = -inf;
        break;
      case 4:
        ss.qdot(4) = nan;
        break;
      default:
        g.theta_ddot = nan;
        break;
    }
    const auto r = slave_rates(dyn, mm, ss, g);
    EXPECT_EQ(r.status, Status::non_finite_input) << which;
    EXPECT_TRUE(r.qdot.isZero() && r.qddot.isZero()) << which;
  }
  // Huge finite rates overflow the demanded twist: invalid_input, outputs zero.
  ArmState<double, 6> mf(cell.master().size()), sf(cell.slave().size());
  mf.q = m.q;
  sf.q = s.q;
  mf.qdot.setConstant(1e300);
  const auto r = slave_rates(cell, mf, sf, Graspd{});
  EXPECT_EQ(r.status, Status::invalid_input);
  EXPECT_TRUE(r.qdot.isZero() && r.qddot.isZero());
}

/// Run-time sized chains take the same fast path as fixed-size ones: the same answers, statuses and sigma_min.
TEST(SlaveRates, DynamicChainsMatchFixedSizeOnEveryPath) {
  std::mt19937 rng(11);
  const Pose<double> base = pose_xyz_rpy<double>(0.8, -0.2, 0.1, 0.0, 0.3, 2.5);
  const CooperativePair<double, 6, 6> f6(robots::ur5e<double>(), robots::hostile6<double>(), base);
  const CooperativePair<double, 6, 7> f7(robots::ur5e<double>(), robots::iiwa14<double>(), base);
  const CooperativePair<double, Eigen::Dynamic, Eigen::Dynamic> d6(to_dynamic(f6.master()), to_dynamic(f6.slave()),
                                                                   base);
  const CooperativePair<double, Eigen::Dynamic, Eigen::Dynamic> d7(to_dynamic(f7.master()), to_dynamic(f7.slave()),
                                                                   base);
  int by_status[8] = {};
  // The same state through the fixed-size pair and its run-time sized copy.
  auto compare = [&](const auto& fixed, const auto& dynamic, const CooperationOptions<double>& opt, int k) {
    const auto c = random_case(fixed, rng);
    const ArmState<double, Eigen::Dynamic> md(c.master.q, c.master.qdot, c.master.qddot), sd(c.slave.q, c.slave.qdot);
    const auto a = slave_rates(fixed, c.master, c.slave, c.grasp, opt);
    const auto b = slave_rates(dynamic, md, sd, c.grasp, opt);
    ASSERT_EQ(a.status, b.status) << k;
    EXPECT_LE(rel_diff(b.qdot, a.qdot), 1e-13) << k;
    EXPECT_LE(rel_diff(b.qddot, a.qddot), 1e-12) << k;
    EXPECT_NEAR(a.diagnostics.min_singular_value, b.diagnostics.min_singular_value, 1e-14) << k;
    ++by_status[int(a.status)];
  };
  for (int k = 0; k < 400; ++k) {
    for (int redundant = 0; redundant < 2; ++redundant) {
      CooperationOptions<double> opt = gains_on();
      if (k % 4 == 1) opt.damping.damping_threshold = 0.3;  // pushes many cases onto the damped SVD path
      if (k % 4 == 2) opt.damping.singular_threshold = 0.2;
      if (redundant)
        compare(f7, d7, opt, k);
      else
        compare(f6, d6, opt, k);
    }
  }
  // Both fast and SVD paths ran: ok, damped and singular cases were all compared.
  EXPECT_GT(by_status[int(Status::ok)], 50);
  EXPECT_GT(by_status[int(Status::damped)], 20);
  EXPECT_GT(by_status[int(Status::singular)], 5);
}

/// The nearest-branch fast path returns what the search over all branches returns (the rule: prefer in-limit

namespace {
/// A 6-joint arm with a spherical wrist whose axes are skew to every frame axis (rpy origins, unnormalised axes):
/// the wrist joints sit at one point, their axes not orthogonal to each other.
template <typename S>
Chain<S, 6> skew_spherical_wrist(double offset) {
  const JointLimits<S> l{S(-3), S(3), S(2), S(10)};
  std::array<Joint<S>, 6> j{
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0, 0.3, 0.1, 0.2, 0.3), Vec3<S>(S(0.1), S(0.2), S(1)), l),
      Joint<S>::revolute(pose_xyz_rpy<S>(0.05, 0, 0.1, 1.2, -0.3, 0.4), Vec3<S>(S(1), S(0), S(0.3)), l),
      Joint<S>::revolute(pose_xyz_rpy<S>(0.4, 0.05, 0, -0.2, 0.5, 0.1), Vec3<S>(S(0), S(2), S(0.5)), l),
      Joint<S>::revolute(pose_xyz_rpy<S>(0.35, 0, 0.02, 0.3, 0.3, -0.6), Vec3<S>(S(0.3), S(-0.4), S(1)), l),
      // joints 4 and 5 at the same origin as joint 3 (pure rotations): all three axes through one point, unless
      // `offset` moves joint 5's origin off its own axis
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0, 0, 0.7, -0.2, 0.9), Vec3<S>(S(1), S(0.5), S(0)), l),
      Joint<S>::revolute(pose_xyz_rpy<S>(offset, 0, 0, -0.4, 0.6, 0.2), Vec3<S>(S(0), S(0.3), S(1)), l),
  };
  return Chain<S, 6>(j, pose_xyz_rpy<S>(0.02, 0.01, 0.12, 0.3, 0.2, 0.1));
}

template <typename S>
void expect_block_inverse_matches_gauss_jordan(const Chain<S, 6>& arm, unsigned seed, int cases) {
  ASSERT_TRUE(arm.has_spherical_wrist());
  std::mt19937 rng(seed);
  const double tol = std::is_same<S, double>::value ? 1e-12 : 2e-4;
  int by_status[8] = {};
  for (int k = 0; k < cases; ++k) {
    const Vec6<S> q = random_q(arm, rng, 0.0);
    const auto fj = pose_and_jacobian(arm, q);
    const Vec3<S> r = fj.pose.linear() * arm.wrist_center_in_tool();
    DampingOptions<S> opt;
    if (k % 3 == 1) opt.damping_threshold = S(0.2);
    detail::DampedInverse<S, 6> block, general;
    const Status sb = block.compute(fj.jacobian, opt, &r), sg = general.compute(fj.jacobian, opt);
    const Vec6<S> b = random_vec<S, 6>(6, rng, 1.0);
    Vec6<S> xb, xg;
    block.solve(b, xb);
    general.solve(b, xg);
    // The two paths compute the same J^-1 up to rounding (relative to the condition, sigma_min): the same status
    // except where the certified bound sits within rounding of a threshold.
    const double sigma = double(general.min_singular_value());
    if (sb != sg) {
      EXPECT_NEAR(sigma, double(opt.damping_threshold), 1e3 * tol) << k;
      continue;
    }
    ++by_status[int(sg)];
    EXPECT_NEAR(double(block.min_singular_value()), sigma, tol * (1 + sigma)) << k;
    EXPECT_LE(rel_diff(xb, xg) * std::min(1.0, sigma), tol) << k;
    // and it is J^-1: J x = b on the exact paths
    if (sg == Status::ok) {
      EXPECT_LE(rel_diff(fj.jacobian * xb, b), tol / std::min(1.0, sigma)) << k;
    }
  }
  EXPECT_GT(by_status[int(Status::ok)], cases / 4);
  EXPECT_GT(by_status[int(Status::damped)] + by_status[int(Status::singular)], 0);
}
}  // namespace

TEST(SphericalWrist, DetectedWhenTheLastThreeAxesMeet) {
  EXPECT_TRUE(models::powercube6<double>().has_spherical_wrist());
  EXPECT_TRUE(models::powercube6<float>().has_spherical_wrist());
  // PowerCube wrist centre: on the tool's z axis, L3 = 0.258 m behind the tool origin (the IK's c = p - L3 z).
  EXPECT_LE((models::powercube6<double>().wrist_center_in_tool() - Eigen::Vector3d(0, 0, -0.258)).norm(), 1e-12);
  EXPECT_TRUE(skew_spherical_wrist<double>(0.0).has_spherical_wrist());
  EXPECT_TRUE(skew_spherical_wrist<float>(0.0).has_spherical_wrist());
  EXPECT_FALSE(skew_spherical_wrist<double>(1e-3).has_spherical_wrist());  // 1 mm off: not spherical
  EXPECT_FALSE(skew_spherical_wrist<double>(1e-6).has_spherical_wrist());
  EXPECT_FALSE(robots::ur5e<double>().has_spherical_wrist());  // offset wrist
  EXPECT_FALSE(robots::hostile6<double>().has_spherical_wrist());
  EXPECT_FALSE(robots::iiwa14<double>().has_spherical_wrist());  // 7 joints: the block path is for 6
  EXPECT_FALSE(to_dynamic(skew_spherical_wrist<double>(1e-3)).has_spherical_wrist());
  EXPECT_TRUE(to_dynamic(models::powercube6<double>()).has_spherical_wrist());
  // Wrist centre really is fixed in the tool frame: FK of it is the same point for any wrist joints.
  const auto arm = skew_spherical_wrist<double>(0.0);
  std::mt19937 rng(5);
  Vec6<double> q = random_q(arm, rng, 0.0);
  const Eigen::Vector3d c0 = forward_kinematics(arm, q) * arm.wrist_center_in_tool();
  for (int k = 0; k < 20; ++k) {
    for (int i = 3; i < 6; ++i) q(i) = std::uniform_real_distribution<double>(-3, 3)(rng);
    EXPECT_LE((forward_kinematics(arm, q) * arm.wrist_center_in_tool() - c0).norm(), 1e-12);
  }
}

/// A wrist whose third axis misses the centre by less than the detection tolerance (0.4 nm in double, 4 um in
/// float) is still detected as spherical, but the block inverse drops a block that is not zero: the fast path must
/// check its answer and fall back, so that `ok` stays exact to rounding (it answered 1.5e-9 relative before).
template <typename S>
double near_spherical_wrist_residual(double offset) {
  const auto arm = skew_spherical_wrist<S>(offset);
  EXPECT_TRUE(arm.has_spherical_wrist()) << offset;
  if (!arm.has_spherical_wrist()) return 1.0;
  std::mt19937 rng(41);
  double worst = 0;
  int ok = 0;
  for (int k = 0; k < 2000; ++k) {
    const Vec6<S> q = random_q(arm, rng, 0.0);
    const auto fj = pose_and_jacobian(arm, q);
    const Vec3<S> r = fj.pose.linear() * arm.wrist_center_in_tool();
    detail::DampedInverse<S, 6> inv;
    if (inv.compute(fj.jacobian, DampingOptions<S>{}, &r) != Status::ok) continue;
    ++ok;
    const Vec6<S> b = random_vec<S, 6>(6, rng, 1.0);
    Vec6<S> x;
    inv.solve(b, x);
    worst = std::max(worst, rel_diff(fj.jacobian * x, b));
  }
  std::printf("[ spherical wrist ] %s, axis %.0e m off the centre: %d ok solves, worst |J x - b| / |b| %.1e\n",
              std::is_same<S, double>::value ? "double" : "float", offset, ok, worst);
  EXPECT_GT(ok, 1000);
  return worst;
}

TEST(SphericalWrist, NearSphericalWristIsExactToRounding) {
  // As exact as the truly spherical wrist's fast path (measured: double 2.2e-14 and 3.3e-14, float 2.2e-5 and
  // 2.4e-5), not the dropped block's 1.5e-9 (double) or 1.5e-5 (float) on top.
  const double d0 = near_spherical_wrist_residual<double>(0.0), d1 = near_spherical_wrist_residual<double>(4e-10);
  const double f0 = near_spherical_wrist_residual<float>(0.0), f1 = near_spherical_wrist_residual<float>(4e-6);
  EXPECT_LE(d0, 1e-13);
  EXPECT_LE(d1, 2 * d0);
  EXPECT_LE(f0, 1e-4);
  EXPECT_LE(f1, 2 * f0);
}

TEST(SphericalWrist, BlockInverseIsTheGeneralInverse) {
  expect_block_inverse_matches_gauss_jordan(models::powercube6<double>(), 31, 20000);
  expect_block_inverse_matches_gauss_jordan(skew_spherical_wrist<double>(0.0), 32, 20000);
  expect_block_inverse_matches_gauss_jordan(models::powercube6<float>(), 33, 5000);
  expect_block_inverse_matches_gauss_jordan(skew_spherical_wrist<float>(0.0), 34, 5000);
}

TEST(SphericalWrist, WristToleranceIgnoresRailTravelAndBaseOffset) {
  // A 5 mm wrist offset stays non-spherical however long the chain's prismatic rail or however far its base.
  for (double travel : {1.0, 1e9}) {
    const JointLimits<double> rail{-travel, travel, 1.0, 1.0};
    const auto arm = skew_spherical_wrist<double>(5e-3);
    std::array<Joint<double>, 6> j;
    for (int i = 0; i < 6; ++i) j[std::size_t(i)] = arm.joint(i);
    j[0] = Joint<double>::prismatic(pose_xyz_rpy<double>(1e6, 0, 0, 0, 0, 0), Vec3<double>(0, 0, 1), rail);
    const Chain<double, 6> c(j, arm.tool());
    EXPECT_FALSE(c.has_spherical_wrist()) << travel;
  }
}

// The 0.2 vector forms (deprecated in 0.3, kept for one release) still check sizes before they bind fixed-size
// views: a state built from vectors cannot have the wrong size, a row of vectors can.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
TEST(DeprecatedForms, WrongSizedVectorsOnAFixedSizePairAreInvalidInput) {
  const auto cell = models::powercube_cell<double>();
  for (int n : {0, 5, 7}) {
    const Eigen::VectorXd bad = Eigen::VectorXd::Zero(n), good = Eigen::VectorXd::Zero(6);
    const auto v = slave_velocity(cell, bad, good, good, Graspd{});
    EXPECT_EQ(v.status, Status::invalid_input) << n;
    EXPECT_EQ(v.qdot.size(), 6);
    const auto a = slave_acceleration(cell, good, good, good, good, bad, Graspd{});
    EXPECT_EQ(a.status, Status::invalid_input) << n;
    EXPECT_TRUE(a.qddot.isZero());
  }
}

TEST(DeprecatedForms, AnswerAsTheirReplacements) {
  const auto cell = models::powercube_cell<double>();
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  Vector6d qm, qs, qd = Vector6d::Constant(0.1), qdd = Vector6d::Constant(-0.2);
  qm << -0.61, 1.82, -1.13, 0.83, -0.89, -0.61;
  qs << 0.33, 1.29, -0.59, -0.49, -0.76, 0.37;
  const ArmState<double, 6> m(qm, qd, qdd), s(qs, qd);
  const Graspd g = closing_grasp(cell, m, s);
  EXPECT_EQ(closing_grasp(cell, qm, qs).r, g.r);
  EXPECT_EQ(constraint_residual(cell, qm, qs, g), constraint_residual(cell, m, s, g));
  EXPECT_TRUE(slave_target(cell, qm, g).isApprox(slave_target(cell, m, g), 0.0));
  EXPECT_EQ(slave_velocity(cell, qm, qd, qs, g).qdot, slave_velocity(cell, m, s, g).qdot);
  EXPECT_EQ(slave_velocity(cell, m, qs, g).qdot, slave_velocity(cell, m, s, g).qdot);
  EXPECT_EQ(slave_acceleration(cell, qm, qd, qdd, qs, qd, g).qddot, slave_acceleration(cell, m, s, g).qddot);
  const Vector6d z = Vector6d::Constant(0.01);
  const CooperationOptions<double> o{};
  EXPECT_EQ(slave_rates(cell, m, s, g, o, z, z).qddot, slave_rates(cell, m, s, g, z, z, o).qddot);
  EXPECT_EQ(slave_velocity(cell, m, qs, g, o, z).qdot, slave_velocity(cell, m, s, g, z, o).qdot);
  EXPECT_EQ(slave_position(cell, qm, g, qs).q, slave_position(cell, m, s, g).q);
  EXPECT_EQ(slave_time_scaling(cell, m, qs, g, 0.5).max_scale, slave_time_scaling(cell, m, s, g, 0.5).max_scale);
  EXPECT_EQ(inverse_kinematics(cell.slave(), slave_target(cell, m, g), qs).q,
            inverse_kinematics(cell.slave(), qs, slave_target(cell, m, g)).q);
  DualTaskOptions<double> dopt;
  dopt.alignment = g.rotation().transpose();
  const DualTaskMotion<double> cmd = dual_task_motion(cell, m, s, dopt);
  EXPECT_EQ(dual_task_motion(cell, m, s, dopt.alignment).relative.twist, cmd.relative.twist);
  EXPECT_EQ(dual_task_jacobian(cell, qm, qs, dopt.alignment), dual_task_jacobian(cell, m, s, dopt));
  EXPECT_EQ(dual_task_time_scaling(cell, qm, qs, cmd, 0.5, dopt).max_scale,
            dual_task_time_scaling(cell, m, s, cmd, 0.5, dopt).max_scale);
  const SlaveRates<double, 6> renamed = slave_rates(cell, m, s, g);  // the old names are aliases
  EXPECT_EQ(renamed.qdot, slave_rates(cell, m, s, g).qdot);
  // The 0.2 forms took an alignment expression (not deduced): they still do.
  EXPECT_EQ(dual_task_motion(cell, m, s, dopt.alignment.transpose().transpose()).relative.twist, cmd.relative.twist);
  EXPECT_EQ(dual_task_jacobian(cell, qm, qs, Eigen::Matrix3d::Identity()), dual_task_jacobian(cell, m, s));
}
#pragma GCC diagnostic pop

// Braced default options stay unambiguous beside the z and the deprecated overloads (a review found them ambiguous).
TEST(CallingConvention, BracedOptionsAreTheOptions) {
  const auto cell = models::powercube_cell<double>();
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  Vector6d qm, qs;
  qm << -0.61, 1.82, -1.13, 0.83, -0.89, -0.61;
  qs << 0.33, 1.29, -0.59, -0.49, -0.76, 0.37;
  const ArmState m(qm, Vector6d::Constant(0.1)), s(qs);
  static_assert(std::is_same_v<decltype(m), const ArmState<double, 6>>, "ArmState(q, qdot) deduces from q");
  const Graspd g = closing_grasp(cell, m, s);
  EXPECT_EQ(slave_velocity(cell, m, s, g, {}).qdot, slave_velocity(cell, m, s, g).qdot);
  EXPECT_EQ(slave_rates(cell, m, s, g, {}).qddot, slave_rates(cell, m, s, g).qddot);
  EXPECT_EQ(dual_task_motion(cell, m, s, {}).absolute.twist, dual_task_motion(cell, m, s).absolute.twist);
  EXPECT_EQ(slave_position(cell, m, s, g, {}).q, slave_position(cell, m, s, g).q);
  SlaveSolver<double, 6, 6> solver(cell);
  EXPECT_EQ(solver.velocity(m, s, g, {}).qdot, slave_velocity(cell, m, s, g).qdot);
}

TEST(SlaveRates, RedundantFastPathOnlyWhereItIsAccurate) {
  // kappa^2 eps decides: float redundant slaves, and double ones at large link scales, must not answer ok with an
  // inaccurate solution. Relative residual ||J qdot - b|| / (||J|| ||qdot||) of every ok answer.
  std::mt19937 rng(71);
  auto check = [&](auto scalar_tag, double tol) {
    using S = decltype(scalar_tag);
    const auto slave = to_dynamic(robots::iiwa14<S>());
    const CooperativePair<S, Eigen::Dynamic, Eigen::Dynamic> pair(to_dynamic(robots::ur5e<S>()), slave,
                                                                  pose_xyz_rpy<S>(0.9, 0.1, 0, 0, 0, 3.0));
    double worst = 0;
    int ok = 0;
    for (int k = 0; k < 2000; ++k) {
      const auto c = random_case(pair, rng);
      const auto r = slave_velocity(pair, c.master, ArmState(c.slave.q), c.grasp);
      if (r.status != Status::ok) continue;
      ++ok;
      const double scale = double(jacobian(pair.slave(), c.slave.q).norm() * r.qdot.norm());
      if (scale > 0) worst = std::max(worst, double(r.diagnostics.residual_norm) / scale);
    }
    EXPECT_GT(ok, 500);
    EXPECT_LE(worst, tol);
  };
  check(double(0), 1e-10);
  check(float(0), 2e-5);
}
