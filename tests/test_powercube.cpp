// SPDX-License-Identifier: BSD-3-Clause
// The PowerCube model and its closed-form IK: 10,000 random in-limit configurations (fixed seed), every branch
// verified by forward kinematics, the nearest branch equal to the generating configuration away from
// singularities, and the unreachable / singular / malformed cases.
#include <cmath>
#include <limits>
#include <random>

#include "support.hpp"

namespace coopkin {
namespace test {

// Outside the anonymous namespace: a build that runs the typed tests in double only (COOPKIN_TEST_DOUBLE_ONLY)
// leaves the float tolerances unused.
template <typename S>
struct IkTol;
template <>
struct IkTol<double> {
  static constexpr double pos = 1e-9, rot = 1e-9, q = 1e-7;
};
template <>
struct IkTol<float> {
  static constexpr float pos = 2e-5f, rot = 2e-4f, q = 2e-3f;
};

namespace {

template <typename S>
class PowerCube : public ::testing::Test {};
TYPED_TEST_SUITE(PowerCube, Scalars, ScalarName);

TYPED_TEST(PowerCube, ModelGeometry) {
  using S = TypeParam;
  const auto arm = models::powercube6<S>();
  EXPECT_TRUE(arm.valid());
  const Pose<S> T0 = forward_kinematics(arm, Eigen::Matrix<S, 6, 1>::Zero());
  EXPECT_LT(rel_err(T0.translation(), Vec3<S>(0, S(0.828), 0)), S(1e-6));      // stretched along +y
  EXPECT_LT(rel_err(Vec3<S>(T0.linear().col(2)), Vec3<S>::UnitY()), S(1e-6));  // tool z along +y
  const auto cell = models::powercube_cell<S>();
  EXPECT_LT(rel_err(cell.slave_base().translation(), Vec3<S>(0, 1, 0)), S(1e-6));
  // Both arms stretched: the tools face each other along y, 1 - 2 * 0.828 m apart (overlapping by 0.656 m).
  const Pose<S> Ts = cell.slave_base() * forward_kinematics(cell.slave(), Eigen::Matrix<S, 6, 1>::Zero());
  EXPECT_LT(rel_err(Ts.translation(), Vec3<S>(0, S(0.172), 0)), S(1e-6));
  EXPECT_LT(rel_err(Vec3<S>(Ts.linear().col(2)), Vec3<S>(-Vec3<S>::UnitY())), S(1e-6));
  // Reach 0.828 m straight up too (yaw-pitch shoulder), unlike the alternating assembly (0.568 m).
  Eigen::Matrix<S, 6, 1> up = Eigen::Matrix<S, 6, 1>::Zero();
  up(1) = S(M_PI / 2);
  EXPECT_NEAR(forward_kinematics(arm, up).translation().z(), S(0.828), S(1e-6));
}

TYPED_TEST(PowerCube, TenThousandRandomPoses) {
  using S = TypeParam;
  const auto arm = models::powercube6<S>();
  std::mt19937 rng(2024);
  int solved = 0, nearest_equal = 0, nearest_checked = 0, branches = 0;
  for (int k = 0; k < 10000; ++k) {
    const auto q = random_q(arm, rng, 0.01);
    const Pose<S> T = forward_kinematics(arm, q);
    const auto all = models::powercube_ik_all(arm, T, q);
    ASSERT_TRUE(all.status == Status::ok || all.status == Status::singular) << to_string(all.status);
    ASSERT_GE(all.count, 1);
    ++solved;
    for (int b = 0; b < all.count; ++b) {
      const auto& s = all.solutions[static_cast<std::size_t>(b)];
      const Pose<S> Tb = forward_kinematics(arm, s.q);
      ASSERT_LE((Tb.translation() - T.translation()).norm(), IkTol<S>::pos) << "pose " << k << " branch " << b;
      ASSERT_LE(detail::log_so3(Tb.linear() * T.linear().transpose()).norm(), IkTol<S>::rot)
          << "pose " << k << " branch " << b;
      ASSERT_EQ(s.within_limits, arm.within_position_limits(s.q));
      ++branches;
    }
    // Away from singularities, the branch nearest the generating configuration is that configuration.
    const Vec3<S> c = T.translation() - S(0.258) * T.linear().col(2);
    using std::abs;
    using std::hypot;
    using std::sin;
    if (abs(sin(q(4))) > S(0.05) && abs(sin(q(2))) > S(0.05) && hypot(c.x(), c.y()) > S(0.05)) {
      ++nearest_checked;
      const auto r =
          models::powercube_ik_nearest(arm, T, Eigen::Matrix<S, 6, 1>(q + Eigen::Matrix<S, 6, 1>::Constant(S(0.01))));
      EXPECT_EQ(r.status, Status::ok);
      if ((r.q - q).cwiseAbs().maxCoeff() <= IkTol<S>::q) ++nearest_equal;
    }
  }
  EXPECT_EQ(solved, 10000);
  EXPECT_EQ(nearest_equal, nearest_checked);
  std::printf("[ powercube ik ] %d poses solved, %d branches verified by FK, nearest == generating in %d of %d\n",
              solved, branches, nearest_equal, nearest_checked);
}

TYPED_TEST(PowerCube, UnreachableAndSingularPoses) {
  using S = TypeParam;
  const auto arm = models::powercube6<S>();
  Pose<S> far = Pose<S>::Identity();
  far.translation() = Vec3<S>(S(0.3), S(1.2), S(0.2));
  const auto a = models::powercube_ik_all(arm, far);
  EXPECT_EQ(a.status, Status::unreachable);
  EXPECT_EQ(a.count, 0);
  const auto n = models::powercube_ik_nearest(arm, far, Eigen::Matrix<S, 6, 1>(Eigen::Matrix<S, 6, 1>::Zero()));
  EXPECT_EQ(n.status, Status::unreachable);
  EXPECT_TRUE(detail::all_finite(n.q));
  EXPECT_FALSE(n.ok());

  // Wrist singular: q5 = 0. Exact solutions, status singular, q4 taken from the reference.
  Eigen::Matrix<S, 6, 1> q;
  q << S(0.3), S(0.5), S(-1.0), S(0.7), S(0), S(-0.4);
  const Pose<S> T = forward_kinematics(arm, q);
  const auto s = models::powercube_ik_nearest(arm, T, q);
  EXPECT_EQ(s.status, Status::singular);
  EXPECT_TRUE(detail::all_finite(s.q));
  EXPECT_LT(s.diagnostics.residual_norm, S(10) * IkTol<S>::pos);
  EXPECT_NEAR(s.q(3), q(3), IkTol<S>::q);

  // Malformed and non-finite targets.
  Pose<S> bad = T;
  bad.linear()(1, 1) = S(3);
  EXPECT_EQ(models::powercube_ik_all(arm, bad).status, Status::invalid_input);
  Pose<S> nan = T;
  nan.translation()(0) = std::numeric_limits<S>::quiet_NaN();
  const auto rn = models::powercube_ik_nearest(arm, nan, q);
  EXPECT_EQ(rn.status, Status::non_finite_input);
  EXPECT_TRUE(detail::all_finite(rn.q));
}

TYPED_TEST(PowerCube, OutOfLimitBranchesAreFlagged) {
  using S = TypeParam;
  // The stock limits are symmetric and the roll joints span more than 2 pi, so every branch of an in-limit pose
  // fits. Restrict the elbow to [-118 deg, 0] and the wrist tilt to [0, 107 deg]: then half the branches cannot.
  const auto stock = models::powercube6<S>();
  auto js = stock.joints();
  auto restrict = [&](int i, S lo, S hi) {
    JointLimits<S> l = js[static_cast<std::size_t>(i)].limits();
    l.lower = lo;
    l.upper = hi;
    js[static_cast<std::size_t>(i)] =
        Joint<S>::revolute(js[static_cast<std::size_t>(i)].origin(), js[static_cast<std::size_t>(i)].axis(), l);
  };
  restrict(2, S(-2.059), S(0));
  restrict(4, S(0), S(1.867));
  const Chain<S, 6> arm(js, stock.tool());
  Eigen::Matrix<S, 6, 1> q;
  q << S(0.3), S(0.5), S(-1.2), S(0.7), S(1.1), S(-0.4);
  const auto all = models::powercube_ik_all(arm, forward_kinematics(arm, q), q);
  ASSERT_EQ(all.status, Status::ok);
  ASSERT_EQ(all.count, 8);
  int in = 0;
  for (int b = 0; b < all.count; ++b) {
    const auto& s = all.solutions[static_cast<std::size_t>(b)];
    EXPECT_EQ(s.within_limits, arm.within_position_limits(s.q));
    EXPECT_EQ(s.within_limits, s.limits.none());  // the per-joint flags of PowerCubeIkSolution
    in += s.within_limits ? 1 : 0;
  }
  EXPECT_GE(in, 1);
  EXPECT_LT(in, 8);
  const auto n = models::powercube_ik_nearest(arm, forward_kinematics(arm, q), q);
  EXPECT_EQ(n.status, Status::ok);
  EXPECT_LT((n.q - q).cwiseAbs().maxCoeff(), IkTol<S>::q);
}

// Regression: powercube_ik_nearest with q_reference = 1e17 on a continuous roll said ok with residual 2.86 (the
// 2 pi equivalent near 1e17 is off by up to 8 rad: 1e17 has no representable neighbour closer than 16). References
// beyond the documented bound are refused; within it, every ok solution satisfies FK to the IK tolerance.
TYPED_TEST(PowerCube, HugeReferenceOnContinuousRollIsRefused) {
  using S = TypeParam;
  const auto stock = models::powercube6<S>();
  auto js = stock.joints();
  const S inf = std::numeric_limits<S>::infinity();
  for (int i : {3, 5}) {  // forearm and wrist roll continuous
    JointLimits<S> l = js[static_cast<std::size_t>(i)].limits();
    l.lower = -inf;
    l.upper = inf;
    js[static_cast<std::size_t>(i)] =
        Joint<S>::revolute(js[static_cast<std::size_t>(i)].origin(), js[static_cast<std::size_t>(i)].axis(), l);
  }
  const Chain<S, 6> arm(js, stock.tool());
  ASSERT_TRUE(arm.valid());
  Eigen::Matrix<S, 6, 1> q;
  q << S(0.3), S(0.5), S(-1.2), S(0.7), S(1.1), S(-0.4);
  const Pose<S> T = forward_kinematics(arm, q);
  const S bound = models::detail_pc::reference_bound<S>();
  const S huge_refs[] = {S(1e17), S(-1e17), S(1.01) * bound, std::numeric_limits<S>::max()};
  for (int j : {3, 5, 0})
    for (S r : huge_refs) {
      Eigen::Matrix<S, 6, 1> ref = q;
      ref(j) = r;
      const auto n = models::powercube_ik_nearest(arm, T, ref);
      EXPECT_EQ(n.status, Status::invalid_input) << "joint " << j << " reference " << r;
      EXPECT_EQ(models::powercube_ik_all(arm, T, ref).status, Status::invalid_input);
      EXPECT_EQ(models::powercube_ik_all(arm, T, ref).count, 0);
    }
  // Up to the bound: ok and exact, the roll joints taking the equivalent nearest the reference.
  S worst_pos = 0, worst_rot = 0;
  int ok = 0;
  for (int j : {3, 5})
    for (S frac : {S(1), S(-1), S(0.999), S(0.5), S(-0.25), S(1e-3), S(1e-6)}) {
      Eigen::Matrix<S, 6, 1> ref = q;
      ref(j) = frac * bound;
      const auto n = models::powercube_ik_nearest(arm, T, ref);
      ASSERT_EQ(n.status, Status::ok) << "joint " << j << " reference " << ref(j);
      ++ok;
      const Pose<S> Tn = forward_kinematics(arm, n.q);
      const S ep = (Tn.translation() - T.translation()).norm();
      const S er = detail::log_so3(Tn.linear() * T.linear().transpose()).norm();
      worst_pos = std::max(worst_pos, ep);
      worst_rot = std::max(worst_rot, er);
      EXPECT_LE(ep, IkTol<S>::pos) << "joint " << j << " reference " << ref(j);
      EXPECT_LE(er, IkTol<S>::rot) << "joint " << j << " reference " << ref(j);
      EXPECT_LE(std::abs(n.q(j) - ref(j)), S(M_PI) * S(1.0001)) << "nearest equivalent";
    }
  std::printf("[ powercube ik ] references up to %.3g rad: %d ok, FK residual <= %.3g m, %.3g rad\n", double(bound), ok,
              double(worst_pos), double(worst_rot));
}

}  // namespace
}  // namespace test
}  // namespace coopkin

using namespace coopkin;
using namespace coopkin::test;

// ---- the nearest-branch fast path of the PowerCube IK, against the search over all branches ---------------------

template <typename S>
void expect_nearest_matches_search(int cases, unsigned seed, int& fast_region_cases) {
  std::mt19937 rng(seed);
  const auto arm = models::powercube6<S>();
  std::uniform_real_distribution<double> u(-1, 1);
  const double noise_levels[] = {1e-6, 0.01, 0.1, 0.5, 1.5, 3.0};
  for (int k = 0; k < cases; ++k) {
    const Vec6<S> q = random_q(arm, rng, 0.0);
    const Pose<S> target = forward_kinematics(arm, q);
    Vec6<S> ref = q;
    const double noise = noise_levels[k % 6];
    for (int i = 0; i < 6; ++i) ref(i) += S(noise * u(rng));
    const auto near = models::powercube_ik_nearest(arm, target, ref);
    const auto all = models::powercube_ik_all(arm, target, ref);
    int best = -1;
    S best_d = 0;
    bool best_in = false;
    for (int i = 0; i < std::max(all.count, 1); ++i) {
      const auto& s = all.solutions[std::size_t(i)];
      const S d = (s.q - ref).squaredNorm();
      if (best < 0 || (s.within_limits && !best_in) || (s.within_limits == best_in && d < best_d)) {
        best = i;
        best_d = d;
        best_in = s.within_limits;
      }
    }
    const auto& s = all.solutions[std::size_t(best)];
    ASSERT_EQ(near.q, s.q) << "case " << k << " noise " << noise;
    if (all.status == Status::ok) {
      EXPECT_EQ(near.status, best_in ? Status::ok : Status::joint_limit) << k;
    }
    if (noise <= 0.1) ++fast_region_cases;
    if (near.status == Status::ok) {
      EXPECT_LE(near.diagnostics.residual_norm, (std::is_same<S, double>::value ? 1e-12 : 1e-4)) << k;
    }
  }
}

TEST(PowerCubeIk, NearestFastPathEqualsTheSearchOverAllBranches) {
  int fast = 0;
  expect_nearest_matches_search<double>(30000, 21, fast);
  expect_nearest_matches_search<float>(10000, 22, fast);
  EXPECT_GT(fast, 10000);
}

TEST(PowerCubeIk, NearestBranchWithAHugeReferenceIsTheSearchResult) {
  auto a = models::powercube6<double>();
  Chain<double, 6>::Joints j = a.joints();
  for (auto& jt : j)
    jt = Joint<double>(jt.type(), jt.origin_rotation(), jt.origin_translation(), jt.axis(), JointLimits<double>{});
  const Chain<double, 6> arm(j, a.tool());
  Vec6<double> q, ref;
  q << 0.85844416222992603, 1.2939163368770252, -1.9539471618767261, 0.10955394809216257, 0.087903445378788581,
      0.45335292527813376;
  ref << 80350.232152374781, 460885.50256857392, -596144.29270705383, -353650.54625698167, -400722.70933599246,
      43736.135479875578;
  const Pose<double> target = forward_kinematics(arm, q);
  const auto near = models::powercube_ik_nearest(arm, target, ref);
  const auto all = models::powercube_ik_all(arm, target, ref);
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < all.count; ++i) best = std::min(best, (all.solutions[std::size_t(i)].q - ref).squaredNorm());
  EXPECT_EQ((near.q - ref).squaredNorm(), best);
}
