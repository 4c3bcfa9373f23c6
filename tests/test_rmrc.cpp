// SPDX-License-Identifier: BSD-3-Clause
// rmrc_step, rmrc_loop and rmrc_loop_until (eqs 14-15): convergence, the caller's stop criterion, damping, step
// bounds and clamps, and the statuses at singularities, locked joints and joints outside their range.
#include <vector>

#include "support.hpp"

namespace coopkin {
namespace test {
namespace {

template <typename S>
class Rmrc : public ::testing::Test {};
TYPED_TEST_SUITE(Rmrc, Scalars, ScalarName);

// rmrc converges from a 6.7 mm, 2 deg error to below 0.05 mm on the PowerCube model in a bounded number of steps,
// also when the "real" arm differs from the model whose Jacobian the steps use.
TYPED_TEST(Rmrc, ConvergesFromThePapersError) {
  using S = TypeParam;
  const auto model = models::powercube6<S>();
  auto js = model.joints();
  // The real arm: 1 mm longer upper arm, 0.5 mm shorter forearm (joint zero offsets are tested in the example).
  js[2] = Joint<S>::revolute(make_pose<S>(Vec3<S>(0, S(0.261), 0), Vec3<S>::Zero()), js[2].axis(), js[2].limits());
  js[3] = Joint<S>::revolute(make_pose<S>(Vec3<S>(0, S(0.3095), 0), Vec3<S>::Zero()), js[3].axis(), js[3].limits());
  const Chain<S, 6> real(js, model.tool());
  const Eigen::Matrix<S, 6, 1> q0 = bolt_pose_q<S>();
  for (const Chain<S, 6>* plant : {&model, &real}) {
    const Pose<S> desired = perturbed(forward_kinematics(*plant, q0), S(0.0067), S(2 * M_PI / 180));
    RmrcLoopOptions<S> o;
    o.position_tolerance = S(5e-5);
    o.rotation_tolerance = S(1e-3);
    o.max_iterations = 20;
    const auto r = rmrc_loop(
        model, q0, [&](const Eigen::Matrix<S, 6, 1>& q) { return pose_error(forward_kinematics(*plant, q), desired); },
        o);
    EXPECT_EQ(r.status, Status::ok);
    EXPECT_LE(r.diagnostics.iterations, 10);
    ASSERT_GE(r.count, 2);
    EXPECT_NEAR(r.history[0].position_error, S(0.0067), S(1e-4));
    EXPECT_LT(r.history[static_cast<std::size_t>(r.count - 1)].position_error, S(5e-5));
    for (int k = 1; k < r.count; ++k)
      EXPECT_LT(r.history[static_cast<std::size_t>(k)].position_error,
                r.history[static_cast<std::size_t>(k - 1)].position_error);
  }
}

// rmrc_loop_until stops on the caller's criterion, not on the tolerances: here "|dp| below 1 mm" with tolerances
// that could never be met; it is ok as soon as the criterion holds (and not before), not_converged at the bound,
// non_finite_input for a NaN measurement, invalid_input for invalid options; rmrc_loop is the same loop.
TYPED_TEST(Rmrc, LoopUntilStopsOnTheCallersCriterion) {
  using S = TypeParam;
  using V6 = Eigen::Matrix<S, 6, 1>;
  const auto model = models::powercube6<S>();
  const Eigen::Matrix<S, 6, 1> q0 = bolt_pose_q<S>();
  const Pose<S> desired = perturbed(forward_kinematics(model, q0), S(0.0067), S(2 * M_PI / 180));
  auto measure = [&](const Eigen::Matrix<S, 6, 1>& q) { return pose_error(forward_kinematics(model, q), desired); };
  RmrcLoopOptions<S> o;
  o.step.max_joint_step = S(0.005);  // small steps: several iterations
  o.max_iterations = 40;
  int calls = 0;
  const auto within_1mm = [&](const V6& e) {
    ++calls;
    return e.template head<3>().norm() <= S(1e-3);
  };
  const auto r = rmrc_loop_until(model, q0, measure, within_1mm, o);
  EXPECT_EQ(r.status, Status::ok);
  ASSERT_GE(r.count, 3);
  EXPECT_EQ(calls, r.count);  // once per measurement, before the step
  EXPECT_LE(r.history[static_cast<std::size_t>(r.count - 1)].position_error, S(1e-3));
  EXPECT_GT(r.history[static_cast<std::size_t>(r.count - 2)].position_error, S(1e-3));  // not one step too late
  const auto never = rmrc_loop_until(
      model, q0, measure, [](const V6&) { return false; }, o);
  EXPECT_EQ(never.status, Status::not_converged);
  EXPECT_EQ(never.diagnostics.iterations, o.max_iterations);
  const auto nan = rmrc_loop_until(
      model, q0, [](const Eigen::Matrix<S, 6, 1>&) { return V6::Constant(S(NAN)); }, within_1mm, o);
  EXPECT_EQ(nan.status, Status::non_finite_input);
  RmrcLoopOptions<S> bad = o;
  bad.max_iterations = -1;
  EXPECT_EQ(rmrc_loop_until(model, q0, measure, within_1mm, bad).status, Status::invalid_input);
  // rmrc_loop is rmrc_loop_until with the tolerances as the criterion: the same iterations and history.
  o.position_tolerance = S(1e-3);
  o.rotation_tolerance = S(10);
  const auto plain = rmrc_loop(model, q0, measure, o);
  EXPECT_EQ(plain.status, Status::ok);
  EXPECT_EQ(plain.diagnostics.iterations, r.diagnostics.iterations);
  EXPECT_EQ(plain.count, r.count);
}

TYPED_TEST(Rmrc, ReportsDampingBoundsAndClamps) {
  using S = TypeParam;
  const auto arm = models::powercube6<S>();
  Eigen::Matrix<S, 6, 1> q;
  q << S(0.1), S(0.3), S(-0.8), S(0.2), S(0), S(0.1);  // wrist singular
  Eigen::Matrix<S, 6, 1> e;
  e << S(0.002), S(-0.001), S(0.001), S(0.01), S(0.02), S(-0.01);
  const auto s = rmrc_step(arm, q, e);
  EXPECT_TRUE(s.status == Status::damped || s.status == Status::singular) << to_string(s.status);
  EXPECT_TRUE(detail::all_finite(s.dq));
  EXPECT_GT(s.diagnostics.damping, S(0));
  // Step bound: a large error is scaled as a whole and the bounded joints are named.
  q(4) = S(0.8);
  e << S(0.1), S(0.1), S(-0.1), S(0.3), S(0.2), S(0.1);
  RmrcOptions<S> o;
  o.max_joint_step = S(0.02);
  const auto b = rmrc_step(arm, q, e, o);
  EXPECT_TRUE(b.limits.any(Limit::step));
  EXPECT_LT(b.step_scale, S(1));
  EXPECT_LE(b.dq.cwiseAbs().maxCoeff(), S(0.02) * (S(1) + S(1e-5)));
  // Per-joint bounds from the speed limits: over 10 ms no joint may move more than its limit allows.
  RmrcOptions<S> op;
  op.period = S(0.01);
  const auto pj = rmrc_step(arm, q, e, op);
  for (int i = 0; i < 6; ++i)
    EXPECT_LE(std::abs(pj.dq(i)), arm.joint(i).limits().velocity * S(0.01) * (S(1) + S(1e-5))) << i;
  EXPECT_TRUE(pj.limits.any(Limit::velocity));
  // Joint-limit clamp: start on j3's upper limit and ask to go further.
  Eigen::Matrix<S, 6, 1> ql = q;
  ql(2) = arm.joint(2).limits().upper;
  const auto J = jacobian(arm, ql);
  const Eigen::Matrix<S, 6, 1> push = S(0.01) * J.col(2);
  const auto c = rmrc_step(arm, ql, push);
  EXPECT_TRUE(usable(c.status)) << to_string(c.status);
  EXPECT_FALSE(c.ok());
  EXPECT_TRUE(c.limits.has(2, Limit::position));
  EXPECT_LE(c.q_next(2), arm.joint(2).limits().upper);
  // Non-finite error.
  e(1) = std::numeric_limits<S>::quiet_NaN();
  const auto nf = rmrc_step(arm, q, e);
  EXPECT_EQ(nf.status, Status::non_finite_input);
  EXPECT_TRUE(detail::all_finite(nf.q_next));
}

// ---- rmrc_step ----------------------------------------------------------------------------------------------------

TEST(RmrcStatus, HoldsAtAnExactSingularityOnEveryPath) {
  using S = double;
  const auto arm = models::powercube6<S>();
  Eigen::Matrix<S, 6, 1> q;
  q << -0.2, 0.4, -0.9, 0.3, 0.0, 0.2;
  Vec6<S> e;
  e << 0.001, 0.002, -0.001, 0.01, -0.02, 0.01;
  for (double dt : {0.0, 0.02}) {
    RmrcOptions<S> ro;
    ro.damping.damping_threshold = dt;
    const auto st = rmrc_step(arm, q, e, ro);
    EXPECT_EQ(st.status, Status::singular) << "damping_threshold " << dt;
    EXPECT_EQ(st.dq, (Eigen::Matrix<S, 6, 1>::Zero()));
    typename Chain<S, Eigen::Dynamic>::Joints jx(arm.joints().begin(), arm.joints().end());
    const Chain<S, Eigen::Dynamic> ax(jx, arm.tool());
    const Eigen::Matrix<S, Eigen::Dynamic, 1> qx = q;
    const auto sx = rmrc_step(ax, qx, e, ro);
    EXPECT_EQ(sx.status, Status::singular) << "dynamic, damping_threshold " << dt;
    EXPECT_EQ(sx.dq.norm(), 0.0);
  }
}

// ---- rmrc_step with a locked joint (speed limit 0, e.g. URDF velocity="0") -----------------------------------------

/// One joint with speed limit 0 and period > 0: the whole step is scaled to 0 (step_scale 0, dq = 0), and
/// ok() is true. rmrc_loop then spends all its iterations without moving.
TEST(RmrcStatus, ALockedJointThatFreezesTheStepIsNotOk) {
  using S = double;
  auto arm = skew_6r<S>();
  auto js = arm.joints();
  JointLimits<S> locked = js[0].limits();
  locked.velocity = 0;
  js[0] = Joint<S>(js[0].type(), js[0].origin_rotation(), js[0].origin_translation(), js[0].axis(), locked);
  const Chain<S, 6> c(js, arm.tool());
  ASSERT_TRUE(c.valid());
  std::mt19937 rng(1);
  const auto q = random_q(c, rng);
  Vec6<S> e;
  e << 0.01, 0.0, 0.0, 0.0, 0.0, 0.0;
  RmrcOptions<S> ro;
  ro.period = 0.01;
  const auto st = rmrc_step(c, q, e, ro);
  std::printf("[ review ] locked joint 0: status %s ok() %d step_scale %g |dq| %g flags(0) %s\n", to_string(st.status),
              int(st.ok()), st.step_scale, st.dq.norm(), to_string(st.limits[0]));
  EXPECT_FALSE(st.ok() && st.dq.norm() == 0.0) << "ok() although the commanded step is zero";
}

/// rmrc_step with q already outside a position limit (a bad encoder reading, a seed from elsewhere): the clamp
/// moves the joint onto the bound in one step, |dq| = the whole excursion, far above max_joint_step (and the speed
/// limit times period), although the step bound is documented as a bound on |dq_i|.
TEST(RmrcStatus, ClampOfAnOutOfRangeJointKeepsTheStepBound) {
  using S = double;
  const auto arm = skew_6r<S>();
  std::mt19937 rng(2);
  auto q = random_q(arm, rng);
  q(0) = arm.joint(0).limits().upper + 1.0;  // 1 rad beyond the upper limit
  Vec6<S> e;
  e << 0.001, 0, 0, 0, 0, 0;
  RmrcOptions<S> ro;  // max_joint_step 0.05
  ro.period = 0.01;
  const auto st = rmrc_step(arm, q, e, ro);
  std::printf("[ review ] q0 1 rad past its limit: status %s |dq0| %.3g (max_joint_step %.3g, speed*period %.3g)\n",
              to_string(st.status), std::abs(st.dq(0)), ro.max_joint_step, arm.joint(0).limits().velocity * ro.period);
  EXPECT_TRUE(st.limits.has(0, Limit::position));
  EXPECT_LE(st.dq.cwiseAbs().maxCoeff(), ro.max_joint_step * (1 + 1e-12)) << "the commanded step jumps";
}

}  // namespace
}  // namespace test
}  // namespace coopkin
