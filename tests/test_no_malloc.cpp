// SPDX-License-Identifier: BSD-3-Clause
// Zero heap allocations on the real-time paths for fixed N: Eigen's runtime malloc guard is switched off around
// every call (an allocation would abort the test through eigen_assert).
#define EIGEN_RUNTIME_NO_MALLOC
#include "support.hpp"

namespace coopkin {
namespace test {
namespace {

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
    sink += slave_target(pair, qm, g).translation().sum();
    sink += constraint_residual(pair, qm, qs, g).sum();
    sink += slave_velocity(pair, qm, qd, qs, g).qdot.sum();
    sink += slave_velocity(pair, qm, qd, qsing, g).qdot.sum();
    sink += slave_acceleration(pair, qm, qd, qdd, qs, qd, g).qddot.sum();
    sink += slave_acceleration(pair, qm, qd, qdd, qsing, qd, g).qddot.sum();
    {
      const ArmState<S, 6> ms(qm, qd, qdd), ss(qs, qd), ssing(qsing, qd);
      sink += slave_rates(pair, ms, ss, g).qddot.sum();
      sink += slave_rates(pair, ms, ssing, g).qddot.sum();
      sink += slave_acceleration(pair, ms, ss, g).qddot.sum();
      const auto ts = slave_time_scaling(pair, ms, qs, g, S(0.7));
      sink += ts.qddot_nominal.sum() + ts.max_scale + ts.sdot_max;
      sink += slave_time_scaling(pair, ms, qsing, g, S(0.7)).qdot_nominal.sum();  // singular: the SVD path
    }
    sink += inverse_kinematics(pair.slave(), target, Eigen::Matrix<S, 6, 1>(qs + qd)).q.sum();
    sink += inverse_kinematics(c7, target7, seed7).q.sum();
    sink += slave_position(pair, qm, g, qs).q.sum();
    {  // the restart path: a tolerance never met, so every restart runs (bounded by the total)
      IkOptions<S> o;
      o.position_tolerance = std::numeric_limits<S>::min();
      o.max_total_iterations = 60;
      sink += inverse_kinematics(c7, target7, Eigen::Matrix<S, 7, 1>::Zero().eval(), o).q.sum();
    }
  }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_TRUE(std::isfinite(double(sink)));
}

}  // namespace
}  // namespace test
}  // namespace coopkin
