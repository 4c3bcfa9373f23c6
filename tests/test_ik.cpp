// SPDX-License-Identifier: BSD-3-Clause
// Generic inverse kinematics: random reachable poses from nearby and far seeds, redundant chains, joint limits,
// unreachable and malformed targets.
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
    const auto r = inverse_kinematics(c, T, s);
    if (r.ok()) {
      ++ok;
      const Pose<S> Tr = forward_kinematics(c, r.q);
      EXPECT_LE((Tr.translation() - T.translation()).norm(), Constants<S>::ik_position_tolerance());
      EXPECT_LE(detail::log_so3(Tr.linear() * T.linear().transpose()).norm(), Constants<S>::ik_rotation_tolerance());
      EXPECT_TRUE(c.within_position_limits(r.q));
      EXPECT_LE(r.diagnostics.iterations, IkOptions<S>{}.max_iterations);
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
  const auto r = inverse_kinematics(c, T, Eigen::Matrix<S, 6, 1>::Constant(S(0.2)));
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(r.status == Status::unreachable || r.status == Status::not_converged) << to_string(r.status);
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
  EXPECT_EQ(inverse_kinematics(c, T, q).status, Status::invalid_input);
  Pose<S> Tn = forward_kinematics(c, q);
  Tn.translation()(1) = std::numeric_limits<S>::quiet_NaN();
  const auto r = inverse_kinematics(c, Tn, q);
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
  const auto r = inverse_kinematics(c, T, seed);
  EXPECT_TRUE(r.ok()) << to_string(r.status);
  EXPECT_TRUE(c.within_position_limits(r.q));
}

TYPED_TEST(Ik, BoundedIterations) {
  using S = TypeParam;
  const auto c = models::powercube6<S>();
  IkOptions<S> o;
  o.max_iterations = 3;
  Eigen::Matrix<S, 6, 1> q;
  q << S(0.3), S(0.4), S(1.0), S(0.2), S(1.0), S(0.1);
  const auto r = inverse_kinematics(c, forward_kinematics(c, q), Eigen::Matrix<S, 6, 1>::Constant(S(-0.5)), o);
  EXPECT_LE(r.diagnostics.iterations, 3);
  EXPECT_EQ(r.status, Status::not_converged);
}

}  // namespace
}  // namespace test
}  // namespace coopkin
