// SPDX-License-Identifier: BSD-3-Clause
// The marker feedback math: Kabsch fit of a body pose from noisy markers, tracker registration, marker offsets,
// refused tolerances.
#include "support.hpp"

namespace coopkin {
namespace test {
namespace {

template <typename S>
class MarkerFit : public ::testing::Test {};
TYPED_TEST_SUITE(MarkerFit, Scalars, ScalarName);

TYPED_TEST(MarkerFit, KabschRecoversPoseFromNoisyMarkers) {
  using S = TypeParam;
  Eigen::Matrix<S, 3, 4> body;
  body << S(0.033), S(-0.02), S(0.01), S(0.0), S(-0.034), S(0.03), S(0.02), S(-0.03), S(-0.004), S(0.01), S(0.04),
      S(0.02);
  Pose<S> truth = make_pose<S>(Vec3<S>(S(0.1), S(0.4), S(0.45)), Vec3<S>(S(0.2), S(-0.4), S(1.0)));
  std::mt19937 rng(31);
  std::normal_distribution<double> noise(0.0, 1e-4);  // 0.1 mm RMS per coordinate
  Eigen::Matrix<S, 3, 4> meas;
  for (int i = 0; i < 4; ++i) meas.col(i) = truth * Vec3<S>(body.col(i));
  const Eigen::Matrix<S, 3, 4> exact = meas;
  for (int i = 0; i < 4; ++i)
    for (int r = 0; r < 3; ++r) meas(r, i) += S(noise(rng));
  const auto fit = body_pose_from_markers(body, meas);
  ASSERT_EQ(fit.status, Status::ok);
  EXPECT_LT((fit.pose.translation() - truth.translation()).norm(), S(3e-4));
  EXPECT_GT(fit.rms_error, S(2e-5));
  EXPECT_LT(fit.rms_error, S(3e-4));
  const auto fit_exact = body_pose_from_markers(body, exact);
  EXPECT_LT(rel_err(fit_exact.pose.matrix(), truth.matrix()), S(1e-5));
  // A missing marker (NaN, as NDI's BAD_FLOAT maps) is skipped; three remain.
  Eigen::Matrix<S, 3, 4> missing = exact;
  missing.col(1).setConstant(std::numeric_limits<S>::quiet_NaN());
  const auto fm = body_pose_from_markers(body, missing);
  EXPECT_EQ(fm.status, Status::ok);
  EXPECT_EQ(fm.points_used, 3);
  // Two markers, or collinear markers: rejected.
  EXPECT_EQ(body_pose_from_markers(body, exact, 0x3u).status, Status::invalid_input);
  Eigen::Matrix<S, 3, 4> line;
  for (int i = 0; i < 4; ++i) line.col(i) = Vec3<S>(S(0.01) * S(i), S(0.02) * S(i), S(-0.01) * S(i));
  Eigen::Matrix<S, 3, 4> line_meas;
  for (int i = 0; i < 4; ++i) line_meas.col(i) = truth * Vec3<S>(line.col(i));
  EXPECT_EQ(body_pose_from_markers(line, line_meas).status, Status::invalid_input);
}

TYPED_TEST(MarkerFit, TrackerRegistrationAndMarkerOffset) {
  using S = TypeParam;
  // The tracker frame is somewhere; the tool marker is touched at 6 commanded poses of the arm.
  const Pose<S> base_T_tracker = make_pose<S>(Vec3<S>(S(1.2), S(-0.3), S(0.8)), Vec3<S>(S(0.1), S(0.2), S(2.5)));
  const auto arm = models::powercube6<S>();
  const Vec3<S> marker(S(0.033), S(-0.034), S(-0.004));
  std::mt19937 rng(41);
  Eigen::Matrix<S, 3, 6> in_base, in_tracker;
  for (int i = 0; i < 6; ++i) {
    const auto q = random_q(arm, rng, 0.5);
    const Pose<S> T = forward_kinematics(arm, q);
    in_base.col(i) = marker_position(T, marker);
    in_tracker.col(i) = base_T_tracker.inverse() * Vec3<S>(in_base.col(i));
    EXPECT_LT(
        (tool_origin_from_marker(Vec3<S>(in_base.col(i)), Eigen::Matrix<S, 3, 3>(T.linear()), marker) - T.translation())
            .norm(),
        S(1e-6));
  }
  const auto reg = register_tracker(in_tracker, in_base);
  ASSERT_EQ(reg.status, Status::ok);
  EXPECT_LT(rel_err(reg.pose.matrix(), base_T_tracker.matrix()), S(1e-5));
  EXPECT_LT(reg.rms_error, S(1e-5));
}

// Regression: a negative collinear_tolerance let collinear markers fit. Tolerances outside [sqrt(eps), 1) are refused.
TYPED_TEST(MarkerFit, NegativeCollinearToleranceIsRefused) {
  using S = TypeParam;
  const Pose<S> truth = make_pose<S>(Vec3<S>(S(0.1), S(0.4), S(0.45)), Vec3<S>(S(0.2), S(-0.4), S(1.0)));
  Eigen::Matrix<S, 3, 4> line, line_meas, body, meas;
  for (int i = 0; i < 4; ++i) line.col(i) = Vec3<S>(S(0.01) * S(i), S(0.02) * S(i), S(-0.01) * S(i));
  body << S(0.033), S(-0.02), S(0.01), S(0.0), S(-0.034), S(0.03), S(0.02), S(-0.03), S(-0.004), S(0.01), S(0.04),
      S(0.02);
  for (int i = 0; i < 4; ++i) {
    line_meas.col(i) = truth * Vec3<S>(line.col(i));
    meas.col(i) = truth * Vec3<S>(body.col(i));
  }
  const S lo = std::sqrt(std::numeric_limits<S>::epsilon());
  for (S tol : {S(-1), S(-1e-3), -lo, S(0), lo / S(2), S(1e-30), S(1), S(2), std::numeric_limits<S>::quiet_NaN(),
                std::numeric_limits<S>::infinity(), -std::numeric_limits<S>::infinity()}) {
    EXPECT_EQ(fit_rigid_transform(line, line_meas, 0xffffffffu, tol).status, Status::invalid_input) << tol;
    const auto f = fit_rigid_transform(body, meas, 0xffffffffu, tol);
    EXPECT_EQ(f.status, Status::invalid_input) << tol << ": an invalid tolerance is refused for any markers";
    EXPECT_TRUE(f.pose.matrix().allFinite());
  }
  for (S tol : {lo, S(1e-3), S(0.1)}) {
    EXPECT_EQ(fit_rigid_transform(line, line_meas, 0xffffffffu, tol).status, Status::invalid_input) << tol;
    const auto f = fit_rigid_transform(body, meas, 0xffffffffu, tol);
    EXPECT_EQ(f.status, Status::ok) << tol;
    EXPECT_LT(rel_err(f.pose.matrix(), truth.matrix()), S(1e-5));
  }
}

}  // namespace
}  // namespace test
}  // namespace coopkin
