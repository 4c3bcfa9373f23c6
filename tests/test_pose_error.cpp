// SPDX-License-Identifier: BSD-3-Clause
// pose_error (eq 14: the rotation-vector error, expressed in another frame) and the Euler-rate mapping.
#include "support.hpp"

namespace coopkin {
namespace test {
namespace {

template <typename S>
class PoseError : public ::testing::Test {};
TYPED_TEST_SUITE(PoseError, Scalars, ScalarName);

TYPED_TEST(PoseError, IsTheRotationVectorAndChangesFrame) {
  using S = TypeParam;
  const auto arm = models::powercube6<S>();
  const Pose<S> T = forward_kinematics(arm, bolt_pose_q<S>());
  const Pose<S> D = perturbed(T, S(0.0067), S(2 * M_PI / 180));
  const auto e = pose_error(T, D);
  EXPECT_NEAR(e.template head<3>().norm(), S(0.0067), S(1e-6));
  EXPECT_NEAR(e.template tail<3>().norm(), S(2 * M_PI / 180), S(1e-5));
  // exp(e_phi) R_current = R_desired
  const Eigen::Matrix<S, 3, 3> Rr =
      Eigen::AngleAxis<S>(e.template tail<3>().norm(), e.template tail<3>().normalized()) * T.linear();
  EXPECT_LT(rel_err(Rr, D.linear()), S(1e-5));
  // An error measured in a tool frame A, expressed in the base: the same as measuring in the base.
  const Eigen::Matrix<S, 3, 3> R_B_A = T.linear();
  const Pose<S> TA = T.inverse() * T, DA = T.inverse() * D;  // poses in frame A
  const auto eA = pose_error(TA, DA);
  EXPECT_LT(rel_err(express_error(R_B_A, eA), e), S(1e-5));
}

TYPED_TEST(PoseError, EulerErrorMapsThroughTheRateMatrix) {
  using S = TypeParam;
  const Vec3<S> rpy(S(0.3), S(-0.5), S(1.1));
  const Vec3<S> d(S(2e-3), S(-1e-3), S(1.5e-3));
  const Eigen::Matrix<S, 3, 3> R0 = rpy_to_rotation(rpy.x(), rpy.y(), rpy.z());
  const Eigen::Matrix<S, 3, 3> R1 = rpy_to_rotation(S(rpy.x() + d.x()), S(rpy.y() + d.y()), S(rpy.z() + d.z()));
  const Vec3<S> phi = detail::log_so3(R1 * R0.transpose());
  const Vec3<S> mapped = euler_rpy_error_to_rotation_vector(rpy, d);
  EXPECT_LT((mapped - phi).norm(), S(2e-5));  // second order in |d| ~ 3e-3
  EXPECT_GT((d - phi).norm(), S(5e-4));       // raw differences are not the rotation vector
}

}  // namespace
}  // namespace test
}  // namespace coopkin
