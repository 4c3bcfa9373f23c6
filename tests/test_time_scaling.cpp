// SPDX-License-Identifier: BSD-3-Clause
// slave_time_scaling (time_scaling.hpp, docs/math.md "Limit-aware time scaling") against brute force, not against
// its own formula: the explicitly time-scaled master state (q, s q', s^2 q'' + sdot q') and grasp go through
// slave_velocity / slave_acceleration / slave_rates, whose results must be s V and s^2 A + sdot V; max_scale and the
// sdot interval must agree with fine scans of s and sdot judged by slave_rates' own limit flags (limit_horizon 0).
// Pairs: a 6 + 6 pair (PowerCube master, skew 6R slave) and a 6 + 7 pair (7R slave), in double and float; bounds of
// the inputs; fixed against run-time sizes.
#include <algorithm>
#include <cstdio>
#include <limits>
#include <vector>

#include "support.hpp"

namespace coopkin {
namespace test {

// Outside the anonymous namespace: a build that runs the typed tests in double only (COOPKIN_TEST_DOUBLE_ONLY)
// leaves the float tolerances unused.
template <typename S>
struct TsTol;
template <>
struct TsTol<double> {
  static constexpr double identity = 1e-10;  // relative, s V and s^2 A + sdot V against the scaled solves
  static constexpr int scale_grid = 100000;  // points of the s scan over [0, 1]
  static constexpr int sdot_grid = 20000;    // points of the sdot scan
  static constexpr double boundary = 1e-9;   // relative slack of a scanned boundary beyond one grid step
  static constexpr double above = 1e-6;      // relative step above max_scale where the limit must be flagged
};
template <>
struct TsTol<float> {
  static constexpr float identity = 2e-4f;
  static constexpr int scale_grid = 20000;
  static constexpr int sdot_grid = 5000;
  static constexpr float boundary = 2e-3f;
  static constexpr float above = 2e-3f;
};

namespace {

template <typename S>
class TimeScalingTest : public ::testing::Test {};
TYPED_TEST_SUITE(TimeScalingTest, Scalars, ScalarName);

/// The master state at scale s and path acceleration sdot: (q, s q', s^2 q'' + sdot q').
template <typename S, int N>
ArmState<S, N> scaled(const ArmState<S, N>& m, S s, S sd) {
  return ArmState<S, N>(m.q, JointVector<S, N>(s * m.qdot), JointVector<S, N>(s * s * m.qddot + sd * m.qdot));
}
/// The grasp at scale s and path acceleration sdot.
template <typename S>
Grasp<S> scaled(const Grasp<S>& g, S s, S sd) {
  Grasp<S> h = g;
  h.r_dot = s * g.r_dot;
  h.r_ddot = s * s * g.r_ddot + sd * g.r_dot;
  h.theta_dot = s * g.theta_dot;
  h.theta_ddot = s * s * g.theta_ddot + sd * g.theta_dot;
  return h;
}

/// The chain with other speed and acceleration limits (position limits kept).
template <typename S, int N>
Chain<S, N> with_limits(const Chain<S, N>& c, const JointVector<S, N>& vel, const JointVector<S, N>& acc) {
  auto js = c.joints();
  for (int i = 0; i < c.size(); ++i) {
    const Joint<S>& j = c.joint(i);
    const JointLimits<S> l{j.limits().lower, j.limits().upper, vel(i), acc(i)};
    js[static_cast<std::size_t>(i)] = Joint<S>(j.type(), j.origin_rotation(), j.origin_translation(), j.axis(), l);
  }
  return Chain<S, N>(js, c.tool());
}

/// One random instant of a nominal plan: the pair (slave base placed so that the chain is closed), master (q, q',
/// q''), slave joints, grasp with derivatives w.r.t. plan time.
template <typename S, int NM, int NS>
struct Instant {
  CooperativePair<S, NM, NS> pair;
  ArmState<S, NM> master;
  JointVector<S, NS> qs;
  Grasp<S> grasp;
};

template <typename S, int NM, int NS>
Instant<S, NM, NS> random_instant(const Chain<S, NM>& m, const Chain<S, NS>& sl, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  Instant<S, NM, NS> in;
  in.master = ArmState<S, NM>(random_q(m, rng, 0.3), random_vec<S, NM>(m.size(), rng, 0.5),
                              random_vec<S, NM>(m.size(), rng, 1.0));
  in.qs = random_q(sl, rng, 0.3);
  in.grasp.r = Vec3<S>(S(0.03 * u(rng)), S(0.03 * u(rng)), S(0.05 + 0.03 * u(rng)));
  in.grasp.r_dot = Vec3<S>(S(0.02 * u(rng)), S(0.02 * u(rng)), S(0.02 * u(rng)));
  in.grasp.r_ddot = Vec3<S>(S(0.05 * u(rng)), S(0.05 * u(rng)), S(0.05 * u(rng)));
  in.grasp.theta = S(u(rng));
  in.grasp.theta_dot = S(0.5 * u(rng));
  in.grasp.theta_ddot = S(u(rng));
  Pose<S> T21 = Pose<S>::Identity();
  T21.linear() = relative_rotation(in.grasp.theta);
  T21.translation() = in.grasp.r;
  const Pose<S> base = forward_kinematics(m, in.master.q) * T21 * forward_kinematics(sl, in.qs).inverse();
  in.pair = CooperativePair<S, NM, NS>(m, sl, base);
  return in;
}

/// Options of the brute-force checks: flags of the current state only (no look-ahead), no feedback.
template <typename S>
CooperationOptions<S> brute_options() {
  CooperationOptions<S> o;
  o.limit_horizon = S(0);
  o.check_limits = true;
  return o;
}

/// slave_rates' flags for the explicitly scaled inputs at (s, sdot), slave qdot = s V.
template <typename S, int NM, int NS>
JointFlags<NS> flags_at(const Instant<S, NM, NS>& in, const TimeScalingResult<S, NS>& ts, S s, S sd) {
  const ArmState<S, NS> slave(in.qs, JointVector<S, NS>(s * ts.qdot_nominal));
  const auto r = slave_rates(in.pair, scaled(in.master, s, sd), slave, scaled(in.grasp, s, sd), brute_options<S>());
  EXPECT_TRUE(usable(r.status)) << to_string(r.status);
  return r.limits;
}

template <typename S>
S max_abs(const Eigen::Matrix<S, Eigen::Dynamic, 1>& v) {
  return v.size() ? v.cwiseAbs().maxCoeff() : S(0);
}

/// (1) The scaled solves equal s V and s^2 A + sdot V. Returns the largest relative deviation.
template <typename S, int NM, int NS>
double check_identity(const Chain<S, NM>& m, const Chain<S, NS>& sl, std::mt19937& rng, int trials) {
  std::uniform_real_distribution<double> us(0, 2), usd(-3, 3);
  double worst = 0;
  int usable_cases = 0, damped = 0;
  CooperationOptions<S> with_feedback;  // the gains must not change V and A (they are zeroed inside)
  with_feedback.pose_gain = S(20);
  with_feedback.accel_stiffness = S(100);
  with_feedback.accel_damping = S(20);
  for (int t = 0; t < trials; ++t) {
    const auto in = random_instant(m, sl, rng);
    const auto ts = slave_time_scaling(in.pair, in.master, ArmState(in.qs), in.grasp, S(1), with_feedback);
    if (!usable(ts.status)) continue;
    ++usable_cases;
    damped += ts.status == Status::damped;
    CooperationOptions<S> o;
    o.check_limits = false;
    for (int k = 0; k < 4; ++k) {
      const S s = S(us(rng)), sd = S(usd(rng));
      const auto v = slave_velocity(in.pair, scaled(in.master, s, sd), ArmState(in.qs), scaled(in.grasp, s, sd), o);
      const ArmState<S, NS> slave(in.qs, JointVector<S, NS>(s * ts.qdot_nominal));
      const auto a = slave_acceleration(in.pair, scaled(in.master, s, sd), slave, scaled(in.grasp, s, sd), o);
      EXPECT_EQ(v.status, ts.status);
      EXPECT_EQ(a.status, ts.status);
      const JointVector<S, NS> ev = s * ts.qdot_nominal;
      const JointVector<S, NS> ea = s * s * ts.qddot_nominal + sd * ts.qdot_nominal;
      const double dv = double((v.qdot - ev).cwiseAbs().maxCoeff()) /
                        std::max(double(ev.cwiseAbs().maxCoeff()), double(Constants<S>::epsilon()));
      const double da = double((a.qddot - ea).cwiseAbs().maxCoeff()) /
                        std::max(double(ea.cwiseAbs().maxCoeff()), double(Constants<S>::epsilon()));
      EXPECT_LT(dv, TsTol<S>::identity) << "s " << s << " sdot " << sd;
      EXPECT_LT(da, TsTol<S>::identity) << "s " << s << " sdot " << sd;
      worst = std::max({worst, dv, da});
    }
  }
  EXPECT_GT(usable_cases, trials * 3 / 4);
  std::printf("[ identity  ] %d+%d joints, %s: %d usable states (%d damped), max relative deviation %.3g\n", m.size(),
              sl.size(), sizeof(S) == 8 ? "double" : "float", usable_cases, damped, worst);
  return worst;
}

/// A slave with limits drawn so that the binding limit is sometimes a speed, sometimes an acceleration and sometimes
/// none: v_i = f_i |V_i|, a_i = g_i^2 |A_i| with f_i, g_i uniform in [0.3, 2.5] (the steady bounds f_i and g_i).
template <typename S, int NM, int NS>
Instant<S, NM, NS> with_random_limits(const Instant<S, NM, NS>& in, std::mt19937& rng) {
  const auto ts = slave_time_scaling(in.pair, in.master, ArmState(in.qs), in.grasp, S(1));
  std::uniform_real_distribution<double> u(0.3, 2.5);
  JointVector<S, NS> vel(in.qs.size()), acc(in.qs.size());
  for (int i = 0; i < in.qs.size(); ++i) {
    const double f = u(rng), g = u(rng);
    vel(i) = S(f * std::abs(double(ts.qdot_nominal(i))));
    acc(i) = S(g * g * std::abs(double(ts.qddot_nominal(i))));
  }
  Instant<S, NM, NS> out = in;
  out.pair = CooperativePair<S, NM, NS>(in.pair.master(), with_limits(in.pair.slave(), vel, acc), in.pair.slave_base());
  return out;
}

struct ScanStats {
  double worst_scale = 0, worst_sdot = 0;
  int velocity = 0, acceleration = 0, unbounded = 0, empty = 0, intervals = 0;
};

/// (2) max_scale against a scan of s over [0, 1] judged by slave_rates' flags (sdot = 0).
template <typename S, int NM, int NS>
void check_max_scale(const Instant<S, NM, NS>& in, ScanStats& st) {
  const auto ts = slave_time_scaling(in.pair, in.master, ArmState(in.qs), in.grasp, S(1));
  ASSERT_TRUE(usable(ts.status));
  const Limit kinds = Limit::velocity | Limit::acceleration;
  const int n = TsTol<S>::scale_grid;
  const double step = 1.0 / n;
  int last = -1;
  for (int k = 0; k <= n; ++k)
    if (!flags_at(in, ts, S(k * step), S(0)).any(kinds)) last = k;
  ASSERT_GE(last, 0) << "s = 0 is always feasible";
  const double ms = double(ts.max_scale), g = last * step;
  const double dev = std::abs(g - ms);
  EXPECT_LE(dev, step * (1 + 1e-6) + TsTol<S>::boundary) << "grid " << g << " max_scale " << ms;
  // The brute-force boundary itself, by bisection of the flags between the last feasible grid point and the next.
  if (last < n) {
    double a = g, b = g + step;
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (a + b);
      (flags_at(in, ts, S(mid), S(0)).any(kinds) ? b : a) = mid;
    }
    const double rel = std::abs(a - ms) / std::max(ms, 1e-3);
    EXPECT_LT(rel, TsTol<S>::boundary) << "bisected boundary " << a << " max_scale " << ms;
    st.worst_scale = std::max(st.worst_scale, rel);
  }
  // At max_scale itself the result's own checks pass exactly (it is rounded down onto them).
  const auto at = slave_time_scaling(in.pair, in.master, ArmState(in.qs), in.grasp, ts.max_scale);
  EXPECT_TRUE(at.ok()) << "feasible " << at.feasible << " speed " << at.speed_feasible;
  if (ts.max_scale < S(1)) {
    ASSERT_GE(ts.limiting_joint, 0);
    ASSERT_TRUE(ts.limiting_kind == Limit::velocity || ts.limiting_kind == Limit::acceleration);
    const S above = ts.max_scale * (S(1) + S(TsTol<S>::above)) + S(TsTol<S>::above);
    const auto f = flags_at(in, ts, above, S(0));
    EXPECT_TRUE(f.has(ts.limiting_joint, ts.limiting_kind))
        << "joint " << ts.limiting_joint << " " << to_string(ts.limiting_kind) << " not flagged just above "
        << ts.max_scale << " (flags " << to_string(f.kinds()) << ")";
    (ts.limiting_kind == Limit::velocity ? st.velocity : st.acceleration) += 1;
  } else {
    EXPECT_EQ(ts.limiting_joint, -1);
    EXPECT_EQ(ts.limiting_kind, Limit::none);
    ++st.unbounded;
  }
}

/// (3) The sdot interval at scale s against a scan of sdot judged by slave_rates' acceleration flags.
template <typename S, int NM, int NS>
void check_sdot_interval(const Instant<S, NM, NS>& in, S s, ScanStats& st) {
  const auto ts = slave_time_scaling(in.pair, in.master, ArmState(in.qs), in.grasp, s);
  ASSERT_TRUE(usable(ts.status));
  ASSERT_TRUE(std::isfinite(double(ts.sdot_min)) && std::isfinite(double(ts.sdot_max)));  // every limit is finite
  // Scan range: around the interval when there is one; else where any joint with V_i != 0 could allow an sdot.
  double lo, hi;
  if (ts.feasible) {
    const double w = std::max(double(ts.sdot_max - ts.sdot_min), 1e-3);
    lo = double(ts.sdot_min) - w;
    hi = double(ts.sdot_max) + w;
  } else {
    double r = 1;
    for (int i = 0; i < in.qs.size(); ++i) {
      const double V = std::abs(double(ts.qdot_nominal(i)));
      if (V > 0)
        r = std::max(r, (double(in.pair.slave().joint(i).limits().acceleration) +
                         double(s) * double(s) * std::abs(double(ts.qddot_nominal(i)))) /
                            V);
    }
    lo = -2 * r;
    hi = 2 * r;
  }
  const int n = TsTol<S>::sdot_grid;
  const double step = (hi - lo) / n;
  int first = -1, last = -1;
  for (int k = 0; k <= n; ++k) {
    if (!flags_at(in, ts, s, S(lo + k * step)).any(Limit::acceleration)) {
      if (first < 0) first = k;
      last = k;
    }
  }
  if (!ts.feasible) {
    ++st.empty;
    EXPECT_LT(first, 0) << "sdot " << lo + first * step << " is feasible but the interval is reported empty";
    EXPECT_EQ(ts.sdot_min, S(0));
    EXPECT_EQ(ts.sdot_max, S(0));
    return;
  }
  ++st.intervals;
  const double slack = step * (1 + 1e-6) + TsTol<S>::boundary * (hi - lo);
  if (first < 0) {  // an interval narrower than the grid step
    EXPECT_LT(double(ts.sdot_max - ts.sdot_min), slack);
    return;
  }
  const double dmin = std::abs(lo + first * step - double(ts.sdot_min));
  const double dmax = std::abs(lo + last * step - double(ts.sdot_max));
  EXPECT_LE(dmin, slack) << "scan " << lo + first * step << " sdot_min " << ts.sdot_min;
  EXPECT_LE(dmax, slack) << "scan " << lo + last * step << " sdot_max " << ts.sdot_max;
  const double scale = hi - lo;
  // The brute-force boundaries themselves, by bisection of the flags between neighbouring grid points.
  const double width = std::max(double(ts.sdot_max - ts.sdot_min), 1e-3);
  auto bisect = [&](double feasible_end, double flagged_end) {
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (feasible_end + flagged_end);
      (flags_at(in, ts, s, S(mid)).any(Limit::acceleration) ? flagged_end : feasible_end) = mid;
    }
    return feasible_end;
  };
  if (first > 0 && last < n) {
    const double bmin = bisect(lo + first * step, lo + (first - 1) * step);
    const double bmax = bisect(lo + last * step, lo + (last + 1) * step);
    const double rel = std::max(std::abs(bmin - double(ts.sdot_min)), std::abs(bmax - double(ts.sdot_max))) / width;
    EXPECT_LT(rel, TsTol<S>::boundary) << "bisected [" << bmin << ", " << bmax << "] reported [" << ts.sdot_min << ", "
                                       << ts.sdot_max << "]";
    st.worst_sdot = std::max(st.worst_sdot, rel);
  }
  // The reported bounds themselves: inside (to rounding) and just outside.
  const S eps = S(TsTol<S>::boundary) * S(scale);
  EXPECT_FALSE(flags_at(in, ts, s, ts.sdot_min + eps).any(Limit::acceleration));
  EXPECT_FALSE(flags_at(in, ts, s, ts.sdot_max - eps).any(Limit::acceleration));
  EXPECT_TRUE(flags_at(in, ts, s, ts.sdot_min - S(4) * eps - S(step)).any(Limit::acceleration));
  EXPECT_TRUE(flags_at(in, ts, s, ts.sdot_max + S(4) * eps + S(step)).any(Limit::acceleration));
}

template <typename S, int NM, int NS>
void brute_force(const Chain<S, NM>& m, const Chain<S, NS>& sl, unsigned seed, int trials) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> us(0, 1.4);
  ScanStats st;
  int done = 0;
  for (int t = 0; t < trials * 3 && done < trials; ++t) {
    const auto in0 = random_instant(m, sl, rng);
    if (slave_time_scaling(in0.pair, in0.master, ArmState(in0.qs), in0.grasp, S(1)).status != Status::ok) continue;
    const auto in = with_random_limits(in0, rng);
    ++done;
    check_max_scale(in, st);
    check_sdot_interval(in, S(us(rng)), st);
    check_sdot_interval(in, S(0), st);
  }
  EXPECT_EQ(done, trials);
  EXPECT_GT(st.velocity, 0) << "no case bound by a speed limit";
  EXPECT_GT(st.acceleration, 0) << "no case bound by an acceleration limit";
  EXPECT_GT(st.intervals, 0);
  std::printf(
      "[ scans     ] %d+%d joints, %s: %d states (bound by speed %d, acceleration %d, none %d); sdot "
      "intervals %d, empty %d; largest relative deviation of the bisected brute-force boundaries: max_scale %.3g, sdot "
      "bounds %.3g (of the interval width)\n",
      m.size(), sl.size(), sizeof(S) == 8 ? "double" : "float", done, st.velocity, st.acceleration, st.unbounded,
      st.intervals, st.empty, st.worst_scale, st.worst_sdot);
}

TYPED_TEST(TimeScalingTest, ScaledSolvesAreSVAndS2APlusSdotV) {
  using S = TypeParam;
  std::mt19937 rng(21);
  check_identity(models::powercube6<S>(), skew_6r<S>(), rng, 40);
  check_identity(models::powercube6<S>(), arm_7r<S>(), rng, 40);
}

TYPED_TEST(TimeScalingTest, MaxScaleAndSdotIntervalAgainstScans6) {
  using S = TypeParam;
  brute_force(models::powercube6<S>(), skew_6r<S>(), 5, (sizeof(S) == 8 ? 8 : 12) / (kSanitized ? 2 : 1));
}

TYPED_TEST(TimeScalingTest, MaxScaleAndSdotIntervalAgainstScans7) {
  using S = TypeParam;
  brute_force(models::powercube6<S>(), arm_7r<S>(), 6, (sizeof(S) == 8 ? 8 : 10) / (kSanitized ? 2 : 1));
}

// ---- Bounds of the inputs -----------------------------------------------------------------------------------------

template <typename S>
Instant<S, 6, 6> fixed_instant(unsigned seed = 3) {
  std::mt19937 rng(seed);
  for (;;) {
    auto in = random_instant(models::powercube6<S>(), models::powercube6<S>(), rng);
    if (slave_time_scaling(in.pair, in.master, ArmState(in.qs), in.grasp, S(1)).status == Status::ok) return in;
  }
}

template <typename S, int N>
void expect_finite(const TimeScalingResult<S, N>& ts) {
  EXPECT_TRUE(detail::all_finite(ts.qdot_nominal));
  EXPECT_TRUE(detail::all_finite(ts.qddot_nominal));
  EXPECT_TRUE(std::isfinite(double(ts.max_scale)));
  EXPECT_GE(ts.max_scale, S(0));
  EXPECT_LE(ts.max_scale, S(1));
  EXPECT_TRUE(std::isfinite(double(ts.scale)));
  EXPECT_FALSE(std::isnan(double(ts.sdot_min)));
  EXPECT_FALSE(std::isnan(double(ts.sdot_max)));
  EXPECT_TRUE(std::isfinite(double(ts.diagnostics.min_singular_value)));
}

template <typename S, int N>
void expect_no_scale(const TimeScalingResult<S, N>& ts) {
  expect_finite(ts);
  EXPECT_EQ(ts.max_scale, S(0));
  EXPECT_EQ(ts.limiting_joint, -1);
  EXPECT_EQ(ts.limiting_kind, Limit::none);
  EXPECT_FALSE(ts.feasible);
  EXPECT_FALSE(ts.speed_feasible);
  EXPECT_EQ(ts.sdot_min, S(0));
  EXPECT_EQ(ts.sdot_max, S(0));
  EXPECT_FALSE(ts.ok());
}

TYPED_TEST(TimeScalingTest, InvalidScalesAndOptionsAreRefused) {
  using S = TypeParam;
  const auto in = fixed_instant<S>();
  const S inf = std::numeric_limits<S>::infinity(), nan = std::numeric_limits<S>::quiet_NaN();
  for (S s : {S(-1), S(-1e-30), nan, inf, -inf}) {
    const auto ts = slave_time_scaling(in.pair, in.master, ArmState(in.qs), in.grasp, s);
    EXPECT_EQ(ts.status, Status::invalid_input) << s;
    expect_no_scale(ts);
    EXPECT_EQ(ts.qdot_nominal, (JointVector<S, 6>::Zero()));
  }
  CooperationOptions<S> bad;
  bad.pose_gain = nan;  // invalid even though the scaling zeroes the gains
  EXPECT_EQ(slave_time_scaling(in.pair, in.master, ArmState(in.qs), in.grasp, S(1), bad).status, Status::invalid_input);
  bad = CooperationOptions<S>{};
  bad.limit_horizon = S(-1);
  EXPECT_EQ(slave_time_scaling(in.pair, in.master, ArmState(in.qs), in.grasp, S(1), bad).status, Status::invalid_input);
  bad = CooperationOptions<S>{};
  bad.damping.max_damping = S(-1);
  expect_no_scale(slave_time_scaling(in.pair, in.master, ArmState(in.qs), in.grasp, S(1), bad));
}

TYPED_TEST(TimeScalingTest, ZeroAndHugeScales) {
  using S = TypeParam;
  const auto in = fixed_instant<S>();
  const auto pc = models::powercube6<S>();
  // s = 0: standing still is always feasible, and the sdot interval is symmetric: |sdot V_i| <= a_i.
  const auto z = slave_time_scaling(in.pair, in.master, ArmState(in.qs), in.grasp, S(0));
  ASSERT_EQ(z.status, Status::ok);
  EXPECT_TRUE(z.ok());
  EXPECT_TRUE(z.speed_feasible);
  EXPECT_TRUE(z.feasible);
  EXPECT_EQ(z.sdot_min, -z.sdot_max);
  EXPECT_GT(z.sdot_max, S(0));
  S bound = std::numeric_limits<S>::infinity();
  for (int i = 0; i < 6; ++i)
    if (z.qdot_nominal(i) != S(0))
      bound = std::min(bound, pc.joint(i).limits().acceleration / std::abs(z.qdot_nominal(i)));
  EXPECT_NEAR(z.sdot_max, bound, bound * S(10) * Constants<S>::epsilon());
  // The scale does not change V, A or max_scale.
  const auto one = slave_time_scaling(in.pair, in.master, ArmState(in.qs), in.grasp, S(1));
  EXPECT_EQ(z.qdot_nominal, one.qdot_nominal);
  EXPECT_EQ(z.qddot_nominal, one.qddot_nominal);
  EXPECT_EQ(z.max_scale, one.max_scale);
  // Huge scales: finite s whose s^2 A overflows (and one that does not): ok status, no feasible sdot, never NaN.
  for (S s : {S(1e15), S(1e30), std::numeric_limits<S>::max()}) {
    const auto h = slave_time_scaling(in.pair, in.master, ArmState(in.qs), in.grasp, s);
    EXPECT_EQ(h.status, Status::ok) << s;
    expect_finite(h);
    EXPECT_EQ(h.scale, s);
    EXPECT_FALSE(h.feasible) << s;
    EXPECT_FALSE(h.speed_feasible) << s;
    EXPECT_EQ(h.sdot_min, S(0));
    EXPECT_EQ(h.sdot_max, S(0));
    EXPECT_EQ(h.max_scale, one.max_scale);
  }
  // A master at rest (V = A = 0) is feasible at any finite scale.
  ArmState<S, 6> rest(in.master.q, JointVector<S, 6>::Zero());
  Grasp<S> still;
  still.r = in.grasp.r;
  still.theta = in.grasp.theta;
  const auto r = slave_time_scaling(in.pair, rest, ArmState(in.qs), still, std::numeric_limits<S>::max());
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(r.max_scale, S(1));
  EXPECT_EQ(r.sdot_min, -std::numeric_limits<S>::infinity());  // V = 0: no joint bounds sdot
  EXPECT_EQ(r.sdot_max, std::numeric_limits<S>::infinity());
}

TYPED_TEST(TimeScalingTest, ZeroAndInfiniteLimits) {
  using S = TypeParam;
  const auto in = fixed_instant<S>();
  const S inf = std::numeric_limits<S>::infinity();
  const auto ts = slave_time_scaling(in.pair, in.master, ArmState(in.qs), in.grasp, S(0.5));
  ASSERT_EQ(ts.status, Status::ok);
  const auto& slave = in.pair.slave();
  auto rebuilt = [&](const JointVector<S, 6>& v, const JointVector<S, 6>& a) {
    return CooperativePair<S, 6, 6>(in.pair.master(), with_limits(slave, v, a), in.pair.slave_base());
  };
  const JointVector<S, 6> infs = JointVector<S, 6>::Constant(inf);
  // No limits at all: s = 1 holds, sdot is unbounded both ways.
  const auto u = slave_time_scaling(rebuilt(infs, infs), in.master, ArmState(in.qs), in.grasp, S(0.5));
  EXPECT_TRUE(u.ok());
  EXPECT_EQ(u.max_scale, S(1));
  EXPECT_EQ(u.limiting_joint, -1);
  EXPECT_EQ(u.sdot_min, -inf);
  EXPECT_EQ(u.sdot_max, inf);
  // A zero speed limit on a moving joint: no speed at all.
  JointVector<S, 6> v0 = infs;
  v0(2) = S(0);
  const auto zv = slave_time_scaling(rebuilt(v0, infs), in.master, ArmState(in.qs), in.grasp, S(0.5));
  ASSERT_NE(ts.qdot_nominal(2), S(0));
  EXPECT_EQ(zv.status, Status::ok);
  EXPECT_EQ(zv.max_scale, S(0));
  EXPECT_EQ(zv.limiting_joint, 2);
  EXPECT_EQ(zv.limiting_kind, Limit::velocity);
  EXPECT_FALSE(zv.speed_feasible);
  EXPECT_TRUE(zv.feasible);
  EXPECT_FALSE(zv.ok());
  // A zero acceleration limit: max_scale 0 by acceleration; at s = 0 the interval is the single point sdot = 0.
  JointVector<S, 6> a0 = infs;
  a0(4) = S(0);
  const auto pa = rebuilt(infs, a0);
  const auto za = slave_time_scaling(pa, in.master, ArmState(in.qs), in.grasp, S(0.5));
  ASSERT_NE(ts.qddot_nominal(4), S(0));
  EXPECT_EQ(za.max_scale, S(0));
  EXPECT_EQ(za.limiting_joint, 4);
  EXPECT_EQ(za.limiting_kind, Limit::acceleration);
  EXPECT_TRUE(za.feasible);  // sdot = -s^2 A_4 / V_4 exactly
  EXPECT_EQ(za.sdot_min, za.sdot_max);
  const auto za0 = slave_time_scaling(pa, in.master, ArmState(in.qs), in.grasp, S(0));
  EXPECT_TRUE(za0.ok());
  EXPECT_EQ(za0.sdot_min, S(0));
  EXPECT_EQ(za0.sdot_max, S(0));
  // One finite acceleration limit among infinite ones: both sides of the interval finite.
  JointVector<S, 6> a1 = infs;
  a1(1) = S(1);
  const auto f1 = slave_time_scaling(rebuilt(infs, a1), in.master, ArmState(in.qs), in.grasp, S(0.5));
  EXPECT_TRUE(std::isfinite(double(f1.sdot_min)) && std::isfinite(double(f1.sdot_max)));
  // A joint at rest (V_i = 0) with A_i over its limit at s empties the interval without bounding sdot: tested
  // through a master at rest in q' but with q'' != 0 (V = 0, A != 0).
  ArmState<S, 6> accel_only(in.master.q, JointVector<S, 6>::Zero(), in.master.qddot);
  Grasp<S> g = in.grasp;
  g.r_dot.setZero();
  g.theta_dot = S(0);
  const auto pacc = rebuilt(infs, JointVector<S, 6>::Constant(S(0.01)));
  const auto e = slave_time_scaling(pacc, accel_only, ArmState(in.qs), g, S(1));
  EXPECT_EQ(e.status, Status::ok);
  EXPECT_FALSE(e.feasible);
  EXPECT_TRUE(e.speed_feasible);
  EXPECT_EQ(e.limiting_kind, Limit::acceleration);
  const auto e0 = slave_time_scaling(pacc, accel_only, ArmState(in.qs), g, e.max_scale);  // at max_scale it holds
  EXPECT_TRUE(e0.feasible);
  EXPECT_EQ(e0.sdot_min, -inf);
  EXPECT_EQ(e0.sdot_max, inf);
}

TYPED_TEST(TimeScalingTest, NonFiniteInputsAndSingularSlaveGiveNoScale) {
  using S = TypeParam;
  const auto in = fixed_instant<S>();
  const S nan = std::numeric_limits<S>::quiet_NaN(), inf = std::numeric_limits<S>::infinity();
  for (S bad : {nan, inf}) {
    ArmState<S, 6> m = in.master;
    m.qddot(3) = bad;
    const auto a = slave_time_scaling(in.pair, m, ArmState(in.qs), in.grasp, S(1));
    EXPECT_EQ(a.status, Status::non_finite_input);
    expect_no_scale(a);
    m = in.master;
    m.qdot(0) = bad;
    expect_no_scale(slave_time_scaling(in.pair, m, ArmState(in.qs), in.grasp, S(1)));
    Grasp<S> g = in.grasp;
    g.theta_ddot = bad;
    EXPECT_EQ(slave_time_scaling(in.pair, in.master, ArmState(in.qs), g, S(1)).status, Status::non_finite_input);
    JointVector<S, 6> q = in.qs;
    q(1) = bad;
    expect_no_scale(slave_time_scaling(in.pair, in.master, ArmState(q), in.grasp, S(1)));
  }
  // Overflowing finite input: invalid_input from the solve.
  ArmState<S, 6> big = in.master;
  big.qdot.setConstant(std::numeric_limits<S>::max());
  const auto o = slave_time_scaling(in.pair, big, ArmState(in.qs), in.grasp, S(1));
  EXPECT_EQ(o.status, Status::invalid_input);
  expect_no_scale(o);
  // PowerCube slave at its wrist singularity (q5 = 0): singular, no scale, finite damped V and A.
  const auto cell = models::powercube_cell<S>();
  JointVector<S, 6> qm, qs;
  qm << S(0.1), S(0.3), S(-0.8), S(0.2), S(0.9), S(0.1);
  qs << S(-0.2), S(0.4), S(-0.9), S(0.3), S(0.0), S(0.2);
  const ArmState<S, 6> master(qm, JointVector<S, 6>::Constant(S(0.2)), JointVector<S, 6>::Constant(S(0.1)));
  Grasp<S> g;
  g.r = Vec3<S>(0, 0, S(0.05));
  g.theta_dot = S(1);
  const auto sg = slave_time_scaling(cell, master, ArmState(qs), g, S(0.5));
  EXPECT_EQ(sg.status, Status::singular) << to_string(sg.status);
  expect_no_scale(sg);
  EXPECT_GT(sg.diagnostics.damping, S(0));
  // Near it: damped, usable, and the scaling still holds exactly (damped inverses are linear too).
  qs(4) = S(0.015);
  const auto dm = slave_time_scaling(cell, master, ArmState(qs), g, S(0.5));
  ASSERT_EQ(dm.status, Status::damped) << to_string(dm.status);
  EXPECT_GT(dm.max_scale, S(0));
  const S s = S(0.7), sd = S(-0.4);
  CooperationOptions<S> nc;
  nc.check_limits = false;
  const auto v = slave_velocity(cell, scaled(master, s, sd), ArmState(qs), scaled(g, s, sd), nc);
  const auto a = slave_acceleration(cell, scaled(master, s, sd),
                                    ArmState<S, 6>(qs, JointVector<S, 6>(s * dm.qdot_nominal)), scaled(g, s, sd), nc);
  EXPECT_LT(rel_err(v.qdot, JointVector<S, 6>(s * dm.qdot_nominal)), TsTol<S>::identity);
  EXPECT_LT(rel_err(a.qddot, JointVector<S, 6>(s * s * dm.qddot_nominal + sd * dm.qdot_nominal)), TsTol<S>::identity);
}

TYPED_TEST(TimeScalingTest, RunTimeSizesMatchFixedSizes) {
  using S = TypeParam;
  using Dyn = Eigen::Matrix<S, Eigen::Dynamic, 1>;
  std::mt19937 rng(8);
  const auto in = random_instant(models::powercube6<S>(), arm_7r<S>(), rng);
  auto dyn = [](const auto& c) {
    std::vector<Joint<S>> js(c.joints().begin(), c.joints().end());
    return Chain<S, Eigen::Dynamic>(js, c.tool());
  };
  const CooperativePair<S, Eigen::Dynamic, Eigen::Dynamic> pd(dyn(in.pair.master()), dyn(in.pair.slave()),
                                                              in.pair.slave_base());
  const ArmState<S, Eigen::Dynamic> md(Dyn(in.master.q), Dyn(in.master.qdot), Dyn(in.master.qddot));
  const auto f = slave_time_scaling(in.pair, in.master, ArmState(in.qs), in.grasp, S(0.8));
  const auto d = slave_time_scaling(pd, md, ArmState(Dyn(in.qs)), in.grasp, S(0.8));
  ASSERT_EQ(d.status, f.status);
  ASSERT_EQ(d.qdot_nominal.size(), 7);
  EXPECT_LT(rel_err(d.qdot_nominal, f.qdot_nominal), S(100) * Constants<S>::epsilon());
  EXPECT_LT(rel_err(d.qddot_nominal, f.qddot_nominal), S(1000) * Constants<S>::epsilon());
  EXPECT_NEAR(d.max_scale, f.max_scale, S(1e3) * Constants<S>::epsilon());
  EXPECT_EQ(d.limiting_joint, f.limiting_joint);
  EXPECT_EQ(d.feasible, f.feasible);
  // Wrong sizes: refused before any solve.
  EXPECT_EQ(slave_time_scaling(pd, md, ArmState(Dyn(Dyn::Zero(6))), in.grasp, S(1)).status, Status::invalid_input);
  const ArmState<S, Eigen::Dynamic> short_master(Dyn(Dyn::Zero(5)), Dyn(Dyn::Zero(5)), Dyn(Dyn::Zero(5)));
  const auto w = slave_time_scaling(pd, short_master, ArmState(Dyn(in.qs)), in.grasp, S(1));
  EXPECT_EQ(w.status, Status::invalid_input);
  EXPECT_EQ(w.qdot_nominal.size(), 7);
  expect_no_scale(w);
}

}  // namespace
}  // namespace test
}  // namespace coopkin
