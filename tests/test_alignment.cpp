// SPDX-License-Identifier: BSD-3-Clause
// axis_misalignment (eqs 19-20, generalised): eq 19 as a special case, far-apart poses, huge axes.
#include "support.hpp"

namespace coopkin {
namespace test {
namespace {

template <typename S>
class AxisMisalignment : public ::testing::Test {};
TYPED_TEST_SUITE(AxisMisalignment, Scalars, ScalarName);

TYPED_TEST(AxisMisalignment, GeneralisesEq19) {
  using S = TypeParam;
  // Bolt along +y at p2, nut facing it along -y at p1: the generalised offset is eq 19's delta_x.
  Pose<S> bolt = Pose<S>::Identity(), nut = Pose<S>::Identity();
  bolt.linear() = Eigen::AngleAxis<S>(S(-M_PI / 2), Vec3<S>::UnitX()).toRotationMatrix();  // z -> +y
  nut.linear() = Eigen::AngleAxis<S>(S(M_PI / 2), Vec3<S>::UnitX()).toRotationMatrix();    // z -> -y
  bolt.translation() = Vec3<S>(S(0.1), S(0.4), S(0.45));
  nut.translation() = Vec3<S>(S(0.1033), S(0.45), S(0.4442));
  const auto m = axis_misalignment(bolt, nut);
  EXPECT_NEAR(m.offset, axis_misalignment_y<S>(nut.translation(), bolt.translation()), S(1e-7));
  EXPECT_NEAR(m.offset, std::sqrt(S(0.0033 * 0.0033 + 0.0058 * 0.0058)), S(1e-6));
  EXPECT_NEAR(m.axial_gap, S(0.05), S(1e-7));
  EXPECT_NEAR(m.angle, S(0), S(1e-6));
  EXPECT_FALSE(m.fits(S(0.0006)));
  nut.translation() = Vec3<S>(S(0.1002), S(0.45), S(0.4501));
  EXPECT_TRUE(axis_misalignment(bolt, nut).fits(S(0.0006)));
  // Any axis direction: rotate the whole scene; offset and angle are unchanged.
  const Eigen::Matrix<S, 3, 3> Q = rpy_to_rotation(S(0.3), S(-0.7), S(1.2));
  Pose<S> W = Pose<S>::Identity();
  W.linear() = Q;
  W.translation() = Vec3<S>(S(0.2), S(-0.1), S(0.3));
  const auto mr = axis_misalignment(Pose<S>(W * bolt), Pose<S>(W * nut));
  EXPECT_NEAR(mr.offset, axis_misalignment(bolt, nut).offset, S(1e-6));
  // A tilted nut shows as an angle.
  nut.linear() = Eigen::AngleAxis<S>(S(0.05), Vec3<S>::UnitZ()) * nut.linear();
  EXPECT_NEAR(axis_misalignment(bolt, nut).angle, S(0.05), S(1e-5));
  EXPECT_FALSE(axis_misalignment(bolt, nut).fits(S(0.0006), S(0.01)));
}

// Regression: poses at +-1e308 gave a NaN axial_gap with status ok. Far apart but representable: exact lengths; a
// distance that overflows: invalid_input, finite zeros, never fits.
TYPED_TEST(AxisMisalignment, FarApartPosesGiveExactLengthsOrAStatus) {
  using S = TypeParam;
  const S mx = std::numeric_limits<S>::max();
  Pose<S> bolt = Pose<S>::Identity(), nut = Pose<S>::Identity();
  nut.linear() = Eigen::AngleAxis<S>(S(M_PI), Vec3<S>::UnitX()).toRotationMatrix();  // facing the bolt
  for (S far : {S(0.9) * mx, mx, std::is_same<S, double>::value ? S(1e308) : S(3e38)}) {
    bolt.translation() = Vec3<S>(0, 0, -far);
    nut.translation() = Vec3<S>(0, 0, far);
    const auto m = axis_misalignment(bolt, nut);
    EXPECT_EQ(m.status, Status::invalid_input) << far;
    EXPECT_TRUE(std::isfinite(m.axial_gap) && std::isfinite(m.offset) && std::isfinite(m.angle));
    EXPECT_FALSE(m.fits(mx));
    bolt.translation() = Vec3<S>(-far, 0, 0);  // the offset overflows
    nut.translation() = Vec3<S>(far, 0, 0);
    EXPECT_EQ(axis_misalignment(bolt, nut).status, Status::invalid_input) << far;
  }
  // Half the largest value apart along the axis, and off it: representable, so computed exactly.
  const S big = mx / S(4);
  bolt.translation() = Vec3<S>(0, 0, -big);
  nut.translation() = Vec3<S>(0, 0, big);
  auto m = axis_misalignment(bolt, nut);
  ASSERT_EQ(m.status, Status::ok);
  EXPECT_EQ(m.axial_gap, S(2) * big);
  EXPECT_EQ(m.offset, S(0));
  bolt.translation() = Vec3<S>(-big, big, S(1));
  nut.translation() = Vec3<S>(big, -big, S(1) + big);
  m = axis_misalignment(bolt, nut);
  ASSERT_EQ(m.status, Status::ok);
  EXPECT_NEAR(m.axial_gap / big, S(1), S(1e-6));
  EXPECT_NEAR(m.offset / (S(2) * std::sqrt(S(2)) * big), S(1), S(1e-6));
}

// Regression: the axis (0, 0, 1e200) normalised to a zero vector (norm overflows), so perpendicular parts gave angle 0
// and "fit"; a denormal axis was refused as zero. Any finite non-zero axis is a direction.
TYPED_TEST(AxisMisalignment, HugeAxisIsNormalisedNotZero) {
  using S = TypeParam;
  const bool dbl = std::is_same<S, double>::value;
  Pose<S> bolt = Pose<S>::Identity(), nut = Pose<S>::Identity();
  nut.linear() = Eigen::AngleAxis<S>(S(M_PI / 2), Vec3<S>::UnitX()).toRotationMatrix();  // perpendicular parts
  nut.translation() = Vec3<S>(0, 0, S(0.05));
  const auto ref = axis_misalignment(bolt, nut);
  ASSERT_EQ(ref.status, Status::ok);
  EXPECT_NEAR(ref.angle, S(M_PI / 2), S(1e-5));
  for (S k : {dbl ? S(1e200) : S(1e30), dbl ? S(1.3e154) : S(2e19), std::numeric_limits<S>::max(),
              dbl ? S(1e-200) : S(1e-30), std::numeric_limits<S>::denorm_min()}) {
    const auto m = axis_misalignment(bolt, nut, Vec3<S>(0, 0, k));
    ASSERT_EQ(m.status, Status::ok) << k;
    EXPECT_NEAR(m.angle, S(M_PI / 2), S(1e-5)) << k;
    EXPECT_FALSE(m.fits(S(1), S(0.1))) << k << ": perpendicular parts must not fit";
    EXPECT_EQ(m.axial_gap, ref.axial_gap) << k;
    EXPECT_EQ(m.offset, ref.offset) << k;
    // A huge mixed axis is normalised too.
    const auto m2 = axis_misalignment(bolt, nut, Vec3<S>(k, k, -k));
    ASSERT_EQ(m2.status, Status::ok) << k;
    const auto r2 = axis_misalignment(bolt, nut, Vec3<S>(1, 1, -1));
    EXPECT_NEAR(m2.angle, r2.angle, S(1e-5)) << k;
    EXPECT_NEAR(m2.offset, r2.offset, S(1e-6)) << k;
  }
  EXPECT_EQ(axis_misalignment(bolt, nut, Vec3<S>::Zero().eval()).status, Status::invalid_input);
}

}  // namespace
}  // namespace test
}  // namespace coopkin
