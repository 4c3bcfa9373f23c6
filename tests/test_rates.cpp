// SPDX-License-Identifier: BSD-3-Clause
// The one-tick solve (slave_rates), the ArmState forms, the run-time sized (Eigen::Dynamic) fast path of the damped
// inverse, and the PowerCube IK's nearest-branch fast path: each against the path it replaces.
// (GCC's false -Wmaybe-uninitialized on PowerCubeIkResult's branch table is silenced for this target in
// tests/CMakeLists.txt.)
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <type_traits>
#include <vector>

#include "robots.hpp"
#include "support.hpp"

using namespace coopkin;
using namespace coopkin::test;

namespace {

template <typename S, int N>
Chain<S, Eigen::Dynamic> to_dynamic(const Chain<S, N>& c) {
  std::vector<Joint<S>> j(c.joints().begin(), c.joints().end());
  return Chain<S, Eigen::Dynamic>(j, c.tool());
}

/// Largest |a - b| relative to max(1, |b|_max).
template <typename A, typename B>
double rel_diff(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  const double scale = std::max(1.0, double(b.cwiseAbs().maxCoeff()));
  return double((a - b).cwiseAbs().maxCoeff()) / scale;
}

template <typename S, int NM, int NS>
struct Case {
  ArmState<S, NM> master;
  ArmState<S, NS> slave;
  Grasp<S> grasp;
};

template <typename S, int NM, int NS>
Case<S, NM, NS> random_case(const CooperativePair<S, NM, NS>& pair, std::mt19937& rng) {
  Case<S, NM, NS> c;
  const int nm = pair.master().size(), ns = pair.slave().size();
  c.master =
      ArmState<S, NM>(random_q(pair.master(), rng), random_vec<S, NM>(nm, rng, 0.5), random_vec<S, NM>(nm, rng, 1.0));
  c.slave = ArmState<S, NS>(random_q(pair.slave(), rng), random_vec<S, NS>(ns, rng, 0.5));
  std::uniform_real_distribution<double> u(-1, 1);
  c.grasp.r = Vec3<S>(S(0.01 * u(rng)), S(0.01 * u(rng)), S(0.05 + 0.02 * u(rng)));
  c.grasp.r_dot = Vec3<S>(S(0.01 * u(rng)), S(0), S(-0.002));
  c.grasp.r_ddot = Vec3<S>(S(0.01 * u(rng)), S(0), S(0));
  c.grasp.theta = S(u(rng));
  c.grasp.theta_dot = S(3 * u(rng));
  c.grasp.theta_ddot = S(u(rng));
  return c;
}

template <typename S = double>
CooperationOptions<S> gains_on() {
  CooperationOptions<S> o;
  o.pose_gain = S(20);
  o.accel_stiffness = S(100);
  o.accel_damping = S(20);
  return o;
}

/// slave_rates returns what slave_velocity and slave_acceleration return on the same states, status, flags and
/// diagnostics included, for every case (ill-conditioned and singular ones too).
template <typename S, int NM, int NS>
void expect_rates_match_separate(const CooperativePair<S, NM, NS>& pair, const CooperationOptions<S>& opt, int cases,
                                 unsigned seed, int& non_ok_cases) {
  std::mt19937 rng(seed);
  const double tol = 8 * double(std::numeric_limits<S>::epsilon());
  for (int k = 0; k < cases; ++k) {
    const auto c = random_case(pair, rng);
    const auto r = slave_rates(pair, c.master, c.slave, c.grasp, opt);
    const auto v = slave_velocity(pair, c.master, ArmState(c.slave.q), c.grasp, opt);
    const auto a = slave_acceleration(pair, c.master, c.slave, c.grasp, opt);
    ASSERT_EQ(r.status, v.status) << k;
    ASSERT_EQ(r.status, a.status) << k;
    ASSERT_TRUE(detail::all_finite(r.qdot) && detail::all_finite(r.qddot)) << k;
    EXPECT_LE(rel_diff(r.qdot, v.qdot), tol) << k;
    EXPECT_LE(rel_diff(r.qddot, a.qddot), tol) << k;
    EXPECT_EQ(r.diagnostics.min_singular_value, v.diagnostics.min_singular_value) << k;
    EXPECT_EQ(r.diagnostics.damping, a.diagnostics.damping) << k;
    for (int i = 0; i < pair.slave().size(); ++i)
      EXPECT_EQ(r.limits[i], v.limits[i] | a.limits[i]) << k << " joint " << i;
    if (r.status != Status::ok) ++non_ok_cases;
  }
}

}  // namespace

TEST(SlaveRates, EqualsTheTwoCallsOnThePowerCubeCellAndTheCorpus) {
  int non_ok = 0;
  const auto cell = models::powercube_cell<double>();
  expect_rates_match_separate(cell, CooperationOptions<double>{}, 500, 1, non_ok);
  expect_rates_match_separate(cell, gains_on(), 500, 2, non_ok);
  expect_rates_match_separate(cell.cast<float>(), gains_on<float>(), 500, 3, non_ok);
  const Pose<double> base = pose_xyz_rpy<double>(0.9, 0.1, 0.0, 0.1, -0.2, 3.0);
  expect_rates_match_separate(CooperativePair<double, 6, 7>(robots::ur5e<double>(), robots::iiwa14<double>(), base),
                              gains_on(), 300, 4, non_ok);
  expect_rates_match_separate(CooperativePair<double, 7, 6>(robots::panda<double>(), robots::hostile6<double>(), base),
                              gains_on(), 300, 5, non_ok);
  expect_rates_match_separate(
      CooperativePair<double, 7, 7>(robots::hostile7<double>(), robots::prismatic7<double>(), base), gains_on(), 300, 6,
      non_ok);
  const CooperativePair<double, Eigen::Dynamic, Eigen::Dynamic> dyn(to_dynamic(robots::ur5e<double>()),
                                                                    to_dynamic(robots::panda<double>()), base);
  expect_rates_match_separate(dyn, gains_on(), 300, 7, non_ok);
  // Random in-limit configurations include damped and singular slaves: the comparison covered those paths too.
  EXPECT_GT(non_ok, 0);
}

TEST(SlaveRates, ArmStateSizesAndNonFiniteInputsAnswerWithAStatus) {
  const auto cell = models::powercube_cell<double>();
  const CooperativePair<double, Eigen::Dynamic, Eigen::Dynamic> dyn(to_dynamic(cell.master()), to_dynamic(cell.slave()),
                                                                    cell.slave_base());
  ArmState<double, Eigen::Dynamic> m(6), s(6);
  m.q << -0.61, 1.82, -1.13, 0.83, -0.89, -0.61;
  s.q << 0.2, 1.2, -1.5, 0.0, 0.3, 0.0;
  EXPECT_TRUE(usable(slave_rates(dyn, m, s, Graspd{}).status));
  for (int which = 0; which < 5; ++which) {  // one vector of one state too short
    ArmState<double, Eigen::Dynamic> mm = m, ss = s;
    Eigen::VectorXd* v[5] = {&mm.q, &mm.qdot, &mm.qddot, &ss.q, &ss.qdot};
    v[which]->conservativeResize(5);
    const auto r = slave_rates(dyn, mm, ss, Graspd{});
    EXPECT_EQ(r.status, Status::invalid_input) << which;
    EXPECT_EQ(r.qdot.size(), 6);
    EXPECT_EQ(r.qddot.size(), 6);
    EXPECT_TRUE(r.qdot.isZero() && r.qddot.isZero());
    EXPECT_FALSE(r.ok());
  }
  // The velocity level does not read the master's qddot nor the slave's qdot: their sizes do not matter there.
  ArmState<double, Eigen::Dynamic> m5 = m;
  m5.qddot.resize(0);
  EXPECT_TRUE(usable(slave_velocity(dyn, m5, ArmState(s.q), Graspd{}).status));
  for (int which = 0; which < 6; ++which) {
    ArmState<double, Eigen::Dynamic> mm = m, ss = s;
    Graspd g;
    const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
    switch (which) {
      case 0:
        mm.q(2) = nan;
        break;
      case 1:
        mm.qdot(0) = inf;
        break;
      case 2:
        mm.qddot(5) = nan;
        break;
      case 3:
        ss.q(1) = -inf;
        break;
      case 4:
        ss.qdot(4) = nan;
        break;
      default:
        g.theta_ddot = nan;
        break;
    }
    const auto r = slave_rates(dyn, mm, ss, g);
    EXPECT_EQ(r.status, Status::non_finite_input) << which;
    EXPECT_TRUE(r.qdot.isZero() && r.qddot.isZero()) << which;
  }
  // Huge finite rates overflow the demanded twist: invalid_input, outputs zero.
  ArmState<double, 6> mf(cell.master().size()), sf(cell.slave().size());
  mf.q = m.q;
  sf.q = s.q;
  mf.qdot.setConstant(1e300);
  const auto r = slave_rates(cell, mf, sf, Graspd{});
  EXPECT_EQ(r.status, Status::invalid_input);
  EXPECT_TRUE(r.qdot.isZero() && r.qddot.isZero());
}

/// Run-time sized chains take the same fast path as fixed-size ones: the same answers, statuses and sigma_min.
TEST(SlaveRates, DynamicChainsMatchFixedSizeOnEveryPath) {
  std::mt19937 rng(11);
  const Pose<double> base = pose_xyz_rpy<double>(0.8, -0.2, 0.1, 0.0, 0.3, 2.5);
  const CooperativePair<double, 6, 6> f6(robots::ur5e<double>(), robots::hostile6<double>(), base);
  const CooperativePair<double, 6, 7> f7(robots::ur5e<double>(), robots::iiwa14<double>(), base);
  const CooperativePair<double, Eigen::Dynamic, Eigen::Dynamic> d6(to_dynamic(f6.master()), to_dynamic(f6.slave()),
                                                                   base);
  const CooperativePair<double, Eigen::Dynamic, Eigen::Dynamic> d7(to_dynamic(f7.master()), to_dynamic(f7.slave()),
                                                                   base);
  int by_status[8] = {};
  // The same state through the fixed-size pair and its run-time sized copy.
  auto compare = [&](const auto& fixed, const auto& dynamic, const CooperationOptions<double>& opt, int k) {
    const auto c = random_case(fixed, rng);
    const ArmState<double, Eigen::Dynamic> md(c.master.q, c.master.qdot, c.master.qddot), sd(c.slave.q, c.slave.qdot);
    const auto a = slave_rates(fixed, c.master, c.slave, c.grasp, opt);
    const auto b = slave_rates(dynamic, md, sd, c.grasp, opt);
    ASSERT_EQ(a.status, b.status) << k;
    EXPECT_LE(rel_diff(b.qdot, a.qdot), 1e-13) << k;
    EXPECT_LE(rel_diff(b.qddot, a.qddot), 1e-12) << k;
    EXPECT_NEAR(a.diagnostics.min_singular_value, b.diagnostics.min_singular_value, 1e-14) << k;
    ++by_status[int(a.status)];
  };
  for (int k = 0; k < 400; ++k) {
    for (int redundant = 0; redundant < 2; ++redundant) {
      CooperationOptions<double> opt = gains_on();
      if (k % 4 == 1) opt.damping.damping_threshold = 0.3;  // pushes many cases onto the damped SVD path
      if (k % 4 == 2) opt.damping.singular_threshold = 0.2;
      if (redundant)
        compare(f7, d7, opt, k);
      else
        compare(f6, d6, opt, k);
    }
  }
  // Both fast and SVD paths ran: ok, damped and singular cases were all compared.
  EXPECT_GT(by_status[int(Status::ok)], 50);
  EXPECT_GT(by_status[int(Status::damped)], 20);
  EXPECT_GT(by_status[int(Status::singular)], 5);
}

/// The nearest-branch fast path returns what the search over all branches returns (the rule: prefer in-limit
/// solutions, then the smallest joint-space distance to the reference).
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

namespace {
/// A 6-joint arm with a spherical wrist whose axes are skew to every frame axis (rpy origins, unnormalised axes):
/// the wrist joints sit at one point, their axes not orthogonal to each other.
template <typename S>
Chain<S, 6> skew_spherical_wrist(double offset) {
  const JointLimits<S> l{S(-3), S(3), S(2), S(10)};
  std::array<Joint<S>, 6> j{
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0, 0.3, 0.1, 0.2, 0.3), Vec3<S>(S(0.1), S(0.2), S(1)), l),
      Joint<S>::revolute(pose_xyz_rpy<S>(0.05, 0, 0.1, 1.2, -0.3, 0.4), Vec3<S>(S(1), S(0), S(0.3)), l),
      Joint<S>::revolute(pose_xyz_rpy<S>(0.4, 0.05, 0, -0.2, 0.5, 0.1), Vec3<S>(S(0), S(2), S(0.5)), l),
      Joint<S>::revolute(pose_xyz_rpy<S>(0.35, 0, 0.02, 0.3, 0.3, -0.6), Vec3<S>(S(0.3), S(-0.4), S(1)), l),
      // joints 4 and 5 at the same origin as joint 3 (pure rotations): all three axes through one point, unless
      // `offset` moves joint 5's origin off its own axis
      Joint<S>::revolute(pose_xyz_rpy<S>(0, 0, 0, 0.7, -0.2, 0.9), Vec3<S>(S(1), S(0.5), S(0)), l),
      Joint<S>::revolute(pose_xyz_rpy<S>(offset, 0, 0, -0.4, 0.6, 0.2), Vec3<S>(S(0), S(0.3), S(1)), l),
  };
  return Chain<S, 6>(j, pose_xyz_rpy<S>(0.02, 0.01, 0.12, 0.3, 0.2, 0.1));
}

template <typename S>
void expect_block_inverse_matches_gauss_jordan(const Chain<S, 6>& arm, unsigned seed, int cases) {
  ASSERT_TRUE(arm.has_spherical_wrist());
  std::mt19937 rng(seed);
  const double tol = std::is_same<S, double>::value ? 1e-12 : 2e-4;
  int by_status[8] = {};
  for (int k = 0; k < cases; ++k) {
    const Vec6<S> q = random_q(arm, rng, 0.0);
    const auto fj = pose_and_jacobian(arm, q);
    const Vec3<S> r = fj.pose.linear() * arm.wrist_center_in_tool();
    DampingOptions<S> opt;
    if (k % 3 == 1) opt.damping_threshold = S(0.2);
    detail::DampedInverse<S, 6> block, general;
    const Status sb = block.compute(fj.jacobian, opt, &r), sg = general.compute(fj.jacobian, opt);
    const Vec6<S> b = random_vec<S, 6>(6, rng, 1.0);
    Vec6<S> xb, xg;
    block.solve(b, xb);
    general.solve(b, xg);
    // The two paths compute the same J^-1 up to rounding (relative to the condition, sigma_min): the same status
    // except where the certified bound sits within rounding of a threshold.
    const double sigma = double(general.min_singular_value());
    if (sb != sg) {
      EXPECT_NEAR(sigma, double(opt.damping_threshold), 1e3 * tol) << k;
      continue;
    }
    ++by_status[int(sg)];
    EXPECT_NEAR(double(block.min_singular_value()), sigma, tol * (1 + sigma)) << k;
    EXPECT_LE(rel_diff(xb, xg) * std::min(1.0, sigma), tol) << k;
    // and it is J^-1: J x = b on the exact paths
    if (sg == Status::ok) {
      EXPECT_LE(rel_diff(fj.jacobian * xb, b), tol / std::min(1.0, sigma)) << k;
    }
  }
  EXPECT_GT(by_status[int(Status::ok)], cases / 4);
  EXPECT_GT(by_status[int(Status::damped)] + by_status[int(Status::singular)], 0);
}
}  // namespace

TEST(SphericalWrist, DetectedWhenTheLastThreeAxesMeet) {
  EXPECT_TRUE(models::powercube6<double>().has_spherical_wrist());
  EXPECT_TRUE(models::powercube6<float>().has_spherical_wrist());
  // PowerCube wrist centre: on the tool's z axis, L3 = 0.258 m behind the tool origin (the IK's c = p - L3 z).
  EXPECT_LE((models::powercube6<double>().wrist_center_in_tool() - Eigen::Vector3d(0, 0, -0.258)).norm(), 1e-12);
  EXPECT_TRUE(skew_spherical_wrist<double>(0.0).has_spherical_wrist());
  EXPECT_TRUE(skew_spherical_wrist<float>(0.0).has_spherical_wrist());
  EXPECT_FALSE(skew_spherical_wrist<double>(1e-3).has_spherical_wrist());  // 1 mm off: not spherical
  EXPECT_FALSE(skew_spherical_wrist<double>(1e-6).has_spherical_wrist());
  EXPECT_FALSE(robots::ur5e<double>().has_spherical_wrist());  // offset wrist
  EXPECT_FALSE(robots::hostile6<double>().has_spherical_wrist());
  EXPECT_FALSE(robots::iiwa14<double>().has_spherical_wrist());  // 7 joints: the block path is for 6
  EXPECT_FALSE(to_dynamic(skew_spherical_wrist<double>(1e-3)).has_spherical_wrist());
  EXPECT_TRUE(to_dynamic(models::powercube6<double>()).has_spherical_wrist());
  // Wrist centre really is fixed in the tool frame: FK of it is the same point for any wrist joints.
  const auto arm = skew_spherical_wrist<double>(0.0);
  std::mt19937 rng(5);
  Vec6<double> q = random_q(arm, rng, 0.0);
  const Eigen::Vector3d c0 = forward_kinematics(arm, q) * arm.wrist_center_in_tool();
  for (int k = 0; k < 20; ++k) {
    for (int i = 3; i < 6; ++i) q(i) = std::uniform_real_distribution<double>(-3, 3)(rng);
    EXPECT_LE((forward_kinematics(arm, q) * arm.wrist_center_in_tool() - c0).norm(), 1e-12);
  }
}

/// A wrist whose third axis misses the centre by less than the detection tolerance (0.4 nm in double, 4 um in
/// float) is still detected as spherical, but the block inverse drops a block that is not zero: the fast path must
/// check its answer and fall back, so that `ok` stays exact to rounding (it answered 1.5e-9 relative before).
template <typename S>
double near_spherical_wrist_residual(double offset) {
  const auto arm = skew_spherical_wrist<S>(offset);
  EXPECT_TRUE(arm.has_spherical_wrist()) << offset;
  if (!arm.has_spherical_wrist()) return 1.0;
  std::mt19937 rng(41);
  double worst = 0;
  int ok = 0;
  for (int k = 0; k < 2000; ++k) {
    const Vec6<S> q = random_q(arm, rng, 0.0);
    const auto fj = pose_and_jacobian(arm, q);
    const Vec3<S> r = fj.pose.linear() * arm.wrist_center_in_tool();
    detail::DampedInverse<S, 6> inv;
    if (inv.compute(fj.jacobian, DampingOptions<S>{}, &r) != Status::ok) continue;
    ++ok;
    const Vec6<S> b = random_vec<S, 6>(6, rng, 1.0);
    Vec6<S> x;
    inv.solve(b, x);
    worst = std::max(worst, rel_diff(fj.jacobian * x, b));
  }
  std::printf("[ spherical wrist ] %s, axis %.0e m off the centre: %d ok solves, worst |J x - b| / |b| %.1e\n",
              std::is_same<S, double>::value ? "double" : "float", offset, ok, worst);
  EXPECT_GT(ok, 1000);
  return worst;
}

TEST(SphericalWrist, NearSphericalWristIsExactToRounding) {
  // As exact as the truly spherical wrist's fast path (measured: double 2.2e-14 and 3.3e-14, float 2.2e-5 and
  // 2.4e-5), not the dropped block's 1.5e-9 (double) or 1.5e-5 (float) on top.
  const double d0 = near_spherical_wrist_residual<double>(0.0), d1 = near_spherical_wrist_residual<double>(4e-10);
  const double f0 = near_spherical_wrist_residual<float>(0.0), f1 = near_spherical_wrist_residual<float>(4e-6);
  EXPECT_LE(d0, 1e-13);
  EXPECT_LE(d1, 2 * d0);
  EXPECT_LE(f0, 1e-4);
  EXPECT_LE(f1, 2 * f0);
}

TEST(SphericalWrist, BlockInverseIsTheGeneralInverse) {
  expect_block_inverse_matches_gauss_jordan(models::powercube6<double>(), 31, 20000);
  expect_block_inverse_matches_gauss_jordan(skew_spherical_wrist<double>(0.0), 32, 20000);
  expect_block_inverse_matches_gauss_jordan(models::powercube6<float>(), 33, 5000);
  expect_block_inverse_matches_gauss_jordan(skew_spherical_wrist<float>(0.0), 34, 5000);
}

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
TEST(SphericalWrist, WristToleranceIgnoresRailTravelAndBaseOffset) {
  // A 5 mm wrist offset stays non-spherical however long the chain's prismatic rail or however far its base.
  for (double travel : {1.0, 1e9}) {
    const JointLimits<double> rail{-travel, travel, 1.0, 1.0};
    const auto arm = skew_spherical_wrist<double>(5e-3);
    std::array<Joint<double>, 6> j;
    for (int i = 0; i < 6; ++i) j[std::size_t(i)] = arm.joint(i);
    j[0] = Joint<double>::prismatic(pose_xyz_rpy<double>(1e6, 0, 0, 0, 0, 0), Vec3<double>(0, 0, 1), rail);
    const Chain<double, 6> c(j, arm.tool());
    EXPECT_FALSE(c.has_spherical_wrist()) << travel;
  }
}

// The 0.2 vector forms (deprecated in 0.3, kept for one release) still check sizes before they bind fixed-size
// views: a state built from vectors cannot have the wrong size, a row of vectors can.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
TEST(DeprecatedForms, WrongSizedVectorsOnAFixedSizePairAreInvalidInput) {
  const auto cell = models::powercube_cell<double>();
  for (int n : {0, 5, 7}) {
    const Eigen::VectorXd bad = Eigen::VectorXd::Zero(n), good = Eigen::VectorXd::Zero(6);
    const auto v = slave_velocity(cell, bad, good, good, Graspd{});
    EXPECT_EQ(v.status, Status::invalid_input) << n;
    EXPECT_EQ(v.qdot.size(), 6);
    const auto a = slave_acceleration(cell, good, good, good, good, bad, Graspd{});
    EXPECT_EQ(a.status, Status::invalid_input) << n;
    EXPECT_TRUE(a.qddot.isZero());
  }
}

TEST(DeprecatedForms, AnswerAsTheirReplacements) {
  const auto cell = models::powercube_cell<double>();
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  Vector6d qm, qs, qd = Vector6d::Constant(0.1), qdd = Vector6d::Constant(-0.2);
  qm << -0.61, 1.82, -1.13, 0.83, -0.89, -0.61;
  qs << 0.33, 1.29, -0.59, -0.49, -0.76, 0.37;
  const ArmState<double, 6> m(qm, qd, qdd), s(qs, qd);
  const Graspd g = closing_grasp(cell, m, s);
  EXPECT_EQ(closing_grasp(cell, qm, qs).r, g.r);
  EXPECT_EQ(constraint_residual(cell, qm, qs, g), constraint_residual(cell, m, s, g));
  EXPECT_TRUE(slave_target(cell, qm, g).isApprox(slave_target(cell, m, g), 0.0));
  EXPECT_EQ(slave_velocity(cell, qm, qd, qs, g).qdot, slave_velocity(cell, m, s, g).qdot);
  EXPECT_EQ(slave_velocity(cell, m, qs, g).qdot, slave_velocity(cell, m, s, g).qdot);
  EXPECT_EQ(slave_acceleration(cell, qm, qd, qdd, qs, qd, g).qddot, slave_acceleration(cell, m, s, g).qddot);
  const Vector6d z = Vector6d::Constant(0.01);
  const CooperationOptions<double> o{};
  EXPECT_EQ(slave_rates(cell, m, s, g, o, z, z).qddot, slave_rates(cell, m, s, g, z, z, o).qddot);
  EXPECT_EQ(slave_velocity(cell, m, qs, g, o, z).qdot, slave_velocity(cell, m, s, g, z, o).qdot);
  EXPECT_EQ(slave_position(cell, qm, g, qs).q, slave_position(cell, m, s, g).q);
  EXPECT_EQ(slave_time_scaling(cell, m, qs, g, 0.5).max_scale, slave_time_scaling(cell, m, s, g, 0.5).max_scale);
  EXPECT_EQ(inverse_kinematics(cell.slave(), slave_target(cell, m, g), qs).q,
            inverse_kinematics(cell.slave(), qs, slave_target(cell, m, g)).q);
  DualTaskOptions<double> dopt;
  dopt.alignment = g.rotation().transpose();
  const DualTaskMotion<double> cmd = dual_task_motion(cell, m, s, dopt);
  EXPECT_EQ(dual_task_motion(cell, m, s, dopt.alignment).relative.twist, cmd.relative.twist);
  EXPECT_EQ(dual_task_jacobian(cell, qm, qs, dopt.alignment), dual_task_jacobian(cell, m, s, dopt));
  EXPECT_EQ(dual_task_time_scaling(cell, qm, qs, cmd, 0.5, dopt).max_scale,
            dual_task_time_scaling(cell, m, s, cmd, 0.5, dopt).max_scale);
  const SlaveRates<double, 6> renamed = slave_rates(cell, m, s, g);  // the old names are aliases
  EXPECT_EQ(renamed.qdot, slave_rates(cell, m, s, g).qdot);
  // The 0.2 forms took an alignment expression (not deduced): they still do.
  EXPECT_EQ(dual_task_motion(cell, m, s, dopt.alignment.transpose().transpose()).relative.twist, cmd.relative.twist);
  EXPECT_EQ(dual_task_jacobian(cell, qm, qs, Eigen::Matrix3d::Identity()), dual_task_jacobian(cell, m, s));
}
#pragma GCC diagnostic pop

// Braced default options stay unambiguous beside the z and the deprecated overloads (a review found them ambiguous).
TEST(CallingConvention, BracedOptionsAreTheOptions) {
  const auto cell = models::powercube_cell<double>();
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  Vector6d qm, qs;
  qm << -0.61, 1.82, -1.13, 0.83, -0.89, -0.61;
  qs << 0.33, 1.29, -0.59, -0.49, -0.76, 0.37;
  const ArmState m(qm, Vector6d::Constant(0.1)), s(qs);
  static_assert(std::is_same_v<decltype(m), const ArmState<double, 6>>, "ArmState(q, qdot) deduces from q");
  const Graspd g = closing_grasp(cell, m, s);
  EXPECT_EQ(slave_velocity(cell, m, s, g, {}).qdot, slave_velocity(cell, m, s, g).qdot);
  EXPECT_EQ(slave_rates(cell, m, s, g, {}).qddot, slave_rates(cell, m, s, g).qddot);
  EXPECT_EQ(dual_task_motion(cell, m, s, {}).absolute.twist, dual_task_motion(cell, m, s).absolute.twist);
  EXPECT_EQ(slave_position(cell, m, s, g, {}).q, slave_position(cell, m, s, g).q);
  SlaveSolver<double, 6, 6> solver(cell);
  EXPECT_EQ(solver.velocity(m, s, g, {}).qdot, slave_velocity(cell, m, s, g).qdot);
}

TEST(SlaveRates, RedundantFastPathOnlyWhereItIsAccurate) {
  // kappa^2 eps decides: float redundant slaves, and double ones at large link scales, must not answer ok with an
  // inaccurate solution. Relative residual ||J qdot - b|| / (||J|| ||qdot||) of every ok answer.
  std::mt19937 rng(71);
  auto check = [&](auto scalar_tag, double tol) {
    using S = decltype(scalar_tag);
    const auto slave = to_dynamic(robots::iiwa14<S>());
    const CooperativePair<S, Eigen::Dynamic, Eigen::Dynamic> pair(to_dynamic(robots::ur5e<S>()), slave,
                                                                  pose_xyz_rpy<S>(0.9, 0.1, 0, 0, 0, 3.0));
    double worst = 0;
    int ok = 0;
    for (int k = 0; k < 2000; ++k) {
      const auto c = random_case(pair, rng);
      const auto r = slave_velocity(pair, c.master, ArmState(c.slave.q), c.grasp);
      if (r.status != Status::ok) continue;
      ++ok;
      const double scale = double(jacobian(pair.slave(), c.slave.q).norm() * r.qdot.norm());
      if (scale > 0) worst = std::max(worst, double(r.diagnostics.residual_norm) / scale);
    }
    EXPECT_GT(ok, 500);
    EXPECT_LE(worst, tol);
  };
  check(double(0), 1e-10);
  check(float(0), 2e-5);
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
