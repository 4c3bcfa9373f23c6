// SPDX-License-Identifier: BSD-3-Clause
// Generic inverse kinematics: random reachable poses from nearby and far seeds, redundant chains, joint limits,
// unreachable and malformed targets; the restarts, the 2 pi wrapping of revolute joints, and the acceptance test on
// the robot corpus (tests/data/robots/*.urdf, as the fixed-size C++ models of robots.hpp) from the zero seed.
#include <chrono>
#include <algorithm>
#include <climits>
#include <cstdio>

#include "robots.hpp"
#include "support.hpp"

namespace coopkin {
namespace test {
namespace {

template <typename S>
class Ik : public ::testing::Test {};
TYPED_TEST_SUITE(Ik, Scalars, ScalarName);

template <typename S, int N>
void reachable_from_nearby_seeds(const Chain<S, N>& c, unsigned seed, int trials, double seed_offset) {
  std::mt19937 rng(seed);
  int ok = 0;
  for (int k = 0; k < trials; ++k) {
    const auto q = random_q(c, rng, 0.3);
    const Pose<S> T = forward_kinematics(c, q);
    const auto s = Eigen::Matrix<S, N, 1>(q + random_vec<S, N>(c.size(), rng, seed_offset));
    const auto r = inverse_kinematics(c, s, T);
    if (r.ok()) {
      ++ok;
      const Pose<S> Tr = forward_kinematics(c, r.q);
      EXPECT_LE((Tr.translation() - T.translation()).norm(), Constants<S>::ik_position_tolerance());
      EXPECT_LE(detail::log_so3(Tr.linear() * T.linear().transpose()).norm(), Constants<S>::ik_rotation_tolerance());
      EXPECT_TRUE(c.within_position_limits(r.q));
      EXPECT_LE(r.diagnostics.iterations, IkOptions<S>{}.max_total_iterations);
    }
  }
  EXPECT_GE(ok, trials * 98 / 100) << ok << " of " << trials;
}

TYPED_TEST(Ik, PowerCubeNearbySeeds) { reachable_from_nearby_seeds(models::powercube6<TypeParam>(), 11u, 300, 0.1); }
TYPED_TEST(Ik, SkewSixRNearbySeeds) { reachable_from_nearby_seeds(skew_6r<TypeParam>(), 12u, 300, 0.1); }
TYPED_TEST(Ik, RedundantSevenR) { reachable_from_nearby_seeds(arm_7r<TypeParam>(), 13u, 300, 0.3); }
TYPED_TEST(Ik, WithPrismatic) { reachable_from_nearby_seeds(mixed_6<TypeParam>(), 14u, 300, 0.1); }

TYPED_TEST(Ik, UnreachableTargetSaysSo) {
  using S = TypeParam;
  const auto c = models::powercube6<S>();
  Pose<S> T = Pose<S>::Identity();
  T.translation() = Vec3<S>(S(0.2), S(1.5), S(0.3));  // 1.5 m away, reach is 0.828 m
  const auto r = inverse_kinematics(c, Eigen::Matrix<S, 6, 1>::Constant(S(0.2)), T);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.status, Status::unreachable) << to_string(r.status);  // beyond chain.reach(): answered at once
  EXPECT_EQ(r.diagnostics.iterations, 0);
  EXPECT_EQ(r.diagnostics.restarts, 0);
  EXPECT_TRUE(detail::all_finite(r.q));
  EXPECT_GT(r.diagnostics.residual_norm, S(0.5));
  EXPECT_TRUE(c.within_position_limits(r.q));
}

TYPED_TEST(Ik, MalformedTargetIsRejected) {
  using S = TypeParam;
  const auto c = models::powercube6<S>();
  const Eigen::Matrix<S, 6, 1> q = Eigen::Matrix<S, 6, 1>::Constant(S(0.2));
  Pose<S> T = forward_kinematics(c, q);
  T.linear()(0, 0) *= S(1.5);  // not a rotation
  EXPECT_EQ(inverse_kinematics(c, q, T).status, Status::invalid_input);
  Pose<S> Tn = forward_kinematics(c, q);
  Tn.translation()(1) = std::numeric_limits<S>::quiet_NaN();
  const auto r = inverse_kinematics(c, q, Tn);
  EXPECT_EQ(r.status, Status::non_finite_input);
  EXPECT_TRUE(detail::all_finite(r.q));
}

TYPED_TEST(Ik, SeedOutsideLimitsIsProjectedAndReported) {
  using S = TypeParam;
  const auto c = models::powercube6<S>();
  Eigen::Matrix<S, 6, 1> q;
  q << S(0.3), S(0.4), S(2.0), S(0.2), S(1.0), S(0.1);  // j3 near its +118 deg limit (2.059 rad)
  const Pose<S> T = forward_kinematics(c, q);
  Eigen::Matrix<S, 6, 1> seed = q;
  seed(2) = S(2.5);  // outside the limit
  const auto r = inverse_kinematics(c, seed, T);
  EXPECT_TRUE(r.ok()) << to_string(r.status);
  EXPECT_TRUE(c.within_position_limits(r.q));
}

TYPED_TEST(Ik, BoundedIterations) {
  using S = TypeParam;
  const auto c = models::powercube6<S>();
  IkOptions<S> o;
  o.max_iterations = 3;
  o.max_restarts = 0;  // the seed run only
  Eigen::Matrix<S, 6, 1> q;
  q << S(0.3), S(0.4), S(1.0), S(0.2), S(1.0), S(0.1);
  const auto r = inverse_kinematics(c, Eigen::Matrix<S, 6, 1>::Constant(S(-0.5)), forward_kinematics(c, q), o);
  EXPECT_LE(r.diagnostics.iterations, 3);
  EXPECT_EQ(r.diagnostics.restarts, 0);
  EXPECT_EQ(r.status, Status::not_converged);
  // With restarts, the iterations summed over all runs stay within max_total_iterations.
  o.max_restarts = 1000;
  o.max_total_iterations = 10;
  const auto rr = inverse_kinematics(c, Eigen::Matrix<S, 6, 1>::Constant(S(-0.5)), forward_kinematics(c, q), o);
  EXPECT_LE(rr.diagnostics.iterations, 10);
  EXPECT_GE(rr.diagnostics.restarts, 1);
  EXPECT_LE(rr.diagnostics.restarts, 9);  // every run counts at least one iteration of the budget
}

// ---- restarts, statuses, option bounds --------------------------------------------------------------------------

/// Two revolute z joints limited to [-0.5, 0.5] rad, 0.5 m links: the tool's yaw is q1 + q2 <= 1 rad.
template <typename S>
Chain<S, 2> limited_planar() {
  typename Chain<S, 2>::Joints j{
      Joint<S>::revolute(Pose<S>::Identity(), Vec3<S>::UnitZ(), robots::limits<S>(-0.5, 0.5, 1.0)),
      Joint<S>::revolute(robots::xyz_rpy<S>(0.5, 0, 0), Vec3<S>::UnitZ(), robots::limits<S>(-0.5, 0.5, 1.0)),
  };
  return Chain<S, 2>(j, robots::xyz_rpy<S>(0.5, 0, 0));
}

// Within chain.reach() but only outside the joint limits: not_converged (restarts exhausted, the best run kept),
// never unreachable; every bound holds.
TYPED_TEST(Ik, WithinReachButBehindLimitsIsNotConverged) {
  using S = TypeParam;
  const auto c = limited_planar<S>();
  Eigen::Matrix<S, 2, 1> q_goal(S(2), S(1));  // yaw 3 rad
  const Pose<S> T = forward_kinematics(c, q_goal);
  ASSERT_LT(T.translation().norm(), c.reach());
  IkOptions<S> o;
  const auto r = inverse_kinematics(c, Eigen::Matrix<S, 2, 1>::Zero().eval(), T, o);
  EXPECT_EQ(r.status, Status::not_converged) << to_string(r.status);
  EXPECT_GE(r.diagnostics.restarts, 1);
  EXPECT_LE(r.diagnostics.restarts, o.max_restarts);
  EXPECT_LE(r.diagnostics.iterations, o.max_total_iterations);
  EXPECT_TRUE(c.within_position_limits(r.q));
  // the residual is the one at the returned q
  const Vec6<S> e = pose_error(forward_kinematics(c, r.q), T);
  EXPECT_LE((e - r.residual).norm(), S(100) * Constants<S>::epsilon());
  EXPECT_NEAR(double(r.diagnostics.residual_norm), double(r.residual.norm()), 1e-5);
  // the lowest residual of all runs: no worse than the seed run alone
  IkOptions<S> one = o;
  one.max_restarts = 0;
  const auto r0 = inverse_kinematics(c, Eigen::Matrix<S, 2, 1>::Zero().eval(), T, one);
  EXPECT_EQ(r0.status, Status::not_converged);
  EXPECT_EQ(r0.diagnostics.restarts, 0);
  EXPECT_LE(r.residual.squaredNorm(), r0.residual.squaredNorm());
}

// Negative counts are refused; zero and huge ones are bounded.
TYPED_TEST(Ik, OptionCountsAreCheckedAndBounded) {
  using S = TypeParam;
  const auto c = limited_planar<S>();
  const Pose<S> T = forward_kinematics(c, Eigen::Matrix<S, 2, 1>(S(2), S(1)));  // never met (see above)
  const Eigen::Matrix<S, 2, 1> seed = Eigen::Matrix<S, 2, 1>::Zero();
  for (int f = 0; f < 3; ++f) {
    for (int bad : {-1, INT_MIN}) {
      IkOptions<S> o;
      if (f == 0) o.max_iterations = bad;
      if (f == 1) o.max_restarts = bad;
      if (f == 2) o.max_total_iterations = bad;
      EXPECT_FALSE(o.valid());
      EXPECT_EQ(inverse_kinematics(c, seed, T, o).status, Status::invalid_input) << f << " " << bad;
    }
  }
  IkOptions<S> z;
  z.max_total_iterations = 0;  // evaluate the seed only
  auto r = inverse_kinematics(c, seed, T, z);
  EXPECT_EQ(r.status, Status::not_converged);
  EXPECT_EQ(r.diagnostics.iterations, 0);
  EXPECT_EQ(r.diagnostics.restarts, 0);
  z = IkOptions<S>{};
  z.max_iterations = 0;  // every run evaluates its seed only; each counts one unit of the budget
  z.max_restarts = INT_MAX;
  z.max_total_iterations = 50;
  r = inverse_kinematics(c, seed, T, z);
  EXPECT_EQ(r.status, Status::not_converged);
  EXPECT_EQ(r.diagnostics.iterations, 0);
  EXPECT_EQ(r.diagnostics.restarts, 49);
  z = IkOptions<S>{};
  z.max_iterations = INT_MAX;  // huge everywhere but the total
  z.max_restarts = INT_MAX;
  z.max_total_iterations = 300;
  r = inverse_kinematics(c, seed, T, z);
  EXPECT_EQ(r.status, Status::not_converged);
  EXPECT_LE(r.diagnostics.iterations, 300);
  z = IkOptions<S>{};
  z.max_iterations = INT_MAX;  // huge total: each run ends by stalling, the restarts bound the rest
  z.max_restarts = 3;
  z.max_total_iterations = INT_MAX;
  r = inverse_kinematics(c, seed, T, z);
  EXPECT_EQ(r.status, Status::not_converged);
  EXPECT_EQ(r.diagnostics.restarts, 3);
  EXPECT_TRUE(detail::all_finite(r.q));
  EXPECT_TRUE(c.within_position_limits(r.q));
}

// From the zero seed the Panda often stalls: the restarts find the solution and are counted; when the seed run
// alone succeeds, the restarts never run and the answer is the seed run's.
TYPED_TEST(Ik, RestartsReportedWhenUsed) {
  using S = TypeParam;
  const auto c = robots::panda<S>();
  std::mt19937 rng(77u);
  int used = 0, ok = 0;
  for (int k = 0; k < 40; ++k) {
    const auto q = random_q(c, rng, 0.0);
    const auto r = inverse_kinematics(c, Eigen::Matrix<S, 7, 1>::Zero().eval(), forward_kinematics(c, q));
    if (r.status == Status::ok) ++ok;
    if (r.diagnostics.restarts > 0) ++used;
    IkOptions<S> none;
    none.max_restarts = 0;
    const auto r0 = inverse_kinematics(c, Eigen::Matrix<S, 7, 1>::Zero().eval(), forward_kinematics(c, q), none);
    EXPECT_EQ(r0.diagnostics.restarts, 0);
    if (r0.status == Status::ok) {  // restarts only run after a failed seed run: same answer
      EXPECT_EQ(r.diagnostics.restarts, 0);
      EXPECT_EQ(r.q, r0.q);
    }
  }
  EXPECT_GT(used, 0);
  EXPECT_GE(ok, 39);
}

// ---- 2 pi wrapping of revolute joints ---------------------------------------------------------------------------

TYPED_TEST(Ik, WrapIntoLimitsMovesWholeTurnsOnly) {
  using S = TypeParam;
  const S tp = S(2) * pi<S>;
  const S inf = std::numeric_limits<S>::infinity();
  const S tol = S(8) * Constants<S>::epsilon();
  // inside: unchanged
  EXPECT_EQ(detail::wrap_into(S(0.3), S(-1), S(1)), S(0.3));
  EXPECT_EQ(detail::wrap_into(S(1), S(-1), S(1)), S(1));
  // one turn in, the nearest candidate of a two-turn range ([-2 pi, 2 pi]: 7 -> 7 - 2 pi, not 7 - 4 pi)
  EXPECT_NEAR(double(detail::wrap_into(S(7), -tp, tp)), double(S(7) - tp), 8 * double(tol));
  EXPECT_NEAR(double(detail::wrap_into(S(-7), -tp, tp)), double(tp - S(7)), 8 * double(tol));
  // several turns
  EXPECT_NEAR(double(detail::wrap_into(S(0.25) + S(5) * tp, S(-3), S(3))), 0.25, 64 * double(tol));
  // no whole number of turns fits: unchanged (the caller clamps)
  EXPECT_EQ(detail::wrap_into(S(3.2), S(-3), S(3)), S(3.2));  // 3.2 - 2 pi = -3.08 < -3
  EXPECT_NEAR(double(detail::wrap_into(S(3.5), S(-3), S(3))), double(S(3.5) - tp), 8 * double(tol));
  // one-sided and unlimited
  EXPECT_EQ(detail::wrap_into(S(100), -inf, inf), S(100));
  EXPECT_LE(detail::wrap_into(S(100), -inf, S(1)), S(1));
  EXPECT_GT(detail::wrap_into(S(100), -inf, S(1)), S(1) - tp);
  EXPECT_GE(detail::wrap_into(S(-100), S(-1), inf), S(-1));
  // huge values: bounded arithmetic, an answer inside the limits
  for (S x : {std::numeric_limits<S>::max(), -std::numeric_limits<S>::max(), S(1e30), S(-1e30), S(1e10), S(16777217),
              std::numeric_limits<S>::denorm_min()}) {
    for (S lo : {-pi<S>, -tp, S(0)}) {  // a whole turn or more: always a candidate
      const S hi = lo == S(0) ? tp : -lo;
      const S w = detail::wrap_into(x, lo, hi);
      EXPECT_TRUE(w >= lo && w <= hi) << double(x) << " into [" << double(lo) << ", " << double(hi)
                                      << "]: " << double(w);
    }
    for (S half : {S(3), S(0.1)}) {  // narrower than a turn: a candidate or x itself (the caller clamps)
      const S w = detail::wrap_into(x, -half, half);
      EXPECT_TRUE(w == x || (w >= -half && w <= half)) << double(x) << " into +-" << double(half) << ": " << double(w);
    }
  }
}

TYPED_TEST(Ik, ProjectionWrapsRevoluteAndClampsPrismatic) {
  using S = TypeParam;
  const S tp = S(2) * pi<S>;
  typename Chain<S, 3>::Joints j{
      Joint<S>::revolute(Pose<S>::Identity(), Vec3<S>::UnitZ(), robots::limits<S>(-3.0, 3.0, 1.0)),
      Joint<S>::prismatic(robots::xyz_rpy<S>(0.1, 0, 0), Vec3<S>::UnitX(), robots::limits<S>(-3.0, 3.0, 1.0)),
      Joint<S>::revolute(robots::xyz_rpy<S>(0.1, 0, 0), Vec3<S>::UnitY(), robots::limits<S>(-3.0, 3.0, 1.0)),
  };
  const Chain<S, 3> c(j, Pose<S>::Identity());
  Eigen::Matrix<S, 3, 1> q(S(3.5), S(3.5), S(3.2));
  detail::project_to_limits(c, q);
  EXPECT_NEAR(double(q(0)), double(S(3.5) - tp), 1e-5);  // wrapped
  EXPECT_EQ(q(1), S(3));                                 // prismatic: clamped, never wrapped
  EXPECT_EQ(q(2), S(3));                                 // no turn fits: clamped
  q << S(-1e30), S(-1e30), S(1e30);
  detail::project_to_limits(c, q);
  EXPECT_TRUE(c.within_position_limits(q));
  EXPECT_EQ(q(1), S(-3));
}

// A seed whole turns away from the solution: projected by wrapping (not clamped), the solve is the plain one.
TYPED_TEST(Ik, SeedWrappedIntoLimits) {
  using S = TypeParam;
  const auto c = robots::ur5e<S>();  // limits [-2 pi, 2 pi]
  Eigen::Matrix<S, 6, 1> q;
  q << S(0.4), S(-1.2), S(1.1), S(-0.6), S(0.8), S(0.3);
  const Pose<S> T = forward_kinematics(c, q);
  Eigen::Matrix<S, 6, 1> seed = q;
  seed(0) += S(6) * pi<S>;  // three turns out: back to 0.4 (0.4 + 2 pi, nearer, is beyond 2 pi)
  seed(5) -= S(4) * pi<S>;  // two turns out: 0.3 - 2 pi, the in-limit value nearest the seed
  IkOptions<S> o;
  o.max_restarts = 0;
  const auto r = inverse_kinematics(c, seed, T, o);
  EXPECT_EQ(r.status, Status::ok) << to_string(r.status);
  EXPECT_TRUE(c.within_position_limits(r.q));
  EXPECT_LE(r.diagnostics.iterations, 3);
  EXPECT_NEAR(double(r.q(0)), double(q(0)), 1e-4);
  EXPECT_NEAR(double(r.q(5)), double(q(5) - S(2) * pi<S>), 1e-4);
}

// respect_limits off: the iterates are free, but the answer's revolute joints are wrapped into their limits.
TYPED_TEST(Ik, AnswerWrappedWithoutLimitProjection) {
  using S = TypeParam;
  const auto c = skew_6r<S>();
  std::mt19937 rng(5u);
  const auto q = random_q(c, rng, 0.3);
  const Pose<S> T = forward_kinematics(c, q);
  Eigen::Matrix<S, 6, 1> seed = q;
  seed(1) += S(2) * pi<S> + S(0.01);  // outside [lower, upper] by a turn: the free iteration stays there
  IkOptions<S> o;
  o.respect_limits = false;
  o.max_restarts = 0;
  const auto r = inverse_kinematics(c, seed, T, o);
  EXPECT_EQ(r.status, Status::ok) << to_string(r.status);
  EXPECT_TRUE(r.ok());
  EXPECT_TRUE(r.limits.none());
  EXPECT_TRUE(c.within_position_limits(r.q));
  EXPECT_NEAR(double(r.q(1)), double(q(1)), 1e-3);
  EXPECT_LE((r.residual - pose_error(forward_kinematics(c, r.q), T)).norm(), S(100) * Constants<S>::epsilon());
}

// ---- acceptance: the robot corpus from the zero seed -------------------------------------------------------------

#ifdef COOPKIN_SANITIZED
constexpr int kCorpusTargets = 200;  // ASan+UBSan at -O1: the plain builds run the full 1000
#else
constexpr int kCorpusTargets = 1000;
#endif

/// Uniform q in the limits ([-pi, pi] for an unlimited joint), no margin.
template <typename S, int N>
Eigen::Matrix<S, N, 1> uniform_in_limits(const Chain<S, N>& c, std::mt19937& rng) {
  return random_q(c, rng, 0.0);
}

/// kCorpusTargets targets FK(q), q uniform in the limits (fixed seed), solved from q = 0 (projected into the
/// limits by the solve): >= 99.5 % ok; each ok answer inside the limits and, by FK, at the target within 1e-10
/// m and rad in double (2x the tolerance 1e-5 in float).
template <typename S, int N>
void corpus_from_zero_seed(const char* robot, const Chain<S, N>& c, unsigned rng_seed) {
  std::mt19937 rng(rng_seed);
  const double bound = std::is_same<S, double>::value ? 1e-10 : 2e-5;
  int ok = 0, restarted = 0, max_restarts = 0;
  double max_p = 0, max_r = 0;
  long iterations = 0;
  int status_count[8] = {};
  for (int k = 0; k < kCorpusTargets; ++k) {
    const auto q = uniform_in_limits(c, rng);
    const Pose<S> T = forward_kinematics(c, q);
    const auto r = inverse_kinematics(c, Eigen::Matrix<S, N, 1>::Zero(c.size()).eval(), T);
    ++status_count[static_cast<int>(r.status)];
    iterations += r.diagnostics.iterations;
    if (r.diagnostics.restarts > 0) ++restarted;
    max_restarts = std::max(max_restarts, r.diagnostics.restarts);
    EXPECT_TRUE(detail::all_finite(r.q));
    EXPECT_NE(r.status, Status::unreachable) << robot << " target " << k << ": FK of an in-limit q";
    if (r.status != Status::ok) continue;
    ++ok;
    EXPECT_TRUE(c.within_position_limits(r.q)) << robot << " target " << k;
    EXPECT_TRUE(r.ok());
    const Pose<S> Tr = forward_kinematics(c, r.q);
    const double ep = double((Tr.translation() - T.translation()).norm());
    const double er = double(detail::log_so3(Matrix3<S>(T.linear() * Tr.linear().transpose())).norm());
    EXPECT_LE(ep, bound) << robot << " target " << k;
    EXPECT_LE(er, bound) << robot << " target " << k;
    max_p = std::max(max_p, ep);
    max_r = std::max(max_r, er);
  }
  const double rate = 100.0 * ok / kCorpusTargets;
  std::printf(
      "[ corpus ] %-10s %-6s zero seed: ok %4d / %d = %.1f %% (not_converged %d), restarted %d (max %d), "
      "mean iterations %.1f, max FK error %.2e m %.2e rad\n",
      robot, std::is_same<S, double>::value ? "double" : "float", ok, kCorpusTargets, rate,
      status_count[static_cast<int>(Status::not_converged)], restarted, max_restarts,
      double(iterations) / kCorpusTargets, max_p, max_r);
  ::testing::Test::RecordProperty(std::string("success_rate_percent_") + robot, std::to_string(rate));
  EXPECT_GE(ok * 1000, 995 * kCorpusTargets) << robot << ": " << ok << " of " << kCorpusTargets << " ok";
}

template <typename S>
class IkCorpus : public ::testing::Test {};
TYPED_TEST_SUITE(IkCorpus, Scalars, ScalarName);

TYPED_TEST(IkCorpus, UR5e) { corpus_from_zero_seed("ur5e", robots::ur5e<TypeParam>(), 101u); }
TYPED_TEST(IkCorpus, Panda) { corpus_from_zero_seed("panda", robots::panda<TypeParam>(), 102u); }
TYPED_TEST(IkCorpus, Iiwa14) { corpus_from_zero_seed("iiwa14", robots::iiwa14<TypeParam>(), 103u); }
TYPED_TEST(IkCorpus, Scara) { corpus_from_zero_seed("scara", robots::scara<TypeParam>(), 104u); }
TYPED_TEST(IkCorpus, Hostile6) { corpus_from_zero_seed("hostile6", robots::hostile6<TypeParam>(), 105u); }
TYPED_TEST(IkCorpus, Hostile7) { corpus_from_zero_seed("hostile7", robots::hostile7<TypeParam>(), 106u); }
TYPED_TEST(IkCorpus, Prismatic7) { corpus_from_zero_seed("prismatic7", robots::prismatic7<TypeParam>(), 107u); }

// ---- IK: honest statuses ----------------------------------------------------------------------------------------

/// With respect_limits = false the joints may leave their ranges (IkResult::limits documents exactly that case),
/// but the early "beyond chain.reach()" exit uses the prismatic travel limits: a target reachable only by
/// extending a prismatic joint past its limit is answered unreachable at once, with 0 iterations.
TEST(IkStatus, PrismaticBeyondItsRangeWithLimitsOffIsNotUnreachable) {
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

/// IK with extreme but valid options stays bounded in time and honest in status.
TEST(IkStatus, ExtremeOptionsAreBoundedAndHonest) {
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

}  // namespace
}  // namespace test
}  // namespace coopkin
