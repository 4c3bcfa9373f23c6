// SPDX-License-Identifier: BSD-3-Clause
// Adversarial inputs for every public solve, in float and double: NaN, +-Inf, denormals, huge finite values (1e300
// in double, FLT_MAX / 4 in float), zero-length and non-finite joint axes, non-orthonormal rotations in poses,
// joint limits with lower > upper, a grasp offset of 1e6 m, malformed options. Each must come back with a defined
// status (never usable for malformed input), finite outputs, no crash and no assertion (asserts on in Release too,
// tests/CMakeLists.txt; in CI also under ASan + UBSan, there with the asserts off).
#include <limits>
#include <vector>

#include "support.hpp"

namespace coopkin {
namespace test {
namespace {

template <typename S>
struct Bad {
  static S nan() { return std::numeric_limits<S>::quiet_NaN(); }
  static S inf() { return std::numeric_limits<S>::infinity(); }
  static S denormal() { return std::numeric_limits<S>::denorm_min(); }
  static S huge() { return std::is_same<S, double>::value ? S(1e300) : std::numeric_limits<S>::max() / S(4); }
  /// The values that make an input malformed (must never give a usable result).
  static std::vector<S> malformed() { return {nan(), inf(), -inf()}; }
  /// Finite but extreme values (any defined status, finite outputs).
  static std::vector<S> extreme() { return {denormal(), -denormal(), huge(), -huge()}; }
};

template <typename D>
bool finite(const Eigen::MatrixBase<D>& x) {
  return x.allFinite();
}
template <typename S>
bool finite(const Diagnostics<S>& d) {
  using std::isfinite;
  return isfinite(d.min_singular_value) && isfinite(d.damping) && isfinite(d.residual_norm);
}

/// Every (index, value) perturbation of a vector: each element set to each value.
template <typename V, typename S, typename F>
void for_each_perturbation(const V& base, const std::vector<S>& values, F f) {
  for (int i = 0; i < base.size(); ++i)
    for (S v : values) {
      V x = base;
      x(i) = v;
      f(x, i, v);
    }
}

/// Every element of a joint-input vector set to each malformed value (must answer non_finite_input) and to each
/// extreme finite value (any status, finite outputs): `call(x)` solves with x in that argument's place.
template <typename S, typename V, typename Call, typename Check>
void perturb_joint_input(const V& base, Call call, Check check) {
  for_each_perturbation(base, Bad<S>::malformed(), [&](const auto& x, int, S) {
    const auto r = call(x);
    check(r, true, "non-finite joint input");
    EXPECT_EQ(r.status, Status::non_finite_input);
  });
  for_each_perturbation(base, Bad<S>::extreme(), [&](const auto& x, int, S) { check(call(x), false, "extreme"); });
}

/// A pose whose rotation is perturbed: one entry set to a value, or scaled, or reflected.
template <typename S>
std::vector<Pose<S>> bad_rotations(const Pose<S>& base) {
  std::vector<Pose<S>> out;
  for (S v : Bad<S>::malformed()) {
    Pose<S> T = base;
    T.linear()(1, 2) = v;
    out.push_back(T);
  }
  Pose<S> scaled = base;
  scaled.linear() *= S(1.01);  // not orthonormal
  out.push_back(scaled);
  Pose<S> reflected = base;
  reflected.linear().col(0) *= S(-1);  // orthogonal, det = -1: not a rotation
  out.push_back(reflected);
  Pose<S> sheared = base;
  sheared.linear()(0, 1) += S(0.05);
  out.push_back(sheared);
  return out;
}

/// Variants of the PowerCube arm that are malformed: zero/NaN axis, lower > upper, NaN limits, bad origin or tool.
template <typename S>
std::vector<Chain<S, 6>> malformed_arms() {
  const Chain<S, 6> good = models::powercube6<S>();
  std::vector<Chain<S, 6>> out;
  auto with_joint = [&](int i, const Joint<S>& j) {
    typename Chain<S, 6>::Joints js = good.joints();
    js[std::size_t(i)] = j;
    out.push_back(Chain<S, 6>(js, good.tool()));
  };
  const Joint<S>& j2 = good.joint(2);
  with_joint(2, Joint<S>::revolute(j2.origin(), Vec3<S>::Zero(), j2.limits()));  // zero-length axis
  with_joint(2, Joint<S>::revolute(j2.origin(), Vec3<S>(Bad<S>::nan(), 0, 1), j2.limits()));
  with_joint(2, Joint<S>::revolute(j2.origin(), Vec3<S>(0, Bad<S>::inf(), 0), j2.limits()));
  JointLimits<S> swapped = j2.limits();
  std::swap(swapped.lower, swapped.upper);  // lower > upper
  with_joint(2, Joint<S>::revolute(j2.origin(), j2.axis(), swapped));
  JointLimits<S> nan_limit = j2.limits();
  nan_limit.upper = Bad<S>::nan();
  with_joint(2, Joint<S>::revolute(j2.origin(), j2.axis(), nan_limit));
  JointLimits<S> neg_speed = j2.limits();
  neg_speed.velocity = S(-1);
  with_joint(2, Joint<S>::revolute(j2.origin(), j2.axis(), neg_speed));
  Pose<S> bad_origin = j2.origin();
  bad_origin.linear() *= S(2);
  with_joint(2, Joint<S>::revolute(bad_origin, j2.axis(), j2.limits()));
  Pose<S> nan_origin = j2.origin();
  nan_origin.translation().x() = Bad<S>::nan();
  with_joint(2, Joint<S>::revolute(nan_origin, j2.axis(), j2.limits()));
  for (const Pose<S>& tool : bad_rotations(good.tool())) out.push_back(Chain<S, 6>(good.joints(), tool));
  return out;
}

template <typename S>
class Adversarial : public ::testing::Test {
 protected:
  using V6 = Eigen::Matrix<S, 6, 1>;
  using Pair = CooperativePair<S, 6, 6>;

  void SetUp() override {
    pair = models::powercube_cell<S>();
    qm << S(-0.613556), S(1.82229), S(-1.12872), S(0.833694), S(-0.890901), S(-0.605725);  // a reachable grasp
    qmd.setConstant(S(0.1));
    qmdd.setConstant(S(0.05));
    grasp.r = Vec3<S>(0, 0, S(0.05));
    V6 ref;
    ref << S(0.329947), S(1.29054), S(-0.588701), S(-0.487702), S(-0.763439), S(0.365961);
    const auto ik = models::powercube_ik_nearest(pair.slave(), slave_target(pair, ArmState(qm), grasp), ref);
    ASSERT_EQ(ik.status, Status::ok);
    qs = ik.q;
    qsd = slave_velocity(pair, ArmState(qm, qmd), ArmState(qs), grasp).qdot;
  }

  /// Every malformed pair: each malformed arm as master and as slave, and non-rigid slave base poses.
  std::vector<Pair> malformed_pairs() const {
    std::vector<Pair> out;
    for (const auto& arm : malformed_arms<S>()) {
      out.emplace_back(arm, pair.slave(), pair.slave_base());
      out.emplace_back(pair.master(), arm, pair.slave_base());
    }
    for (const Pose<S>& base : bad_rotations(pair.slave_base())) out.emplace_back(pair.master(), pair.slave(), base);
    Pose<S> far = pair.slave_base();
    far.translation().y() = Bad<S>::inf();
    out.emplace_back(pair.master(), pair.slave(), far);
    return out;
  }

  /// Grasps with one malformed field.
  std::vector<Grasp<S>> malformed_grasps() const {
    std::vector<Grasp<S>> out;
    for (S v : Bad<S>::malformed()) {
      for (int f = 0; f < 12; ++f) {
        Grasp<S> g = grasp;
        if (f < 3)
          g.r(f) = v;
        else if (f < 6)
          g.r_dot(f - 3) = v;
        else if (f < 9)
          g.r_ddot(f - 6) = v;
        else if (f == 9)
          g.theta = v;
        else if (f == 10)
          g.theta_dot = v;
        else
          g.theta_ddot = v;
        out.push_back(g);
      }
    }
    return out;
  }

  Pair pair;
  V6 qm, qmd, qmdd, qs, qsd;
  Grasp<S> grasp;
};
TYPED_TEST_SUITE(Adversarial, Scalars, ScalarName);

#define EXPECT_REFUSED(result, what)                                                            \
  do {                                                                                          \
    EXPECT_FALSE(usable((result).status)) << what << ": status " << to_string((result).status); \
  } while (0)

TYPED_TEST(Adversarial, SlaveVelocity) {
  using S = TypeParam;
  int checked = 0;
  auto check = [&](const auto& r, bool must_refuse, const std::string& what) {
    ++checked;
    EXPECT_TRUE(finite(r.qdot)) << what;
    EXPECT_TRUE(finite(r.diagnostics)) << what;
    if (must_refuse) EXPECT_REFUSED(r, what);
  };
  auto& t = *this;
  const auto v = [&](const auto& p, const auto& a, const auto& b, const auto& c, const Grasp<S>& g,
                     const CooperationOptions<S>& o = {}) {
    return slave_velocity(p, ArmState(a, b), ArmState(c), g, o);
  };
  for (const auto& p : t.malformed_pairs()) {
    const auto r = v(p, t.qm, t.qmd, t.qs, t.grasp);
    check(r, true, "malformed pair");
    EXPECT_EQ(r.status, Status::invalid_input);
  }
  for (const auto& g : t.malformed_grasps()) check(v(t.pair, t.qm, t.qmd, t.qs, g), true, "malformed grasp");
  for (int which = 0; which < 3; ++which) {
    const auto base = which == 0 ? t.qm : which == 1 ? t.qmd : t.qs;
    auto call = [&](const typename TestFixture::V6& x) {
      return which == 0   ? v(t.pair, x, t.qmd, t.qs, t.grasp)
             : which == 1 ? v(t.pair, t.qm, x, t.qs, t.grasp)
                          : v(t.pair, t.qm, t.qmd, x, t.grasp);
    };
    perturb_joint_input<S>(base, call, check);
  }
  Grasp<S> far = t.grasp;
  far.r = Vec3<S>(S(1e6), 0, 0);  // 1e6 m: the demanded slave speed is far beyond every joint's limit
  {
    // Exact numbers (a status of their own) over the speed limits: never ok(), the speed limits flagged.
    const auto r = v(t.pair, t.qm, t.qmd, t.qs, far);
    check(r, false, "r = 1e6 m");
    EXPECT_FALSE(r.ok()) << "r = 1e6 m";
    EXPECT_TRUE(r.limits.any(Limit::velocity)) << "r = 1e6 m: " << to_string(r.limits.kinds());
  }
  Grasp<S> huge = t.grasp;
  huge.r_dot = Vec3<S>(Bad<S>::huge(), Bad<S>::huge(), 0);
  {
    // Either refused (overflow) or exact and over the speed limits: never ok().
    const auto r = v(t.pair, t.qm, t.qmd, t.qs, huge);
    check(r, false, "huge r_dot");
    EXPECT_FALSE(r.ok()) << "huge r_dot: " << to_string(r.status);
    if (usable(r.status)) {
      EXPECT_TRUE(r.limits.any(Limit::velocity)) << "huge r_dot";
    }
  }
  for (S bad : {Bad<S>::nan(), Bad<S>::inf(), S(-1)}) {
    CooperationOptions<S> o;
    o.pose_gain = bad;
    check(v(t.pair, t.qm, t.qmd, t.qs, t.grasp, o), true, "bad pose_gain");
    CooperationOptions<S> d;
    d.damping.damping_threshold = bad;
    check(v(t.pair, t.qm, t.qmd, t.qs, t.grasp, d), true, "bad damping option");
  }
  EXPECT_GT(checked, 100);
}

TYPED_TEST(Adversarial, SlaveAcceleration) {
  using S = TypeParam;
  auto& t = *this;
  auto check = [&](const auto& r, bool must_refuse, const std::string& what) {
    EXPECT_TRUE(finite(r.qddot)) << what;
    EXPECT_TRUE(finite(r.diagnostics)) << what;
    if (must_refuse) EXPECT_REFUSED(r, what);
  };
  const auto a = [&](const auto& p, const auto& x0, const auto& x1, const auto& x2, const auto& x3, const auto& x4,
                     const Grasp<S>& g, const CooperationOptions<S>& o = {}) {
    return slave_acceleration(p, ArmState(x0, x1, x2), ArmState(x3, x4), g, o);
  };
  for (const auto& p : t.malformed_pairs()) {
    const auto r = a(p, t.qm, t.qmd, t.qmdd, t.qs, t.qsd, t.grasp);
    check(r, true, "malformed pair");
    EXPECT_EQ(r.status, Status::invalid_input);
  }
  for (const auto& g : t.malformed_grasps()) check(a(t.pair, t.qm, t.qmd, t.qmdd, t.qs, t.qsd, g), true, "grasp");
  for (int which = 0; which < 5; ++which) {
    std::array<typename TestFixture::V6, 5> in{t.qm, t.qmd, t.qmdd, t.qs, t.qsd};
    const auto base = in[std::size_t(which)];
    auto call = [&](const typename TestFixture::V6& x) {
      auto args = in;
      args[std::size_t(which)] = x;
      return a(t.pair, args[0], args[1], args[2], args[3], args[4], t.grasp);
    };
    perturb_joint_input<S>(base, call, check);
  }
  Grasp<S> far = t.grasp;
  far.r = Vec3<S>(S(1e6), 0, 0);
  {
    const auto r = a(t.pair, t.qm, t.qmd, t.qmdd, t.qs, t.qsd, far);
    check(r, false, "r = 1e6 m");
    EXPECT_FALSE(r.ok()) << "r = 1e6 m";
    EXPECT_TRUE(r.limits.any(Limit::acceleration)) << "r = 1e6 m: " << to_string(r.limits.kinds());
  }
  for (S bad : {Bad<S>::nan(), Bad<S>::inf(), S(-1)}) {
    CooperationOptions<S> o;
    o.accel_stiffness = bad;
    check(a(t.pair, t.qm, t.qmd, t.qmdd, t.qs, t.qsd, t.grasp, o), true, "bad accel_stiffness");
    CooperationOptions<S> d;
    d.damping.max_damping = bad;
    check(a(t.pair, t.qm, t.qmd, t.qmdd, t.qs, t.qsd, t.grasp, d), true, "bad damping option");
  }
}

TYPED_TEST(Adversarial, InverseKinematicsAndSlavePosition) {
  using S = TypeParam;
  using V6 = typename TestFixture::V6;
  auto& t = *this;
  auto check = [&](const auto& r, bool must_refuse, const std::string& what) {
    EXPECT_TRUE(finite(r.q)) << what;
    EXPECT_TRUE(finite(r.residual)) << what;
    EXPECT_TRUE(finite(r.diagnostics)) << what;
    EXPECT_LE(r.diagnostics.iterations, IkOptions<S>{}.max_total_iterations) << what;
    if (must_refuse) EXPECT_REFUSED(r, what);
  };
  const Chain<S, 6>& arm = t.pair.slave();
  const Pose<S> target = forward_kinematics(arm, t.qs);
  const V6 seed = t.qs + V6::Constant(S(0.05));
  for (const auto& bad_arm : malformed_arms<S>()) {
    const auto r = inverse_kinematics(bad_arm, seed, target);
    check(r, true, "malformed arm");
    EXPECT_EQ(r.status, Status::invalid_input);
  }
  for (const Pose<S>& T : bad_rotations(target)) check(inverse_kinematics(arm, seed, T), true, "bad rotation");
  for (int i = 0; i < 3; ++i)
    for (S v : Bad<S>::malformed()) {
      Pose<S> T = target;
      T.translation()(i) = v;
      check(inverse_kinematics(arm, seed, T), true, "non-finite target");
    }
  for (int i = 0; i < 3; ++i)
    for (S v : {Bad<S>::huge(), -Bad<S>::huge(), S(1e6)}) {
      Pose<S> T = target;
      T.translation()(i) = v;
      const auto r = inverse_kinematics(arm, seed, T);
      check(r, true, "out of reach");
      EXPECT_EQ(r.status, Status::unreachable);
    }
  for_each_perturbation(seed, Bad<S>::malformed(), [&](const auto& x, int, S) {
    const auto r = inverse_kinematics(arm, x, target);
    check(r, true, "non-finite seed");
    EXPECT_EQ(r.status, Status::non_finite_input);
  });
  for_each_perturbation(seed, Bad<S>::extreme(), [&](const auto& x, int, S) {
    check(inverse_kinematics(arm, x, target), false, "extreme seed");
  });
  for (int f = 0; f < 8; ++f)
    for (S bad : {Bad<S>::nan(), S(-1), S(0)}) {
      IkOptions<S> o;
      if (f == 0) o.max_iterations = bad == S(-1) ? -5 : 0;
      if (f == 6) o.max_restarts = bad == S(-1) ? -5 : 0;
      if (f == 7) o.max_total_iterations = bad == S(-1) ? -5 : 0;
      if (f == 1) o.position_tolerance = bad;
      if (f == 2) o.rotation_tolerance = bad;
      if (f == 3) o.initial_damping = bad == S(0) ? Bad<S>::inf() : bad;
      if (f == 4) o.max_step = bad;
      if (f == 5) o.max_step = Bad<S>::inf();
      const auto r = inverse_kinematics(arm, seed, target, o);
      // max_iterations = 0 and max_total_iterations = 0 are a legal "evaluate only" (not converged from this
      // seed), max_restarts = 0 the seed run only; max_step = inf = no bound
      const bool count = f == 0 || f == 6 || f == 7;
      if (f != 5) check(r, !count || bad == S(-1), "bad IK option");
      if ((f == 0 || f == 7) && bad != S(-1)) {
        EXPECT_EQ(r.status, Status::not_converged);
      }
      if (f == 6 && bad != S(-1)) {
        EXPECT_EQ(r.status, Status::ok);
      }
      if (f == 5) {
        EXPECT_EQ(r.status, Status::ok);
      }
    }
  // slave_position: the same through the pair
  for (const auto& p : t.malformed_pairs()) {
    const auto r = slave_position(p, ArmState(t.qm), ArmState(seed), t.grasp);
    check(r, true, "malformed pair");
    EXPECT_EQ(r.status, Status::invalid_input);
  }
  for (const auto& g : t.malformed_grasps())
    check(slave_position(t.pair, ArmState(t.qm), ArmState(seed), g), true, "grasp");
  for_each_perturbation(t.qm, Bad<S>::malformed(), [&](const auto& x, int, S) {
    check(slave_position(t.pair, ArmState(x), ArmState(seed), t.grasp), true, "qm");
  });
  Grasp<S> far = t.grasp;
  far.r = Vec3<S>(0, S(1e6), 0);
  const auto r = slave_position(t.pair, ArmState(t.qm), ArmState(seed), far);
  check(r, true, "r = 1e6 m");
  EXPECT_EQ(r.status, Status::unreachable);
}

TYPED_TEST(Adversarial, PowerCubeClosedFormIk) {
  using S = TypeParam;
  using V6 = typename TestFixture::V6;
  auto& t = *this;
  const Chain<S, 6>& arm = t.pair.slave();
  const Pose<S> target = forward_kinematics(arm, t.qs);
  auto check = [&](const Pose<S>& T, const V6& ref, bool must_refuse, const std::string& what) {
    const auto all = models::powercube_ik_all(arm, T, ref);
    for (const auto& s : all.solutions) EXPECT_TRUE(finite(s.q)) << what;
    EXPECT_GE(all.count, 0);
    EXPECT_LE(all.count, 8);
    const auto r = models::powercube_ik_nearest(arm, T, ref);
    EXPECT_TRUE(finite(r.q)) << what;
    EXPECT_TRUE(finite(r.residual)) << what;
    EXPECT_TRUE(finite(r.diagnostics)) << what;
    if (must_refuse) {
      EXPECT_FALSE(usable(all.status)) << what << ": " << to_string(all.status);
      EXPECT_REFUSED(r, what);
    }
  };
  for (const Pose<S>& T : bad_rotations(target)) check(T, t.qs, true, "bad rotation");
  for (int i = 0; i < 3; ++i) {
    for (S v : Bad<S>::malformed()) {
      Pose<S> T = target;
      T.translation()(i) = v;
      check(T, t.qs, true, "non-finite target");
    }
    for (S v : {Bad<S>::huge(), -Bad<S>::huge(), S(1e6)}) {
      Pose<S> T = target;
      T.translation()(i) = v;
      check(T, t.qs, true, "out of reach");
    }
    for (S v : {Bad<S>::denormal()}) {
      Pose<S> T = target;
      T.translation()(i) = v;
      check(T, t.qs, false, "denormal target");
    }
  }
  for_each_perturbation(t.qs, Bad<S>::malformed(), [&](const auto& x, int, S) { check(target, x, true, "ref"); });
  for_each_perturbation(t.qs, Bad<S>::extreme(), [&](const auto& x, int, S) { check(target, x, false, "ref"); });
  for (const auto& bad_arm : malformed_arms<S>()) {
    const auto r = models::powercube_ik_nearest(bad_arm, target, t.qs);
    EXPECT_EQ(r.status, Status::invalid_input);
    EXPECT_TRUE(finite(r.q));
  }
}

TYPED_TEST(Adversarial, RmrcStepAndLoop) {
  using S = TypeParam;
  using V6 = typename TestFixture::V6;
  auto& t = *this;
  const Chain<S, 6>& arm = t.pair.slave();
  const V6 e = (V6() << S(1e-3), S(-2e-3), S(1e-3), S(1e-2), 0, S(-1e-2)).finished();
  auto check = [&](const auto& r, bool must_refuse, const std::string& what) {
    EXPECT_TRUE(finite(r.dq)) << what;
    EXPECT_TRUE(finite(r.q_next)) << what;
    EXPECT_TRUE(finite(r.diagnostics)) << what;
    if (must_refuse) EXPECT_REFUSED(r, what);
  };
  for (const auto& bad_arm : malformed_arms<S>()) check(rmrc_step(bad_arm, t.qs, e), true, "malformed arm");
  for_each_perturbation(t.qs, Bad<S>::malformed(),
                        [&](const auto& x, int, S) { check(rmrc_step(arm, x, e), true, "q"); });
  for_each_perturbation(e, Bad<S>::malformed(),
                        [&](const auto& x, int, S) { check(rmrc_step(arm, t.qs, x), true, "e"); });
  for_each_perturbation(t.qs, Bad<S>::extreme(),
                        [&](const auto& x, int, S) { check(rmrc_step(arm, x, e), false, "q"); });
  for_each_perturbation(e, Bad<S>::extreme(), [&](const auto& x, int, S) {
    const auto r = rmrc_step(arm, t.qs, x);
    check(r, false, "extreme error");
    EXPECT_LE(r.dq.cwiseAbs().maxCoeff(), RmrcOptions<S>{}.max_joint_step * S(1.0001));  // the bound holds
  });
  for (int f = 0; f < 4; ++f)
    for (S bad : {Bad<S>::nan(), Bad<S>::inf(), S(-1)}) {
      RmrcOptions<S> o;
      if (f == 0) o.gain = bad;
      if (f == 1) o.max_joint_step = bad;
      if (f == 2) o.period = bad;
      if (f == 3) o.damping.singular_threshold = bad;
      if (f == 1 && bad == Bad<S>::inf()) continue;  // an unbounded step is a legal choice
      check(rmrc_step(arm, t.qs, e, o), true, "bad RMRC option");
    }
  // The loop: a measurement that turns non-finite, or explodes, ends it with a status and finite history.
  int calls = 0;
  const auto nan_after_two = [&](const V6&) -> V6 { return ++calls > 2 ? V6::Constant(Bad<S>::nan()) : e; };
  const auto loop = rmrc_loop(arm, t.qs, nan_after_two);
  EXPECT_EQ(loop.status, Status::non_finite_input);
  EXPECT_TRUE(finite(loop.q));
  for (int i = 0; i < loop.count; ++i) {
    EXPECT_TRUE(std::isfinite(loop.history[std::size_t(i)].position_error));
    EXPECT_TRUE(std::isfinite(loop.history[std::size_t(i)].rotation_error));
  }
  const auto huge = rmrc_loop(arm, t.qs, [&](const V6&) { return V6::Constant(Bad<S>::huge()); });
  EXPECT_FALSE(huge.ok()) << to_string(huge.status);  // bounded steps: not converged, or stopped at a singularity
  EXPECT_LE(huge.diagnostics.iterations, RmrcLoopOptions<S>{}.max_iterations);
  EXPECT_TRUE(finite(huge.q));
  for (int i = 0; i < huge.count; ++i) EXPECT_TRUE(std::isfinite(huge.history[std::size_t(i)].position_error));
  RmrcLoopOptions<S> lo;
  lo.max_iterations = -1;
  EXPECT_EQ(rmrc_loop(
                arm, t.qs, [&](const V6&) { return e; }, lo)
                .status,
            Status::invalid_input);
  lo.max_iterations = 5;
  lo.position_tolerance = Bad<S>::nan();
  EXPECT_EQ(rmrc_loop(
                arm, t.qs, [&](const V6&) { return e; }, lo)
                .status,
            Status::invalid_input);
}

TYPED_TEST(Adversarial, CouplingAlignmentFeedbackWorkspace) {
  using S = TypeParam;
  auto& t = *this;
  // Screw coupling: a pitch that is not a positive finite length is refused, and the profile holds the start grasp.
  for (S pitch : {S(0), S(-0.002), Bad<S>::nan(), Bad<S>::inf()}) {
    const ScrewCoupling<S> c(pitch);
    EXPECT_FALSE(c.valid()) << pitch;
    EXPECT_TRUE(std::isfinite(c.spin_rate(S(0.001))));
    EXPECT_TRUE(std::isfinite(c.theta_dot_for(S(0.001))));
    const ScrewFeedProfile<S> p(c, t.grasp, S(0.01), S(0.001));
    EXPECT_FALSE(p.valid());
    EXPECT_TRUE(p.grasp(S(1)).finite());
    EXPECT_EQ(p.duration(), S(0));
  }
  const ScrewCoupling<S> good(S(0.002));
  EXPECT_TRUE(good.valid());
  for (S bad : {S(0), S(-1), Bad<S>::nan(), Bad<S>::inf()}) {
    const ScrewFeedProfile<S> speed(good, t.grasp, S(0.01), bad);
    EXPECT_FALSE(speed.valid());
    EXPECT_TRUE(speed.grasp(S(1)).finite());
    EXPECT_TRUE(std::isfinite(speed.duration()));
    if (bad != S(0)) {
      const ScrewFeedProfile<S> dist(good, t.grasp, bad, S(0.001));
      EXPECT_FALSE(dist.valid());
      EXPECT_TRUE(dist.grasp(S(1)).finite());
      const ScrewFeedProfile<S> ramp(good, t.grasp, S(0.01), S(0.001), bad);
      EXPECT_TRUE(ramp.grasp(S(1)).finite());
    }
  }
  Grasp<S> nan_start = t.grasp;
  nan_start.theta = Bad<S>::nan();
  EXPECT_FALSE(ScrewFeedProfile<S>(good, nan_start, S(0.01), S(0.001)).valid());
  EXPECT_TRUE(ScrewFeedProfile<S>(good, t.grasp, S(0.01), S(0.001)).valid());

  // Axis misalignment: malformed poses or axis give a status and never "fits".
  const Pose<S> bolt = forward_kinematics(t.pair.master(), t.qm);
  const Pose<S> nut = bolt * make_pose<S>(t.grasp.r, Vec3<S>(S(M_PI), 0, 0));
  EXPECT_EQ(axis_misalignment(bolt, nut).status, Status::ok);
  for (const Pose<S>& b : bad_rotations(bolt)) {
    const auto m = axis_misalignment(b, nut);
    EXPECT_FALSE(usable(m.status));
    EXPECT_FALSE(m.fits(S(1e9)));
    EXPECT_TRUE(std::isfinite(m.offset) && std::isfinite(m.angle) && std::isfinite(m.axial_gap));
  }
  for (S v : Bad<S>::malformed()) {
    Pose<S> n2 = nut;
    n2.translation().x() = v;
    const auto m = axis_misalignment(bolt, n2);
    EXPECT_EQ(m.status, Status::non_finite_input);
    EXPECT_FALSE(m.fits(S(1e9)));
    EXPECT_TRUE(std::isfinite(m.offset));
  }
  EXPECT_EQ(axis_misalignment(bolt, nut, Vec3<S>::Zero().eval()).status, Status::invalid_input);
  Pose<S> far = nut;
  far.translation().x() = Bad<S>::huge();
  const auto mf = axis_misalignment(bolt, far);
  EXPECT_TRUE(std::isfinite(mf.offset) && std::isfinite(mf.angle) && std::isfinite(mf.axial_gap));

  // Marker fits: NaN markers are skipped (the rest still fit), huge ones give a status and a finite pose.
  Eigen::Matrix<S, 3, 4> body;
  body << S(0), S(0.1), S(0), S(0.05), S(0), S(0), S(0.1), S(0.05), S(0), S(0), S(0), S(0.08);
  Eigen::Matrix<S, 3, 4> seen = bolt * body;
  for (S v : Bad<S>::malformed()) {
    Eigen::Matrix<S, 3, 4> m = seen;
    m(1, 3) = v;
    const auto fit = body_pose_from_markers(body, m);
    EXPECT_TRUE(fit.ok()) << "a missing marker is skipped";
    EXPECT_EQ(fit.points_used, 3);
    EXPECT_TRUE(finite(fit.pose.matrix()));
    m(1, 2) = v;
    const auto two = body_pose_from_markers(body, m);
    EXPECT_FALSE(two.ok());
    EXPECT_TRUE(finite(two.pose.matrix()) && std::isfinite(two.rms_error));
  }
  for (S v : {Bad<S>::huge(), -Bad<S>::huge()}) {
    Eigen::Matrix<S, 3, 4> m = seen;
    m(0, 1) = v;
    const auto fit = register_tracker(body, m);
    EXPECT_TRUE(finite(fit.pose.matrix()) && std::isfinite(fit.rms_error)) << to_string(fit.status);
  }
  const Eigen::Matrix<S, 3, 4> denorm = body * Bad<S>::denormal();
  const auto tiny = fit_rigid_transform(denorm, denorm);
  EXPECT_FALSE(tiny.ok()) << "a marker set of denormal extent is degenerate";
  EXPECT_TRUE(finite(tiny.pose.matrix()));

  // Workspace queries: non-finite points are not reachable; a malformed line gives ok = false.
  WorkspaceOptions<S> w;
  w.seeds = 2;
  w.ik_iterations = 20;
  for (S v : {Bad<S>::nan(), Bad<S>::inf(), Bad<S>::huge()}) {
    EXPECT_FALSE(cooperatively_reachable(t.pair, Vec3<S>(v, S(0.5), 0), w));
    EXPECT_FALSE(cooperative_extent(t.pair, Vec3<S>(v, S(0.5), 0), Vec3<S>(1, 0, 0), S(0.1), w).ok());
  }
  for (S v : {Bad<S>::nan(), Bad<S>::inf(), S(-1)}) {
    if (v != S(-1)) {
      EXPECT_FALSE(cooperative_extent(t.pair, Vec3<S>(0, S(0.5), 0), Vec3<S>(v, 0, 0), S(0.1), w).ok());
    }
    EXPECT_FALSE(cooperative_extent(t.pair, Vec3<S>(0, S(0.5), 0), Vec3<S>(1, 0, 0), v, w).ok());
  }
  EXPECT_FALSE(cooperative_extent(t.pair, Vec3<S>(0, S(0.5), 0), Vec3<S>::Zero().eval(), S(0.1), w).ok());
}

}  // namespace
}  // namespace test
}  // namespace coopkin
