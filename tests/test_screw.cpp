// SPDX-License-Identifier: BSD-3-Clause
// The pitch-matched screw coupling (eqs 16-18) and the Stage-4 feed profile: arithmetic, the closed chain under the
// fed grasp, monotone and continuous profiles for any (distance, speed, ramp), refused parameters.
#include "support.hpp"

namespace coopkin {
namespace test {
namespace {

template <typename S>
class ScrewCoupling : public ::testing::Test {};
TYPED_TEST_SUITE(ScrewCoupling, Scalars, ScalarName);
template <typename S>
class ScrewFeedProfile : public ::testing::Test {};
TYPED_TEST_SUITE(ScrewFeedProfile, Scalars, ScalarName);

TYPED_TEST(ScrewCoupling, Arithmetic) {
  using S = TypeParam;
  const ::coopkin::ScrewCoupling<S> c(S(0.002));
  EXPECT_NEAR(c.spin_rate(S(0.001)), S(M_PI), S(1e-6));   // eq 18: pi rad/s
  EXPECT_NEAR(c.feed_distance(S(3)), S(0.006), S(1e-9));  // three turns take 6 mm
  EXPECT_NEAR(c.turns(S(0.006)), S(3), S(1e-6));
  EXPECT_NEAR(c.feed_speed(S(M_PI)), S(0.001), S(1e-9));
  EXPECT_LT(c.theta_dot_for(S(-0.001)), S(0));  // right hand: nut advancing (r_z decreasing) turns negatively
  const ::coopkin::ScrewCoupling<S> l(S(0.002), Handedness::left);
  EXPECT_NEAR(l.theta_dot_for(S(-0.001)), -c.theta_dot_for(S(-0.001)), S(1e-6));
  // The paper's 0.6 pi rad/s quote would need 0.6 mm/s at 2 mm pitch.
  EXPECT_NEAR(c.feed_speed(S(0.6 * M_PI)), S(0.0006), S(1e-9));
}

TYPED_TEST(ScrewFeedProfile, IsPitchMatchedAndStops) {
  using S = TypeParam;
  const ::coopkin::ScrewCoupling<S> c(S(0.002));
  Grasp<S> g0;
  g0.r = Vec3<S>(0, 0, S(0.05));
  for (S ramp : {S(0), S(0.5)}) {
    const ::coopkin::ScrewFeedProfile<S> p(c, g0, S(0.01), S(0.001), ramp);
    EXPECT_NEAR(p.duration(), S(10) + ramp, S(1e-5));
    const S T = p.duration();
    for (S t : {S(0.2), S(1), S(5), S(T - S(0.2))}) {
      const auto g = p.grasp(t);
      // theta follows the feed at every instant (eq 18), including the ramps.
      EXPECT_NEAR(g.theta - g0.theta, c.theta_dot_for(g.r.z() - g0.r.z()), S(1e-5));
      EXPECT_NEAR(g.theta_dot, c.theta_dot_for(g.r_dot.z()), S(1e-5));
      // derivatives are derivatives
      const S h = S(1e-3);
      EXPECT_NEAR(g.r_dot.z(), (p.grasp(t + h).r.z() - p.grasp(t - h).r.z()) / (S(2) * h), S(2e-5));
    }
    const auto end = p.grasp(T + S(1));
    EXPECT_TRUE(p.done(T));
    EXPECT_NEAR(end.r.z(), S(0.04), S(1e-7));
    EXPECT_EQ(end.theta_dot, S(0));
    EXPECT_EQ(end.r_dot.z(), S(0));
    EXPECT_NEAR(std::abs(end.theta - g0.theta), S(5 * 2 * M_PI), S(1e-3));  // 10 mm / 2 mm = 5 turns
  }
}

// The Stage-4 grasp fed through slave_velocity and integrated keeps the closed-chain residual at rounding level
// (only the wrist roll moves, at a constant rate); with the paper's -theta_dot it drifts by 2 theta_dot t.
TEST(ScrewFeedThroughTheSlaveSolve, ClosedChainStaysClosedWithTheCorrectSign) {
  using S = double;
  const auto cell = models::powercube_cell<S>();
  const ::coopkin::ScrewCoupling<S> c(0.002);
  Grasp<S> g0;
  g0.r = Vec3<S>(0, 0, 0.05);
  const ::coopkin::ScrewFeedProfile<S> p(c, g0, 0.01, 0.001);
  Eigen::Matrix<S, 6, 1> qm = bolt_pose_q<S>();
  Eigen::Matrix<S, 6, 1> seed;
  seed << 0.2, 1.2, -1.5, 0.0, 0.3, 0.0;
  const auto s0 = slave_position(cell, ArmState(qm), ArmState(seed), g0);
  ASSERT_TRUE(s0.ok());
  const Pose<S> T0 = forward_kinematics(cell.master(), qm);
  for (bool paper_sign : {false, true}) {
    Eigen::Matrix<S, 6, 1> q2 = qm, q1 = s0.q;
    const S dt = 0.01;
    S worst = 0;
    int opened = 0;  // ticks whose configuration the solve reports open (closed == false)
    for (int k = 0; k * dt < p.duration(); ++k) {
      const S t = k * dt;
      // The master feeds exactly along its tool axis: q2(t) by IK of the straight line, q2dot = J^-1 (v o; 0).
      Pose<S> T2 = T0;
      T2.translation() += p.fed(t) * T0.linear().col(2);
      q2 = inverse_kinematics(cell.master(), q2, T2).q;
      Eigen::Matrix<S, 6, 1> tw = Eigen::Matrix<S, 6, 1>::Zero();
      tw.head<3>() = p.master_feed_speed(t) * T0.linear().col(2);
      const Eigen::Matrix<S, 6, 1> q2dot = jacobian(cell.master(), q2).partialPivLu().solve(tw);
      Grasp<S> g = p.grasp(t);
      if (paper_sign) g.theta_dot = -g.theta_dot;
      // The 10 s feed rolls the slave wrist (j6) past its +-266 deg range at t ~ 1.3 s: this test is about the
      // sign of eq 11, so limits are not checked here (with them, `limits` flags j6, Limit::position).
      CooperationOptions<S> no_limits;
      no_limits.check_limits = false;
      const auto v = slave_velocity(cell, ArmState(q2, q2dot), ArmState(q1), p.grasp(t), no_limits);
      const auto v_sign =
          slave_velocity(cell, ArmState(q2, q2dot), ArmState(q1), g, no_limits);  // the rates integrated below
      ASSERT_TRUE(usable(v_sign.status)) << to_string(v_sign.status) << " t " << t;
      // Against the true grasp the configuration closes the chain, or the result says it does not.
      if (!paper_sign) {
        ASSERT_TRUE(v.ok()) << to_string(v.status) << " t " << t;
      } else if (!v.closed) {
        ++opened;
      }
      worst = std::max(worst, constraint_residual(cell, ArmState(q2), ArmState(q1), p.grasp(t)).norm());
      q1 += dt * v_sign.qdot;
    }
    if (paper_sign) {
      EXPECT_GT(worst, 1.0) << "the -theta_dot variant must break eq 6";
      EXPECT_GT(opened, 900) << "the rate solves must report the chain the paper's sign opens";
    } else {
      EXPECT_LT(worst, 1e-9);
    }
    std::printf("[ stage 4 ] %s sign: max closed-chain residual %.3g over the 10 s feed\n",
                paper_sign ? "paper's -theta_dot" : "+theta_dot", worst);
  }
}

/// Dense-grid check of one profile: fed(t) non-decreasing, continuous (no step larger than the peak speed allows,
/// up to rounding), within [0, d], exactly d from duration() on, and the speed within [0, peak] <= feed_speed.
/// Returns the largest backward step seen (0 when monotone).
template <typename S>
S check_profile(const ::coopkin::ScrewFeedProfile<S>& p, S d, S v, const char* what) {
  const int steps = 20000;
  const S T = p.duration();
  EXPECT_TRUE(std::isfinite(T)) << what;
  const S t_end = T > S(0) ? S(1.1) * T : S(1);
  const S h = t_end / S(steps);
  const S peak = p.peak_speed();
  EXPECT_LE(peak, v) << what;
  EXPECT_GE(peak, S(0)) << what;
  S prev = p.fed(S(0)), worst_back = 0;
  EXPECT_EQ(prev, S(0)) << what;
  const S eps = std::numeric_limits<S>::epsilon();
  int jumps = 0, speed_bad = 0, over = 0;
  for (int k = 1; k <= steps; ++k) {
    const S t = S(k) * h;
    const S f = p.fed(t);
    if (f < prev) worst_back = std::max(worst_back, S(prev - f));
    if (f > d) ++over;
    // continuity: |fed(t) - fed(t - h)| <= peak h, plus rounding of the values themselves
    if (f - prev > peak * h * (S(1) + S(64) * eps) + S(64) * eps * d) ++jumps;
    const S sp = p.master_feed_speed(t);
    if (!(sp >= S(0) && sp <= peak)) ++speed_bad;
    prev = f;
  }
  EXPECT_EQ(worst_back, S(0)) << what << ": fed steps backwards";
  EXPECT_EQ(jumps, 0) << what << ": fed jumps";
  EXPECT_EQ(over, 0) << what << ": fed exceeds the distance";
  EXPECT_EQ(speed_bad, 0) << what << ": speed outside [0, peak]";
  EXPECT_EQ(p.fed(T), d) << what << ": the distance is reached exactly";
  EXPECT_EQ(p.fed(S(2) * T + S(1)), d) << what;
  return worst_back;
}

// Regression: d = 10 mm, v = 1 mm/s, ramp 20 s: the old profile jumped from 7.5 mm back to 2.5 mm at t = 15 s.
TYPED_TEST(ScrewFeedProfile, RampLongerThanFeedIsMonotonic) {
  using S = TypeParam;
  const ::coopkin::ScrewCoupling<S> c(S(0.002));
  Grasp<S> g0;
  g0.r = Vec3<S>(0, 0, S(0.05));
  const S d = S(0.01), v = S(0.001), ramp = S(20);
  const ::coopkin::ScrewFeedProfile<S> p(c, g0, d, v, ramp);
  ASSERT_TRUE(p.valid());
  EXPECT_EQ(p.status(), Status::ok);
  // Triangular: acceleration v / ramp kept, peak sqrt(d v / ramp) = 0.7071 mm/s at t = sqrt(d ramp / v) = 14.14 s.
  EXPECT_NEAR(p.peak_speed(), std::sqrt(S(0.01) * S(0.001) / S(20)), S(1e-6) * v);
  EXPECT_NEAR(p.ramp_duration(), std::sqrt(S(0.01) * S(20) / S(0.001)), S(1e-4));
  EXPECT_NEAR(p.duration(), S(2) * std::sqrt(S(200)), S(1e-4));
  EXPECT_NEAR(p.feed_acceleration(S(1)), v / ramp, S(1e-6) * v / ramp);
  EXPECT_NEAR(p.fed(p.ramp_duration()), d / S(2), S(1e-6) * d);
  // The speed is continuous at the peak and the acceleration is that of the ramp.
  const S tp = p.ramp_duration(), dt = S(1e-3);
  EXPECT_NEAR(p.master_feed_speed(tp - dt), p.master_feed_speed(tp + dt), S(2) * dt * v / ramp * S(1.01));
  check_profile(p, d, v, "d 10 mm, v 1 mm/s, ramp 20 s");
  // Derivatives are derivatives on both ramps, also across the peak.
  for (S t : {S(3), S(14), S(tp), S(15), S(25)}) {
    const S hh = S(1e-2);
    EXPECT_NEAR(p.master_feed_speed(t), (p.fed(t + hh) - p.fed(t - hh)) / (S(2) * hh), S(2e-3) * v) << t;
  }
}

// Regression: a zero feed distance moved +-0.125 mm. It must not move at all, with or without ramps.
TYPED_TEST(ScrewFeedProfile, ZeroFeedDistanceDoesNotMove) {
  using S = TypeParam;
  const ::coopkin::ScrewCoupling<S> c(S(0.002));
  Grasp<S> g0;
  g0.r = Vec3<S>(0, 0, S(0.05));
  g0.theta = S(0.3);
  for (S ramp : {S(0), S(1e-6), S(0.5), S(20), S(1e6)}) {
    const ::coopkin::ScrewFeedProfile<S> p(c, g0, S(0), S(0.001), ramp);
    ASSERT_TRUE(p.valid()) << ramp;
    EXPECT_EQ(p.duration(), S(0)) << ramp;
    for (int k = -10; k <= 1000; ++k) {
      const S t = S(k) * S(0.05);
      const auto g = p.grasp(t);
      ASSERT_EQ(p.fed(t), S(0)) << "ramp " << ramp << " t " << t;
      ASSERT_EQ(g.r, g0.r);
      ASSERT_EQ(g.theta, g0.theta);
      ASSERT_EQ(g.r_dot.norm(), S(0));
      ASSERT_EQ(g.theta_dot, S(0));
      ASSERT_EQ(g.theta_ddot, S(0));
    }
  }
}

// Regression: monotone, continuous, bounded and exact at the end for many (distance, speed, ramp), including zero,
// tiny, huge, trapezoidal and triangular profiles.
TYPED_TEST(ScrewFeedProfile, FedIsMonotonicContinuousAndExactForManyProfiles) {
  using S = TypeParam;
  const ::coopkin::ScrewCoupling<S> c(S(0.002));
  Grasp<S> g0;
  const S tiny = std::is_same<S, double>::value ? S(1e-200) : S(1e-20);
  const S huge = std::is_same<S, double>::value ? S(1e100) : S(1e10);
  const S ds[] = {S(0), tiny, S(1e-9), S(0.01), S(1), huge};
  const S vs[] = {tiny, S(1e-6), S(0.001), S(1), huge};
  const S rs[] = {S(0), tiny, S(1e-3), S(0.5), S(20), huge};
  int checked = 0, triangular = 0, refused = 0;
  for (S d : ds)
    for (S v : vs)
      for (S r : rs) {
        const ::coopkin::ScrewFeedProfile<S> p(c, g0, d, v, r);
        if (!p.valid()) {  // only when the profile itself overflows (duration, acceleration or spin)
          ++refused;
          EXPECT_EQ(p.status(), Status::invalid_input);
          EXPECT_EQ(p.duration(), S(0));
          EXPECT_EQ(p.fed(S(1)), S(0));
          EXPECT_TRUE(p.grasp(S(1)).finite());
          const S dur = d / v + r, acc = r > S(0) ? v / r : S(0);
          const S spin = S(2 * M_PI) / S(0.002) * std::max(d, std::max(v, acc));
          EXPECT_TRUE(!std::isfinite(dur) || !std::isfinite(acc) || !std::isfinite(spin))
              << "refused a representable profile d " << d << " v " << v << " ramp " << r;
          continue;
        }
        char what[128];
        std::snprintf(what, sizeof what, "d %g v %g ramp %g", double(d), double(v), double(r));
        if (r > S(0) && d < v * r) {
          ++triangular;
          EXPECT_LT(p.peak_speed(), v * (S(1) + std::numeric_limits<S>::epsilon())) << what;
        }
        check_profile(p, d, v, what);
        ++checked;
      }
  EXPECT_GT(triangular, 10);
  EXPECT_GT(checked, 100);
  std::printf("[ feed ] %d profiles checked on 20000-step grids (%d triangular), %d refused as overflowing\n", checked,
              triangular, refused);
}

// Negative, NaN and infinite parameters, and profiles that overflow, get a status and hold the start grasp.
TYPED_TEST(ScrewFeedProfile, InvalidParametersGetAStatus) {
  using S = TypeParam;
  const ::coopkin::ScrewCoupling<S> c(S(0.002));
  Grasp<S> g0;
  g0.r = Vec3<S>(0, 0, S(0.05));
  const S nan = std::numeric_limits<S>::quiet_NaN(), inf = std::numeric_limits<S>::infinity();
  const S mx = std::numeric_limits<S>::max(), mn = std::numeric_limits<S>::min();
  struct Case {
    S d, v, r;
    Status expected;
  };
  const Case cases[] = {
      {S(-0.01), S(0.001), S(0), Status::invalid_input},
      {S(0.01), S(0), S(0), Status::invalid_input},
      {S(0.01), S(-1), S(0), Status::invalid_input},
      {S(0.01), S(0.001), S(-1), Status::invalid_input},
      {S(-0), S(0.001), S(-mn), Status::invalid_input},
      {nan, S(0.001), S(0), Status::non_finite_input},
      {S(0.01), nan, S(0), Status::non_finite_input},
      {S(0.01), S(0.001), nan, Status::non_finite_input},
      {inf, S(0.001), S(0), Status::non_finite_input},
      {S(0.01), inf, S(0), Status::non_finite_input},
      {S(0.01), S(0.001), inf, Status::non_finite_input},
      {-inf, S(0.001), S(0), Status::non_finite_input},
      {mx, mn, S(0), Status::invalid_input},                 // duration d / v overflows
      {S(0.01), mx, mn, Status::invalid_input},              // acceleration v / ramp overflows
      {mx / S(2), S(1), mx, Status::invalid_input},          // duration d / v + ramp overflows
      {mx / S(1e3), S(0.001), S(0), Status::invalid_input},  // the spin 2 pi d / P overflows
  };
  for (const Case& k : cases) {
    const ::coopkin::ScrewFeedProfile<S> p(c, g0, k.d, k.v, k.r);
    EXPECT_FALSE(p.valid()) << k.d << " " << k.v << " " << k.r;
    EXPECT_EQ(p.status(), k.expected) << k.d << " " << k.v << " " << k.r;
    EXPECT_EQ(p.duration(), S(0));
    EXPECT_EQ(p.grasp(S(1)).r, g0.r);
    EXPECT_TRUE(p.grasp(S(1)).finite());
  }
  // At their bounds the parameters are accepted: distance 0, ramp 0, the smallest normal speed.
  EXPECT_TRUE(::coopkin::ScrewFeedProfile<S>(c, g0, S(0), S(0.001), S(0)).valid());
  EXPECT_TRUE(::coopkin::ScrewFeedProfile<S>(c, g0, S(1e-3), S(1), S(0)).valid());
  EXPECT_TRUE(::coopkin::ScrewFeedProfile<S>(c, g0, S(0), mn, S(0)).valid());
  // An invalid coupling's status is passed on.
  EXPECT_EQ(::coopkin::ScrewFeedProfile<S>(::coopkin::ScrewCoupling<S>(nan), g0, S(0.01), S(0.001)).status(),
            Status::non_finite_input);
  // NaN time holds the start.
  const ::coopkin::ScrewFeedProfile<S> good(c, g0, S(0.01), S(0.001), S(0.5));
  EXPECT_EQ(good.fed(nan), S(0));
  EXPECT_EQ(good.master_feed_speed(nan), S(0));
  EXPECT_EQ(good.feed_acceleration(nan), S(0));
}

// Regression: ScrewCoupling(1e-310) gave NaN rates with valid() true. A pitch whose 1 / P or 2 pi / P overflows is
// refused with a status; no exceptions, and an invalid coupling commands no motion.
TYPED_TEST(ScrewCoupling, DenormalPitchIsRefused) {
  using S = TypeParam;
  const S mx = std::numeric_limits<S>::max(), mn = std::numeric_limits<S>::min();
  const S denormal_pitch = std::is_same<S, double>::value ? S(1e-310) : S(1e-39);
  for (S pitch : {denormal_pitch, mn / S(4), std::numeric_limits<S>::denorm_min(), S(2) / mx, S(0), S(-0.002), -mn}) {
    const ::coopkin::ScrewCoupling<S> c(pitch);
    EXPECT_FALSE(c.valid()) << pitch;
    EXPECT_EQ(c.status(), Status::invalid_input) << pitch;
    EXPECT_EQ(c.spin_rate(S(0.001)), S(0));
    EXPECT_EQ(c.theta_dot_for(S(0.001)), S(0));
    EXPECT_EQ(c.turns(S(0.01)), S(0));
  }
  for (S pitch :
       {std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity(), -std::numeric_limits<S>::infinity()}) {
    EXPECT_EQ(::coopkin::ScrewCoupling<S>(pitch).status(), Status::non_finite_input) << pitch;
    EXPECT_FALSE(::coopkin::ScrewCoupling<S>(pitch).valid());
  }
  // Valid at the bounds: the smallest normal pitch whose 2 pi / P is finite, and the largest finite pitch.
  for (S pitch : {S(8) / mx, mn * S(1e3) > S(8) / mx ? mn * S(1e3) : S(8) / mx, mx, S(0.002)}) {
    const ::coopkin::ScrewCoupling<S> c(pitch);
    EXPECT_TRUE(c.valid()) << pitch;
    EXPECT_EQ(c.status(), Status::ok);
    EXPECT_TRUE(std::isfinite(c.spin_rate(S(1e-3))));
    EXPECT_TRUE(std::isfinite(c.theta_dot_for(S(1e-3))));
  }
  const ::coopkin::ScrewCoupling<S> bad_hand(S(0.002), static_cast<Handedness>(3));
  EXPECT_EQ(bad_hand.status(), Status::invalid_input);
}

}  // namespace
}  // namespace test
}  // namespace coopkin
