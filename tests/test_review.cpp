// SPDX-License-Identifier: BSD-3-Clause
// Hostile review of issue 11 (branch review): probes written against an independent reference (a naive FK from the
// raw joint parameters in long double, central differences of it, or an independent solve). A failing test here
// is a finding of the review report; the passing ones document what held up.
#include <chrono>
#include <climits>
#include <cstdio>
#include <vector>

#include "robots.hpp"
#include "support.hpp"

namespace coopkin {
namespace test {
namespace {

using LD = long double;
using M4 = Eigen::Matrix<LD, 4, 4>;
using V3L = Eigen::Matrix<LD, 3, 1>;

/// Raw joint description, independent of coopkin's Joint (no normalisation, no snapping on our side).
struct RawJoint {
  bool prismatic;
  double xyz[3];
  double rpy[3];
  double axis[3];
  JointLimits<double> lim;
};

M4 rpy_xyz(const double xyz[3], const double rpy[3]) {
  using AA = Eigen::AngleAxis<LD>;
  M4 T = M4::Identity();
  T.topLeftCorner<3, 3>() = (AA(rpy[2], V3L::UnitZ()) * AA(rpy[1], V3L::UnitY()) * AA(rpy[0], V3L::UnitX()))
                                .toRotationMatrix();
  T.topRightCorner<3, 1>() = V3L(xyz[0], xyz[1], xyz[2]);
  return T;
}

/// Naive FK: product of 4x4 transforms, the axis normalised here in long double.
M4 naive_fk(const std::vector<RawJoint>& js, const Eigen::VectorXd& q, const M4& tool) {
  M4 T = M4::Identity();
  for (std::size_t i = 0; i < js.size(); ++i) {
    const RawJoint& j = js[i];
    T = T * rpy_xyz(j.xyz, j.rpy);
    V3L a(j.axis[0], j.axis[1], j.axis[2]);
    a /= a.norm();
    M4 M = M4::Identity();
    if (j.prismatic)
      M.topRightCorner<3, 1>() = a * LD(q(static_cast<int>(i)));
    else
      M.topLeftCorner<3, 3>() = Eigen::AngleAxis<LD>(LD(q(static_cast<int>(i))), a).toRotationMatrix();
    T = T * M;
  }
  return T * tool;
}

template <int N>
Chain<double, N> build(const std::vector<RawJoint>& js, const Pose<double>& tool) {
  typename Chain<double, N>::Joints out{};
  if constexpr (N == Eigen::Dynamic) out.resize(js.size());
  for (std::size_t i = 0; i < js.size(); ++i) {
    const RawJoint& j = js[i];
    const Pose<double> o = make_pose<double>(Eigen::Vector3d(j.xyz[0], j.xyz[1], j.xyz[2]),
                                             Eigen::Vector3d(j.rpy[0], j.rpy[1], j.rpy[2]));
    const Eigen::Vector3d a(j.axis[0], j.axis[1], j.axis[2]);
    out[i] = j.prismatic ? Joint<double>::prismatic(o, a, j.lim) : Joint<double>::revolute(o, a, j.lim);
  }
  return Chain<double, N>(out, tool);
}

/// Max error of FK position/rotation against the naive FK, and of the Jacobian against central differences of it.
template <int N>
void compare_with_naive(const std::vector<RawJoint>& js, const Pose<double>& tool, const char* name, double tol_fk,
                        double tol_j) {
  const auto chain = build<N>(js, tool);
  ASSERT_TRUE(chain.valid()) << name;
  M4 toolL = M4::Identity();
  toolL.topLeftCorner<3, 3>() = tool.linear().cast<LD>();
  toolL.topRightCorner<3, 1>() = tool.translation().cast<LD>();
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-2.5, 2.5);
  double worst_fk = 0, worst_j = 0;
  const int n = static_cast<int>(js.size());
  for (int trial = 0; trial < 100; ++trial) {
    Eigen::VectorXd q(n);
    for (int i = 0; i < n; ++i) q(i) = js[static_cast<std::size_t>(i)].prismatic ? 0.1 * u(rng) : u(rng);
    const Eigen::Matrix<double, N, 1> qn = q;
    const Pose<double> T = forward_kinematics(chain, qn);
    const M4 R = naive_fk(js, q, toolL);
    const double efk = std::max((T.translation().cast<LD>() - R.topRightCorner<3, 1>()).cwiseAbs().maxCoeff(),
                                (T.linear().cast<LD>() - R.topLeftCorner<3, 3>()).cwiseAbs().maxCoeff());
    worst_fk = std::max(worst_fk, efk);
    // Jacobian by central differences of the naive FK in long double (h = 1e-7: error ~1e-13).
    const Eigen::Matrix<double, 6, N> J = jacobian(chain, qn);
    const LD h = 1e-7L;
    for (int i = 0; i < n; ++i) {
      Eigen::VectorXd qp = q, qm = q;
      qp(i) += static_cast<double>(h);
      qm(i) -= static_cast<double>(h);
      const LD hh = LD(qp(i)) - LD(qm(i));
      const M4 Tp = naive_fk(js, qp, toolL), Tm = naive_fk(js, qm, toolL);
      const V3L v = (Tp.topRightCorner<3, 1>() - Tm.topRightCorner<3, 1>()) / hh;
      const Eigen::Matrix<LD, 3, 3> Rd = (Tp.topLeftCorner<3, 3>() - Tm.topLeftCorner<3, 3>()) / hh;
      const Eigen::Matrix<LD, 3, 3> W = Rd * R.topLeftCorner<3, 3>().transpose();
      const V3L w(W(2, 1), W(0, 2), W(1, 0));
      const double ej = std::max((J.col(i).template head<3>().template cast<LD>() - v).cwiseAbs().maxCoeff(),
                                 (J.col(i).template tail<3>().template cast<LD>() - w).cwiseAbs().maxCoeff());
      worst_j = std::max(worst_j, ej);
    }
  }
  std::printf("[ review ] %-28s N=%s  FK %.3g  J %.3g\n", name, N == Eigen::Dynamic ? "X" : "fixed", worst_fk,
              worst_j);
  EXPECT_LT(worst_fk, tol_fk) << name;
  EXPECT_LT(worst_j, tol_j) << name;
}

const double kPi = 3.141592653589793;
const JointLimits<double> kFree{};

// ---- Kinematics against an independent FK, on robots not in the corpus --------------------------------------------

TEST(ReviewKinematics, AxesAtTheSnapToleranceAndFlippedRpyMatchNaiveFk) {
  // axes right at / just beyond the coordinate snap tolerance (1e-15), rpy (pi, 0, pi), tiny and negative axes.
  const std::vector<RawJoint> js = {
      {false, {0, 0, 0.1}, {kPi, 0, kPi}, {1, 1e-17, 0}, kFree},
      {false, {0.2, 0, 0}, {0, 0, 0}, {1, 1e-15, 0}, kFree},
      {false, {0, 0.2, 0}, {kPi, 0, kPi}, {1, 2e-15, 1e-16}, kFree},
      {false, {0, 0, 0}, {0, 0, 0}, {-1e-300, 0, -3e-300}, kFree},  // denormal-ish tiny skew axis
      {false, {0.1, 0, 0.1}, {kPi / 2, -kPi / 2, kPi}, {0, -1, 1e-9}, kFree},
      {false, {0, 0, 0.05}, {0, 0, 0}, {1e200, -1e200, 3e199}, kFree},  // huge axis
  };
  const Pose<double> tool = make_pose<double>(Eigen::Vector3d(0.01, 0.02, 0.1), Eigen::Vector3d(kPi, 0, kPi));
  compare_with_naive<6>(js, tool, "snap-edge axes, rpy(pi,0,pi)", 1e-13, 1e-8);
  compare_with_naive<Eigen::Dynamic>(js, tool, "snap-edge axes, rpy(pi,0,pi)", 1e-13, 1e-8);
}

TEST(ReviewKinematics, AllPrismaticWristAndZeroLengthLinksMatchNaiveFk) {
  const std::vector<RawJoint> js = {
      {false, {0, 0, 0}, {0, 0, 0}, {0, 0, 1}, kFree},          // zero-length link
      {false, {0, 0, 0}, {0, 0, 0}, {0, 1, 0}, kFree},          // zero-length link again
      {false, {0.4, 0, 0}, {0, 0.3, 0}, {0, 1, 0}, kFree},
      {true, {0, 0, 0}, {0, 0, 0}, {1, 0, 0}, kFree},           // prismatic wrist
      {true, {0, 0, 0}, {0.2, 0, 0}, {0.3, 0.4, 0.5}, kFree},   // skew prismatic, zero-length
      {true, {0, 0, 0}, {0, 0, 0}, {0, 0, -1}, kFree},
  };
  const Pose<double> tool = Pose<double>::Identity();
  compare_with_naive<6>(js, tool, "prismatic wrist, 0-length", 1e-13, 1e-8);
  compare_with_naive<Eigen::Dynamic>(js, tool, "prismatic wrist, 0-length", 1e-13, 1e-8);
}

// ---- Redundant slave: slave_acceleration = d/dt slave_velocity, checked by differencing slave_velocity ------------

/// d/dt of slave_velocity along the closed-chain motion, by central differences of slave_velocity itself: master at
/// q2 + t q2dot + t^2/2 q2ddot, slave at q1 + t q1dot + t^2/2 q1ddot (second order, so that the difference of the
/// velocity solution is exact to O(h^2)). Compare with slave_acceleration's q1ddot.
template <typename S, int NM, int NS>
double acceleration_vs_velocity_derivative(const CooperativePair<S, NM, NS>& pair,
                                           const Eigen::Matrix<S, NM, 1>& q2, const Eigen::Matrix<S, NM, 1>& qd2,
                                           const Eigen::Matrix<S, NM, 1>& qdd2, const Eigen::Matrix<S, NS, 1>& q1,
                                           const Grasp<S>& g) {
  CooperationOptions<S> o;
  o.check_limits = false;
  const auto v0 = slave_velocity(pair, ArmState(q2, qd2), ArmState(q1), g, o);
  const auto a = slave_acceleration(pair, ArmState(q2, qd2, qdd2), ArmState(q1, v0.qdot), g, o);
  if (v0.status != Status::ok || a.status != Status::ok) return -1;  // damped: not the exact derivative
  const S h = S(1e-5);
  auto vel_at = [&](S t) {
    Grasp<S> gt = g;  // constant grasp rates: r, theta move along
    gt.r = g.r + t * g.r_dot;
    gt.theta = g.theta + t * g.theta_dot;
    const Eigen::Matrix<S, NM, 1> q2t = q2 + t * qd2 + S(0.5) * t * t * qdd2;
    const Eigen::Matrix<S, NM, 1> qd2t = qd2 + t * qdd2;
    const Eigen::Matrix<S, NS, 1> q1t = q1 + t * v0.qdot + S(0.5) * t * t * a.qddot;
    return Eigen::Matrix<S, NS, 1>(slave_velocity(pair, ArmState(q2t, qd2t), ArmState(q1t), gt, o).qdot);
  };
  const Eigen::Matrix<S, NS, 1> fd = (vel_at(h) - vel_at(-h)) / (S(2) * h);
  return (fd - a.qddot).norm() / fd.norm();
}

TEST(ReviewRedundant, AccelerationIsDerivativeOfVelocityForCorpusSlaves) {
  using S = double;
  const auto master = models::powercube6<S>();
  Eigen::Matrix<S, 6, 1> q2, qd2, qdd2;
  q2 << 0.1, 0.3, -0.8, 0.2, 0.9, 0.1;
  qd2 << 0.2, -0.1, 0.15, 0.3, 0.2, -0.2;
  qdd2 << 0.5, 0.1, -0.3, 0.2, -0.4, 0.3;
  Grasp<S> g;
  g.r = Vec3<S>(0.01, -0.02, 0.08);
  g.r_dot = Vec3<S>(0.01, 0.02, -0.03);
  g.theta = 0.3;
  g.theta_dot = 0.4;
  auto run = [&](auto slave, const char* name) {
    using C = decltype(slave);
    constexpr int NS = C::joints_at_compile_time;
    std::mt19937 rng(5);
    double worst = 0, worst_x = 0;
    int used = 0;
    for (int trial = 0; trial < 40; ++trial) {
      const Eigen::Matrix<S, NS, 1> q1 = random_q(slave, rng, 0.2);
      Pose<S> grip = Pose<S>::Identity();
      grip.linear() = relative_rotation(g.theta);
      grip.translation() = g.r;
      const Pose<S> base = forward_kinematics(master, q2) * grip * forward_kinematics(slave, q1).inverse();
      const CooperativePair<S, 6, NS> pair(master, slave, base);
      const double e = acceleration_vs_velocity_derivative(pair, q2, qd2, qdd2, q1, g);
      if (e < 0) continue;
      ++used;
      worst = std::max(worst, e);
      // the same through Eigen::Dynamic
      typename Chain<S, Eigen::Dynamic>::Joints jx(slave.joints().begin(), slave.joints().end());
      const CooperativePair<S, 6, Eigen::Dynamic> px(master, Chain<S, Eigen::Dynamic>(jx, slave.tool()), base);
      const Eigen::Matrix<S, Eigen::Dynamic, 1> q1x = q1;
      worst_x = std::max(worst_x, acceleration_vs_velocity_derivative(px, q2, qd2, qdd2, q1x, g));
    }
    std::printf("[ review ] %-12s qddot vs d/dt slave_velocity (%d undamped states): worst relative fixed %.3g, "
                "dynamic %.3g\n", name, used, worst, worst_x);
    EXPECT_GT(used, 10) << name;
    EXPECT_LT(worst, 1e-6) << name;
    EXPECT_LT(worst_x, 1e-6) << name;
  };
  run(robots::prismatic7<S>(), "prismatic7");
  run(robots::panda<S>(), "panda");
  run(robots::hostile7<S>(), "hostile7");
  run(robots::iiwa14<S>(), "iiwa14");
}

// ---- Every joint is checked: fixed N > 32 ---------------------------------------------------------------------------

TEST(ReviewLongChain, FixedSize40SlaveFlagsJoint35) {
  using S = double;
  constexpr int n = 40;
  const int j = 35;
  const JointLimits<S> lim{-3, 3, 2, 10};
  typename Chain<S, n>::Joints js{};
  const Vec3<S> axes[3] = {Vec3<S>::UnitZ(), Vec3<S>::UnitX(), Vec3<S>::UnitY()};
  for (int i = 0; i < n; ++i)
    js[static_cast<std::size_t>(i)] = Joint<S>::revolute(pose_xyz_rpy<S>(0, 0, 0.04, 0, 0, 0), axes[i % 3], lim);
  Chain<S, n> chain(js, pose_xyz_rpy<S>(0, 0, 0.05, 0, 0, 0));
  std::mt19937 rng(11);
  const Eigen::Matrix<S, n, 1> q = random_q(chain, rng, 0.5) * 0.3;
  const auto master = models::powercube6<S>();
  Eigen::Matrix<S, 6, 1> qm, qdm;
  qm << 0.1, 0.3, -0.8, 0.2, 0.9, 0.1;
  qdm << 0.2, -0.1, 0.1, 0.3, 0.2, -0.2;
  Grasp<S> g;
  const Pose<S> base = forward_kinematics(master, qm) * forward_kinematics(chain, q).inverse();
  const auto v_free = slave_velocity(CooperativePair<S, 6, n>(master, chain, base), ArmState(qm, qdm), ArmState(q), g);
  ASSERT_TRUE(usable(v_free.status));
  ASSERT_TRUE(v_free.limits.none());
  JointLimits<S> slow = lim;
  slow.velocity = std::abs(v_free.qdot(j)) / 2;
  js[static_cast<std::size_t>(j)] = Joint<S>::revolute(js[static_cast<std::size_t>(j)].origin(),
                                                       js[static_cast<std::size_t>(j)].axis(), slow);
  const CooperativePair<S, 6, n> pair(master, Chain<S, n>(js, chain.tool()), base);
  const auto v = slave_velocity(pair, ArmState(qm, qdm), ArmState(q), g);
  EXPECT_EQ(v.limits.first(), j);
  EXPECT_TRUE(v.limits.has(j, Limit::velocity));
  EXPECT_FALSE(v.ok());
  // the fixed-size fast path (J J^T inverse) agrees with the run-time sized SVD path
  typename Chain<S, Eigen::Dynamic>::Joints jx(js.begin(), js.end());
  const CooperativePair<S, 6, Eigen::Dynamic> px(master, Chain<S, Eigen::Dynamic>(jx, chain.tool()), base);
  const Eigen::Matrix<S, Eigen::Dynamic, 1> qx = q;
  const auto vx = slave_velocity(px, ArmState(qm, qdm), ArmState(qx), g);
  EXPECT_EQ(vx.status, v.status);
  EXPECT_LT((vx.qdot - v.qdot).norm(), 1e-12 * (1 + v.qdot.norm()));
}

// ---- Statuses at option bounds --------------------------------------------------------------------------------------

/// A 6R whose Jacobian is exactly rank-deficient at q = 0 (two parallel coincident axes: joints 3 and 5 about z
/// through the same point). With both thresholds 0 (valid options), the rank-deficient solve returns a
/// pseudo-inverse that does not solve J qdot = b, yet says ok ("exact solution (to rounding)").
TEST(ReviewStatus, ZeroThresholdsOnExactlySingularJacobianSayOk) {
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

// ---- IK: honest statuses ----------------------------------------------------------------------------------------

/// With respect_limits = false the joints may leave their ranges (IkResult::limits documents exactly that case),
/// but the early "beyond chain.reach()" exit uses the prismatic travel limits: a target reachable only by
/// extending a prismatic joint past its limit is answered unreachable at once, with 0 iterations.
TEST(ReviewIk, RespectLimitsOffPrismaticBeyondItsRangeIsNotUnreachable) {
  using S = double;
  typename Chain<S, 6>::Joints js{
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0, 0.1, 0, 0, 0), Vec3<S>::UnitZ(), {-3, 3, 2, 10}),
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0, 0.1, 0, 0, 0), Vec3<S>::UnitY(), {-3, 3, 2, 10}),
      Joint<S>::prismatic(pose_xyz_rpy<S>(0, 0, 0.1, 0, 0, 0), Vec3<S>::UnitZ(), {0, 0.2, 1, 10}),
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0, 0.05, 0, 0, 0), Vec3<S>::UnitZ(), {-3, 3, 2, 10}),
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0, 0.05, 0, 0, 0), Vec3<S>::UnitY(), {-3, 3, 2, 10}),
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0, 0.05, 0, 0, 0), Vec3<S>::UnitZ(), {-3, 3, 2, 10}),
  };
  const Chain<S, 6> arm(js, pose_xyz_rpy<S>(0, 0, 0.05, 0, 0, 0));
  Eigen::Matrix<S, 6, 1> q_goal;
  q_goal << 0.2, 0.3, 0.6, 0.1, 0.2, 0.3;  // prismatic 0.6 m: outside [0, 0.2]
  const Pose<S> target = forward_kinematics(arm, q_goal);
  ASSERT_GT(target.translation().norm(), arm.reach());
  IkOptions<S> o;
  o.respect_limits = false;
  Eigen::Matrix<S, 6, 1> seed = q_goal;
  seed(2) = 0.1;
  seed(0) += 0.05;
  const auto r = inverse_kinematics(arm, seed, target, o);
  std::printf("[ review ] respect_limits off, prismatic target 0.6 m in [0, 0.2]: %s after %d iterations\n",
              to_string(r.status), r.diagnostics.iterations);
  EXPECT_NE(r.status, Status::unreachable) << "the target is reachable: q_goal reaches it exactly";
  EXPECT_TRUE(r.limits.has(2, Limit::position));
}

/// A joint with lower = upper = +inf is accepted as valid; every finite q is outside its range.
TEST(ReviewChain, InfiniteEqualLimitsAreInvalid) {
  const JointLimits<double> both_inf{std::numeric_limits<double>::infinity(),
                                     std::numeric_limits<double>::infinity(), 1, 1};
  const auto j = Joint<double>::revolute(Pose<double>::Identity(), Eigen::Vector3d::UnitZ(), both_inf);
  EXPECT_FALSE(j.valid()) << "lower = upper = +inf: no finite position is allowed";
}

/// IK with extreme but valid options stays bounded in time and honest in status.
TEST(ReviewIk, ExtremeOptionsAreBoundedAndHonest) {
  using S = double;
  const auto arm = skew_6r<S>();
  std::mt19937 rng(9);
  IkOptions<S> o;
  o.max_iterations = INT_MAX;
  o.position_tolerance = 1e-300;
  o.rotation_tolerance = 1e-300;
  o.initial_damping = 0;
  const auto t0 = std::chrono::steady_clock::now();
  int oks = 0;
  for (int k = 0; k < 20; ++k) {
    const auto q_goal = random_q(arm, rng);
    const auto seed = random_q(arm, rng);
    const auto r = inverse_kinematics(arm, seed, forward_kinematics(arm, q_goal), o);
    if (r.status == Status::ok) {
      ++oks;
      EXPECT_LE(r.residual.norm(), 1e-300);
    }
    EXPECT_TRUE(detail::all_finite(r.q));
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ review ] IK tol 1e-300, INT_MAX iterations, mu0 = 0: 20 solves in %.3f s, %d ok\n", secs, oks);
  EXPECT_LT(secs, 5.0);
}

// ---- rmrc_step ----------------------------------------------------------------------------------------------------

TEST(ReviewRmrc, HoldsAtExactSingularityOnEveryPath) {
  using S = double;
  const auto arm = models::powercube6<S>();
  Eigen::Matrix<S, 6, 1> q;
  q << -0.2, 0.4, -0.9, 0.3, 0.0, 0.2;
  Vec6<S> e;
  e << 0.001, 0.002, -0.001, 0.01, -0.02, 0.01;
  for (double dt : {0.0, 0.02}) {
    RmrcOptions<S> ro;
    ro.damping.damping_threshold = dt;
    const auto st = rmrc_step(arm, q, e, ro);
    EXPECT_EQ(st.status, Status::singular) << "damping_threshold " << dt;
    EXPECT_EQ(st.dq, (Eigen::Matrix<S, 6, 1>::Zero()));
    typename Chain<S, Eigen::Dynamic>::Joints jx(arm.joints().begin(), arm.joints().end());
    const Chain<S, Eigen::Dynamic> ax(jx, arm.tool());
    const Eigen::Matrix<S, Eigen::Dynamic, 1> qx = q;
    const auto sx = rmrc_step(ax, qx, e, ro);
    EXPECT_EQ(sx.status, Status::singular) << "dynamic, damping_threshold " << dt;
    EXPECT_EQ(sx.dq.norm(), 0.0);
  }
}


// ---- Near-orthonormal origins: each joint is accepted, their product is not ----------------------------------------

/// DH-style origins whose Rx(alpha) entries were written with 6 significant digits (cos(pi/2) = 0, sin = 1, but
/// cos(pi/4) = 0.707107): each origin passes is_rotation (tolerance 1e-6), the chain is valid, but the tool
/// rotation of FK drifts further from orthonormal with every joint and the library's own FK output is then refused
/// as an IK target (invalid_input) and as a slave base.
TEST(ReviewChain, ChainOfAcceptedNearRotationsGivesFkThatIkRefuses) {
  using S = double;
  const double c = 0.707107, sn = 0.707107;  // cos/sin(pi/4) to 6 digits: |R^T R - I| = 5.5e-7 < 1e-6
  Eigen::Matrix3d Rx;
  Rx << 1, 0, 0, 0, c, -sn, 0, sn, c;
  ASSERT_TRUE(detail::is_rotation(Rx));
  typename Chain<S, 7>::Joints js{};
  for (int i = 0; i < 7; ++i)
    js[static_cast<std::size_t>(i)] =
        Joint<S>(JointType::revolute, Rx, Eigen::Vector3d(0.05, 0, 0.1), Eigen::Vector3d::UnitZ(), {-3, 3, 2, 10});
  const Chain<S, 7> arm(js);
  ASSERT_TRUE(arm.valid());
  Eigen::Matrix<S, 7, 1> q;
  q << 0.3, -0.4, 0.5, -0.6, 0.7, -0.8, 0.9;
  const Pose<S> T = forward_kinematics(arm, q);
  const double err = (T.linear().transpose() * T.linear() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  std::printf("[ review ] 7 accepted near-rotations: FK tool |R^T R - I| = %.3g (tolerance 1e-6)\n", err);
  const auto r = inverse_kinematics(arm, q, T);
  EXPECT_NE(r.status, Status::invalid_input) << "IK refuses the chain's own FK at the solution itself";
}

// ---- rmrc_step with a locked joint (speed limit 0, e.g. URDF velocity="0") -----------------------------------------

/// One joint with speed limit 0 and period > 0: the whole step is scaled to 0 (step_scale 0, dq = 0), and
/// ok() is true. rmrc_loop then spends all its iterations without moving.
TEST(ReviewRmrc, ZeroSpeedJointFreezesWholeStepWhileOk) {
  using S = double;
  auto arm = skew_6r<S>();
  auto js = arm.joints();
  JointLimits<S> locked = js[0].limits();
  locked.velocity = 0;
  js[0] = Joint<S>(js[0].type(), js[0].origin_rotation(), js[0].origin_translation(), js[0].axis(), locked);
  const Chain<S, 6> c(js, arm.tool());
  ASSERT_TRUE(c.valid());
  std::mt19937 rng(1);
  const auto q = random_q(c, rng);
  Vec6<S> e;
  e << 0.01, 0.0, 0.0, 0.0, 0.0, 0.0;
  RmrcOptions<S> ro;
  ro.period = 0.01;
  const auto st = rmrc_step(c, q, e, ro);
  std::printf("[ review ] locked joint 0: status %s ok() %d step_scale %g |dq| %g flags(0) %s\n",
              to_string(st.status), int(st.ok()), st.step_scale, st.dq.norm(), to_string(st.limits[0]));
  EXPECT_FALSE(st.ok() && st.dq.norm() == 0.0) << "ok() although the commanded step is zero";
}

/// max_damping has no upper bound in DampingOptions::valid(): with max_damping = 1e200 (finite, valid) a slave just
/// under damping_threshold (well above singular_threshold) gets lambda^2 = inf, qdot = 0, and the status "damped"
/// (usable: "a damped, slightly inexact solution") while the residual is the whole demanded twist.
TEST(ReviewStatus, HugeMaxDampingGivesUsableZeroVelocity) {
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
  std::printf("[ review ] max_damping 1e200: status %s sigma_min %.3g |qdot| %.3g residual %.3g\n",
              to_string(v.status), v.diagnostics.min_singular_value, v.qdot.norm(), v.diagnostics.residual_norm);
  if (usable(v.status)) {
    // the demanded twist is ~0.1 m/s / rad/s: a usable answer should remove most of it
    const auto v_default = slave_velocity(pair, ArmState(qm, qdm), ArmState(qs), g);
    EXPECT_GT(v.qdot.norm(), 0.1 * v_default.qdot.norm())
        << "usable status for a (near) zero answer; default options give |qdot| " << v_default.qdot.norm();
  }
}

/// rmrc_step with q already outside a position limit (a bad encoder reading, a seed from elsewhere): the clamp
/// moves the joint onto the bound in one step, |dq| = the whole excursion, far above max_joint_step (and the speed
/// limit times period), although the step bound is documented as a bound on |dq_i|.
TEST(ReviewRmrc, ClampOfAnOutOfRangeJointExceedsTheStepBound) {
  using S = double;
  const auto arm = skew_6r<S>();
  std::mt19937 rng(2);
  auto q = random_q(arm, rng);
  q(0) = arm.joint(0).limits().upper + 1.0;  // 1 rad beyond the upper limit
  Vec6<S> e;
  e << 0.001, 0, 0, 0, 0, 0;
  RmrcOptions<S> ro;  // max_joint_step 0.05
  ro.period = 0.01;
  const auto st = rmrc_step(arm, q, e, ro);
  std::printf("[ review ] q0 1 rad past its limit: status %s |dq0| %.3g (max_joint_step %.3g, speed*period %.3g)\n",
              to_string(st.status), std::abs(st.dq(0)), ro.max_joint_step,
              arm.joint(0).limits().velocity * ro.period);
  EXPECT_TRUE(st.limits.has(0, Limit::position));
  EXPECT_LE(st.dq.cwiseAbs().maxCoeff(), ro.max_joint_step * (1 + 1e-12)) << "the commanded step jumps";
}

}  // namespace
}  // namespace test
}  // namespace coopkin
