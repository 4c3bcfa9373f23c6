// SPDX-License-Identifier: BSD-3-Clause
// Forward kinematics, Jacobian, Jdot*qdot and tool acceleration against an independent FK product and against
// central finite differences, for several chains, in float and double.
#include <cmath>
#include <limits>
#include <random>

#include "support.hpp"

#include "naive_fk.hpp"
#include <unsupported/Eigen/AutoDiff>

namespace coopkin {
namespace test {
namespace {

template <typename S>
class Kinematics : public ::testing::Test {};
TYPED_TEST_SUITE(Kinematics, Scalars, ScalarName);

template <typename S, int N>
void check_chain(const Chain<S, N>& c, unsigned seed) {
  std::mt19937 rng(seed);
  const S h = Tol<S>::fd_step;
  for (int trial = 0; trial < 200; ++trial) {
    const auto q = random_q(c, rng);
    const auto qd = random_vec<S, N>(c.size(), rng, 1.0);
    const auto qdd = random_vec<S, N>(c.size(), rng, 1.0);

    // FK against the plain transform product.
    const Pose<S> T = forward_kinematics(c, q);
    const Pose<S> Tn = naive_fk(c, q);
    ASSERT_LT(rel_err(T.matrix(), Tn.matrix()), Tol<S>::fk_exact) << "trial " << trial;

    // Jacobian: each column against FK differences; pose_and_jacobian equals the separate calls.
    const auto J = jacobian(c, q);
    Eigen::Matrix<S, 6, N> Jfd(6, c.size());
    for (int i = 0; i < c.size(); ++i) {
      Eigen::Matrix<S, N, 1> e = Eigen::Matrix<S, N, 1>::Zero(c.size());
      e(i) = S(1);
      Jfd.col(i) = fd_twist(c, q, e, h);
    }
    ASSERT_LT(rel_err(J, Jfd), Tol<S>::jacobian) << "trial " << trial << "\n" << J << "\n\n" << Jfd;
    const auto pj = pose_and_jacobian(c, q);
    ASSERT_EQ(pj.jacobian, J);
    ASSERT_TRUE(pj.pose.matrix() == T.matrix());

    // Twist without forming J.
    ASSERT_LT(rel_err(tool_twist(c, q, qd), J * qd), 10 * Tol<S>::fk_exact);

    // Jdot qdot = d/dt (J(q + t qd)) qd.
    const Eigen::Matrix<S, N, 1> qp = q + h * qd, qm = q - h * qd;
    const Vec6<S> jdqd_fd = (jacobian(c, qp) - jacobian(c, qm)) / (S(2) * h) * qd;
    ASSERT_LT(rel_err(jacobian_dot_times_qdot(c, q, qd), jdqd_fd), Tol<S>::jacobian) << "trial " << trial;
    // The full dJ/dt matrix, column by column, and its product with qdot.
    const Eigen::Matrix<S, 6, N> Jd_fd = (jacobian(c, qp) - jacobian(c, qm)) / (S(2) * h);
    const Eigen::Matrix<S, 6, N> Jd = jacobian_derivative(c, q, qd);
    ASSERT_LT(rel_err(Jd, Jd_fd), Tol<S>::jacobian) << "trial " << trial;
    ASSERT_LT(rel_err(Vec6<S>(Jd * qd), jacobian_dot_times_qdot(c, q, qd)), 10 * Tol<S>::fk_exact);

    // Tool acceleration = d/dt (J(q(t)) qdot(t)) along q(t) = q + t qd + t^2/2 qdd.
    auto twist_at = [&](S t) {
      const Eigen::Matrix<S, N, 1> qt = q + t * qd + S(0.5) * t * t * qdd;
      const Eigen::Matrix<S, N, 1> qdt = qd + t * qdd;
      return Vec6<S>(jacobian(c, qt) * qdt);
    };
    const Vec6<S> acc_fd = (twist_at(h) - twist_at(-h)) / (S(2) * h);
    ASSERT_LT(rel_err(tool_acceleration(c, q, qd, qdd), acc_fd), Tol<S>::jacobian) << "trial " << trial;
  }
}

TYPED_TEST(Kinematics, SkewSixR) { check_chain(skew_6r<TypeParam>(), 1u); }
TYPED_TEST(Kinematics, WithPrismatic) { check_chain(mixed_6<TypeParam>(), 2u); }
TYPED_TEST(Kinematics, SevenR) { check_chain(arm_7r<TypeParam>(), 3u); }
TYPED_TEST(Kinematics, PowerCube) { check_chain(models::powercube6<TypeParam>(), 4u); }

TYPED_TEST(Kinematics, DynamicSizeMatchesFixed) {
  using S = TypeParam;
  const auto c = skew_6r<S>();
  typename Chain<S, Eigen::Dynamic>::Joints js(c.joints().begin(), c.joints().end());
  const Chain<S, Eigen::Dynamic> d(js, c.tool());
  std::mt19937 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    const auto q = random_q(c, rng);
    const auto qd = random_vec<S, 6>(6, rng, 1.0);
    const Eigen::Matrix<S, Eigen::Dynamic, 1> qx = q, qdx = qd;
    EXPECT_TRUE(forward_kinematics(d, qx).matrix() == forward_kinematics(c, q).matrix());
    EXPECT_TRUE(jacobian(d, qx) == jacobian(c, q));
    EXPECT_TRUE(jacobian_dot_times_qdot(d, qx, qdx) == jacobian_dot_times_qdot(c, q, qd));
  }
}

TYPED_TEST(Kinematics, ValidityFlags) {
  using S = TypeParam;
  EXPECT_TRUE(skew_6r<S>().valid());
  JointLimits<S> bad{S(1), S(-1), S(1), S(1)};
  auto j_bad_limits = Joint<S>::revolute(Pose<S>::Identity(), Vec3<S>::UnitZ(), bad);
  EXPECT_FALSE(j_bad_limits.valid());
  auto j_zero_axis = Joint<S>::revolute(Pose<S>::Identity(), Vec3<S>::Zero());
  EXPECT_FALSE(j_zero_axis.valid());
  Pose<S> skewed = Pose<S>::Identity();
  skewed.linear()(0, 1) = S(0.3);
  auto j_bad_origin = Joint<S>::revolute(skewed, Vec3<S>::UnitZ());
  EXPECT_FALSE(j_bad_origin.valid());
  auto j_nan = Joint<S>::prismatic(Pose<S>::Identity(), Vec3<S>(std::numeric_limits<S>::quiet_NaN(), 0, 1));
  EXPECT_FALSE(j_nan.valid());
  auto c = skew_6r<S>();
  auto js = c.joints();
  js[3] = j_zero_axis;
  Chain<S, 6> broken(js, c.tool());
  EXPECT_FALSE(broken.valid());
  EXPECT_EQ(broken.first_invalid_joint(), 3);
}

// Regression: a joint axis that is not +-x/+-y/+-z was silently replaced by +z (the fast-path index
// started at 2 and was never reset), and naive_fk above shared the mistake because it reads joint.axis(). Checked
// here against the axis the user passed in, not the stored one.
TYPED_TEST(Kinematics, SkewAxisIsNotReplacedByZ) {
  using S = TypeParam;
  const Vec3<S> given(S(0.2), S(1), S(-0.1));
  const auto j = Joint<S>::revolute(pose_xyz_rpy<S>(0.1, 0.2, 0.3, 0.1, 0.2, 0.3), given);
  EXPECT_EQ(j.axis_index(), -1);
  EXPECT_LT(rel_err(j.axis(), Vec3<S>(given.normalized())), 4 * Constants<S>::epsilon());
  typename Chain<S, 1>::Joints js{j};
  const Chain<S, 1> c(js);
  const S q = S(0.7);
  const Pose<S> T = forward_kinematics(c, Eigen::Matrix<S, 1, 1>(q));
  const Eigen::Matrix<S, 3, 3> R_expected =
      rpy_to_rotation(S(0.1), S(0.2), S(0.3)) * Eigen::AngleAxis<S>(q, given.normalized()).toRotationMatrix();
  EXPECT_LT(rel_err(T.linear(), R_expected), Tol<S>::fk_exact);
  // Coordinate axes (either sign) still take the fast path, and a huge finite axis normalises instead of
  // overflowing to a zero axis.
  EXPECT_EQ(Joint<S>::revolute(Pose<S>::Identity(), Vec3<S>(0, -3, 0)).axis_index(), 1);
  EXPECT_EQ(Joint<S>::revolute(Pose<S>::Identity(), Vec3<S>(0, -3, 0)).axis_sign(), -1);
  const S huge = std::numeric_limits<S>::max() / S(4);
  const auto jh = Joint<S>::revolute(Pose<S>::Identity(), Vec3<S>(huge, huge, 0));
  EXPECT_TRUE(jh.valid());
  EXPECT_LT(rel_err(jh.axis(), Vec3<S>(Vec3<S>(1, 1, 0).normalized())), 4 * Constants<S>::epsilon());
  const S tiny = std::numeric_limits<S>::denorm_min();
  EXPECT_TRUE(Joint<S>::revolute(Pose<S>::Identity(), Vec3<S>(0, 0, tiny)).valid());
  EXPECT_EQ(Joint<S>::revolute(Pose<S>::Identity(), Vec3<S>(0, 0, tiny)).axis_index(), 2);
}

// Eigen::AutoDiffScalar compiles through forward_kinematics and jacobian, and its derivatives of the FK position
// equal the linear rows of jacobian() (an independent check of those rows).
TEST(AutoDiff, ForwardKinematicsAndJacobian) {
  using AD = Eigen::AutoDiffScalar<Eigen::Matrix<double, 6, 1>>;
  const auto c = skew_6r<double>();
  const Chain<AD, 6> cad = c.template cast<AD>();
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const auto q = random_q(c, rng);
    Eigen::Matrix<AD, 6, 1> qa;
    for (int i = 0; i < 6; ++i) qa(i) = AD(q(i), 6, i);
    const Pose<AD> T = forward_kinematics(cad, qa);
    const Eigen::Matrix<AD, 6, 6> Jad = jacobian(cad, qa);
    const auto J = jacobian(c, q);
    for (int r = 0; r < 3; ++r)
      for (int i = 0; i < 6; ++i) EXPECT_NEAR(T.translation()(r).derivatives()(i), J(r, i), 1e-12);
    for (int r = 0; r < 6; ++r)
      for (int i = 0; i < 6; ++i) EXPECT_NEAR(Jad(r, i).value(), J(r, i), 1e-14);
  }
}

using naive::compare_with_naive;
using naive::kFree;
using naive::kPi;
using naive::RawJoint;

// ---- Against an independent FK (tests/naive_fk.hpp), on chains not in the corpus
// --------------------------------------------

TEST(KinematicsNaiveFk, AxesAtTheSnapToleranceAndFlippedRpyMatchNaiveFk) {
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

TEST(KinematicsNaiveFk, PrismaticWristAndZeroLengthLinksMatchNaiveFk) {
  const std::vector<RawJoint> js = {
      {false, {0, 0, 0}, {0, 0, 0}, {0, 0, 1}, kFree},  // zero-length link
      {false, {0, 0, 0}, {0, 0, 0}, {0, 1, 0}, kFree},  // zero-length link again
      {false, {0.4, 0, 0}, {0, 0.3, 0}, {0, 1, 0}, kFree},
      {true, {0, 0, 0}, {0, 0, 0}, {1, 0, 0}, kFree},          // prismatic wrist
      {true, {0, 0, 0}, {0.2, 0, 0}, {0.3, 0.4, 0.5}, kFree},  // skew prismatic, zero-length
      {true, {0, 0, 0}, {0, 0, 0}, {0, 0, -1}, kFree},
  };
  const Pose<double> tool = Pose<double>::Identity();
  compare_with_naive<6>(js, tool, "prismatic wrist, 0-length", 1e-13, 1e-8);
  compare_with_naive<Eigen::Dynamic>(js, tool, "prismatic wrist, 0-length", 1e-13, 1e-8);
}

/// A joint with lower = upper = +inf allows no finite position: it is not valid().
TEST(ChainValidity, InfiniteEqualLimitsAreInvalid) {
  const JointLimits<double> both_inf{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
                                     1, 1};
  const auto j = Joint<double>::revolute(Pose<double>::Identity(), Eigen::Vector3d::UnitZ(), both_inf);
  EXPECT_FALSE(j.valid()) << "lower = upper = +inf: no finite position is allowed";
}

// ---- Near-orthonormal origins: each joint is accepted, their product is not ----------------------------------------

/// DH-style origins whose Rx(alpha) entries were written with 6 significant digits (cos(pi/2) = 0, sin = 1, but
/// cos(pi/4) = 0.707107): each origin passes is_rotation (tolerance 1e-6), the chain is valid, but the tool
/// rotation of FK drifts further from orthonormal with every joint and the library's own FK output is then refused
/// as an IK target (invalid_input) and as a slave base.
TEST(ChainValidity, AcceptedNearRotationsGiveAnFkThatIkAccepts) {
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

}  // namespace
}  // namespace test
}  // namespace coopkin

using namespace coopkin;
using namespace coopkin::test;

// ---- detail::sincos, the kinematics' sine and cosine ------------------------------------------------------------

namespace {
/// Distance in units in the last place between a and the reference r (r taken in double, then rounded to S).
template <typename S>
double ulps(S a, double r) {
  const S rs = S(r);
  if (a == rs) return 0;
  const double ulp = double(std::nextafter(std::fabs(rs), std::numeric_limits<S>::infinity())) - double(std::fabs(rs));
  return std::fabs(double(a) - r) / ulp;
}

template <typename S>
void expect_sincos_accurate(double range, int cases, double max_ulps, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> wide(-range, range), narrow(-4.0, 4.0);
  double worst = 0;
  for (int k = 0; k < cases; ++k) {
    const S x = S(k % 2 ? wide(rng) : narrow(rng));
    S s, c;
    detail::sincos(x, s, c);
    // Absolute error near a zero of sin/cos is what FK sees: compare in ulps of max(|ref|, 2^-10).
    const double rs = std::sin(double(x)), rc = std::cos(double(x));
    const double floor_ulp = double(std::numeric_limits<S>::epsilon()) / 1024;
    auto err = [&](S v, double ref) {
      return std::max(std::fabs(ref), 1.0 / 1024) == std::fabs(ref) ? ulps(v, ref)
                                                                    : std::fabs(double(v) - ref) / floor_ulp;
    };
    worst = std::max({worst, err(s, rs), err(c, rc)});
    ASSERT_LE(err(s, rs), max_ulps) << "sin(" << x << ")";
    ASSERT_LE(err(c, rc), max_ulps) << "cos(" << x << ")";
  }
  std::printf("  sincos<%s> on |x| <= %g: worst %.2f ulp over %d cases\n",
              std::is_same<S, double>::value ? "double" : "float", range, worst, cases);
}
}  // namespace

TEST(SinCos, WithinTwoAndAHalfUlpOfTheLibraryOnTheFastRangeAndExactOutside) {
  expect_sincos_accurate<double>(1e5, 2000000, 2.5, 41);
  expect_sincos_accurate<double>(10, 1000000, 1.5, 43);  // joint angles: 1.0 ulp measured
  expect_sincos_accurate<float>(1e3, 2000000, 2.5, 42);
  // Quadrant boundaries and special values.
  for (double x : {0.0, -0.0, 1e-300, M_PI / 4, M_PI / 2, M_PI, 3 * M_PI / 2, -M_PI / 2, 1e5, -1e5}) {
    double s, c;
    detail::sincos(x, s, c);
    EXPECT_LE(std::fabs(s - std::sin(x)), 4e-16 * std::max(1.0, std::fabs(x))) << x;
    EXPECT_LE(std::fabs(c - std::cos(x)), 4e-16 * std::max(1.0, std::fabs(x))) << x;
  }
  // Beyond the fast range, and NaN / Inf: exactly the library's answer.
  for (double x : {1e5 * 1.0000001, -3e7, 1e300, std::numeric_limits<double>::infinity(),
                   std::numeric_limits<double>::quiet_NaN()}) {
    double s, c;
    detail::sincos(x, s, c);
    const double rs = std::sin(x), rc = std::cos(x);
    EXPECT_TRUE((s == rs || (std::isnan(s) && std::isnan(rs))) && (c == rc || (std::isnan(c) && std::isnan(rc)))) << x;
  }
  float s, c;
  detail::sincos(2e3f, s, c);
  EXPECT_EQ(s, std::sin(2e3f));
  EXPECT_EQ(c, std::cos(2e3f));
}

// Regressions found by an independent review (its reproducers, reduced).
