// SPDX-License-Identifier: BSD-3-Clause
// Honest closure: every rate solve (slave_velocity, slave_acceleration, slave_rates, dual_task_rates) reports how
// far the configuration it was given is from closing the chain, measured here independently (forward kinematics
// and Eigen's AngleAxis), and a result on a chain open by more than options.closure_tolerance is not ok(), whatever
// its status. The tolerance at its bounds (0, negative, NaN, infinity).
#include <cmath>
#include <limits>

#include "coopkin/coopkin.hpp"
#include "robots.hpp"
#include "support.hpp"

namespace coopkin {
namespace test {
namespace {

template <typename S>
class Closure : public ::testing::Test {};
TYPED_TEST_SUITE(Closure, Scalars, ScalarName);

/// |p_target - p1| and the angle between R_target and R1, from FK and AngleAxis (not from the library's closure).
template <typename S, int NM, int NS>
void reference_closure(const CooperativePair<S, NM, NS>& pair, const Eigen::Matrix<S, NM, 1>& qm,
                       const Eigen::Matrix<S, NS, 1>& qs, const Grasp<S>& g, double& dp, double& dr) {
  const Pose<double> T2 = forward_kinematics(pair.master(), qm).template cast<double>();
  const Pose<double> T1 =
      pair.slave_base().template cast<double>() * forward_kinematics(pair.slave(), qs).template cast<double>();
  Pose<double> G = Pose<double>::Identity();
  G.linear() = g.rotation().template cast<double>();
  G.translation() = g.r.template cast<double>();
  const Pose<double> target = T2 * G;
  dp = (target.translation() - T1.translation()).norm();
  dr = Eigen::AngleAxisd(Eigen::Matrix3d(target.linear() * T1.linear().transpose())).angle();
}

/// The PowerCube cell closed at (qm, qs), then the slave moved by `open` rad on every joint.
template <typename S>
struct OpenedCell {
  CooperativePair<S, 6, 6> pair = models::powercube_cell<S>();
  Eigen::Matrix<S, 6, 1> qm, qs_closed, qs;
  Grasp<S> grasp;
  explicit OpenedCell(S open) {
    qm << S(0.1), S(0.3), S(-0.8), S(0.2), S(0.9), S(0.1);
    qs_closed << S(-0.2), S(0.4), S(-0.9), S(0.3), S(0.7), S(0.2);
    grasp = closing_grasp(pair, ArmState(qm), ArmState(qs_closed));
    grasp.theta_dot = S(0.2);
    qs = qs_closed + Eigen::Matrix<S, 6, 1>::Constant(open);
  }
};

TYPED_TEST(Closure, EveryRateSolveReportsTheClosureOfItsConfiguration) {
  using S = TypeParam;
  const double tol_p = std::is_same<S, float>::value ? 2e-6 : 1e-14;  // [m] against the double reference
  const double tol_r = std::is_same<S, float>::value ? 2e-3 : 1e-9;   // [rad] (acos of a float near 1 is coarse)
  const Eigen::Matrix<S, 6, 1> qd = Eigen::Matrix<S, 6, 1>::Constant(S(0.1));
  for (const double open : {0.0, 1e-5, 1e-4, 3e-3, 0.05, 0.5}) {
    const OpenedCell<S> c{S(open)};
    double dp = 0, dr = 0;
    reference_closure(c.pair, c.qm, c.qs, c.grasp, dp, dr);
    const ArmState<S, 6> master{c.qm, qd, qd};
    const ArmState<S, 6> slave{c.qs, qd, qd};
    const auto v = slave_velocity(c.pair, ArmState(c.qm, qd), ArmState(c.qs), c.grasp);
    const auto a = slave_acceleration(c.pair, master, slave, c.grasp);
    const auto r = slave_rates(c.pair, master, slave, c.grasp);
    const CooperationOptions<S> o;
    const bool expect_closed = dp <= double(o.closure_tolerance.position) && dr <= double(o.closure_tolerance.rotation);
    for (const Diagnostics<S>* d : {&v.diagnostics, &a.diagnostics, &r.diagnostics}) {
      EXPECT_NEAR(double(d->closure_position), dp, tol_p * (1 + dp)) << "open " << open;
      EXPECT_NEAR(double(d->closure_rotation), dr, tol_r) << "open " << open;
    }
    EXPECT_EQ(v.closed, expect_closed) << "open " << open << ": " << dp << " m, " << dr << " rad";
    EXPECT_EQ(a.closed, expect_closed) << "open " << open;
    EXPECT_EQ(r.closed, expect_closed) << "open " << open;
    // The status is the solve's numerical outcome and stays ok; ok() says whether the tick is valid.
    EXPECT_EQ(v.status, Status::ok) << "open " << open;
    EXPECT_EQ(r.status, Status::ok) << "open " << open;
    EXPECT_EQ(v.ok(), expect_closed && v.limits.none()) << "open " << open;
    EXPECT_EQ(a.ok(), expect_closed && a.limits.none()) << "open " << open;
    EXPECT_EQ(r.ok(), expect_closed && r.limits.none()) << "open " << open;
    if (open >= 3e-3) {
      EXPECT_FALSE(r.ok()) << "open " << open;  // the linear solve's residual is tiny; the chain is not closed
      EXPECT_LT(double(r.diagnostics.residual_norm), 1e-3);
    }
    if (open == 0.0) {
      EXPECT_TRUE(r.ok());
    }
  }
}

TYPED_TEST(Closure, ToleranceAtItsBounds) {
  using S = TypeParam;
  const S inf = std::numeric_limits<S>::infinity(), nan = std::numeric_limits<S>::quiet_NaN();
  const OpenedCell<S> closed{S(0)}, open{S(0.2)};
  const Eigen::Matrix<S, 6, 1> qd = Eigen::Matrix<S, 6, 1>::Constant(S(0.1));
  auto solve = [&](const OpenedCell<S>& c, S tp, S tr) {
    CooperationOptions<S> o;
    o.closure_tolerance.position = tp;
    o.closure_tolerance.rotation = tr;
    return slave_rates(c.pair, ArmState<S, 6>{c.qm, qd, qd}, ArmState<S, 6>{c.qs, qd, qd}, c.grasp, o);
  };
  // +infinity turns the check off.
  EXPECT_TRUE(solve(open, inf, inf).ok());
  EXPECT_TRUE(solve(open, inf, inf).closed);
  // One bound alone is enough to open it.
  EXPECT_FALSE(solve(open, inf, S(1e-3)).closed);
  EXPECT_FALSE(solve(open, S(1e-3), inf).closed);
  // Zero: only an exact zero closes (a closing grasp leaves rounding).
  const auto z = solve(closed, S(0), S(0));
  EXPECT_EQ(z.status, Status::ok);
  EXPECT_EQ(z.closed, z.diagnostics.closure_position == S(0) && z.diagnostics.closure_rotation == S(0));
  // Negative and NaN are refused, with finite outputs of the right size.
  for (const S bad : {S(-1e-9), S(-1), nan, -inf}) {
    for (int which = 0; which < 2; ++which) {
      const auto r = which == 0 ? solve(closed, bad, S(1e-3)) : solve(closed, S(1e-3), bad);
      EXPECT_EQ(r.status, Status::invalid_input) << bad;
      EXPECT_FALSE(r.closed);
      EXPECT_FALSE(r.ok());
      EXPECT_EQ(r.qdot.size(), 6);
      EXPECT_TRUE(detail::all_finite(r.qdot) && detail::all_finite(r.qddot));
    }
  }
  // Refused inputs never claim a closed chain.
  Eigen::Matrix<S, 6, 1> q_nan = closed.qs;
  q_nan(2) = nan;
  const auto rn =
      slave_rates(closed.pair, ArmState<S, 6>{closed.qm, qd, qd}, ArmState<S, 6>{q_nan, qd, qd}, closed.grasp);
  EXPECT_EQ(rn.status, Status::non_finite_input);
  EXPECT_FALSE(rn.closed);
}

// The user's case: slave_position fails (the grasp puts the slave tool out of reach), its best attempt is taken,
// and the rate solves must not call that tick valid.
TEST(ClosureUser, BestAttemptOfAFailedSlavePositionIsNotOk) {
  const auto pair = models::powercube_cell<double>();
  Eigen::Matrix<double, 6, 1> qm;
  qm << 0.1, 0.3, -0.8, 0.2, 0.9, 0.1;
  Graspd g;
  g.r = Eigen::Vector3d(0, 0, 2.5);  // 2.5 m beyond the master tool: outside the slave's reach
  IkOptions<double> ik;
  ik.max_restarts = 0;
  const auto pos = slave_position(pair, ArmState(qm), ArmState(Eigen::Matrix<double, 6, 1>::Constant(0.2)), g, ik);
  ASSERT_FALSE(pos.ok()) << to_string(pos.status);
  const Eigen::Matrix<double, 6, 1> qd = Eigen::Matrix<double, 6, 1>::Zero();
  const auto r = slave_rates(pair, ArmState<double, 6>{qm, qd, qd}, ArmState<double, 6>{pos.q, qd, qd}, g);
  EXPECT_TRUE(detail::all_finite(pos.q));
  EXPECT_FALSE(r.closed);
  EXPECT_FALSE(r.ok()) << to_string(r.status) << ", open by " << r.diagnostics.closure_position << " m";
  EXPECT_GT(r.diagnostics.closure_position, 0.1);
  const auto v = slave_velocity(pair, ArmState(qm, qd), ArmState(pos.q), g);
  EXPECT_FALSE(v.ok());
}

// The symmetric solve: the closure is the slave tool against the commanded relative pose (the grasp held).
TYPED_TEST(Closure, DualTaskRatesReportTheHeldGrasp) {
  using S = TypeParam;
  const double tol_p = std::is_same<S, float>::value ? 2e-6 : 1e-14;
  const double tol_r = std::is_same<S, float>::value ? 2e-3 : 1e-9;
  const OpenedCell<S> c0{S(0)};
  const Eigen::Matrix<S, 6, 1> qd = Eigen::Matrix<S, 6, 1>::Constant(S(0.1));
  DualTaskOptions<S> o;
  // Align so that the tools facing each other give an aligned angle near 0 (dual_task.hpp).
  o.alignment = c0.grasp.rotation().transpose();
  const DualTaskMotion<S> held =
      dual_task_motion(c0.pair, ArmState<S, 6>{c0.qm, qd, qd}, ArmState<S, 6>{c0.qs, qd, qd}, o);
  for (const double open : {0.0, 1e-4, 3e-3, 0.05}) {
    const OpenedCell<S> c{S(open)};
    const auto r = dual_task_rates(c.pair, ArmState<S, 6>{c.qm, qd, qd}, ArmState<S, 6>{c.qs, qd, qd}, held, o);
    // Reference: the commanded relative pose as a grasp (rotation offset, no spin).
    Grasp<S> g = grasp_from_tool_poses(Pose<S>::Identity(), held.relative.pose);
    double dp = 0, dr = 0;
    reference_closure(c.pair, c.qm, c.qs, g, dp, dr);
    EXPECT_NEAR(double(r.diagnostics.closure_position), dp, tol_p * (1 + dp)) << "open " << open;
    EXPECT_NEAR(double(r.diagnostics.closure_rotation), dr, tol_r) << "open " << open;
    const bool expect_closed = dp <= double(o.closure_tolerance.position) && dr <= double(o.closure_tolerance.rotation);
    EXPECT_EQ(r.closed, expect_closed) << "open " << open;
    EXPECT_TRUE(usable(r.status)) << to_string(r.status);
    EXPECT_EQ(r.ok(), expect_closed && r.master.limits.none() && r.slave.limits.none()) << "open " << open;
    if (open >= 3e-3) {
      EXPECT_FALSE(r.ok());
    }
  }
}

}  // namespace
}  // namespace test
}  // namespace coopkin
