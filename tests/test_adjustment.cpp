// SPDX-License-Identifier: BSD-3-Clause
// The position-and-pose adjustment layer and the assembly math: pose_error (and the Euler-rate mapping), rmrc_step
// and rmrc_loop (eqs 14-15), the screw coupling and Stage-4 profile (eqs 16-18), axis misalignment (eqs 19-20),
// and the marker feedback math (Kabsch, registration, marker offset).
#include "support.hpp"

namespace coopkin {
namespace test {
namespace {

template <typename S>
class Adjustment : public ::testing::Test {};
TYPED_TEST_SUITE(Adjustment, Scalars, ScalarName);

template <typename S>
Eigen::Matrix<S, 6, 1> bolt_pose_q() {
  Eigen::Matrix<S, 6, 1> q;  // master tool at (0.10, 0.40, 0.45) m, tool z along +y
  q << S(-0.613556), S(1.82229), S(-1.12872), S(0.833694), S(-0.890901), S(-0.605725);
  return q;
}

template <typename S>
Pose<S> perturbed(const Pose<S>& T, S dist, S angle) {
  Pose<S> D = T;
  D.translation() += dist * Vec3<S>(S(0.6), S(-0.48), S(0.64));  // unit direction
  D.linear() = Eigen::AngleAxis<S>(angle, Vec3<S>(S(0.36), S(0.48), S(0.8))) * T.linear();
  return D;
}

TYPED_TEST(Adjustment, PoseErrorIsRotationVectorAndChangesFrame) {
  using S = TypeParam;
  const auto arm = models::powercube6<S>();
  const Pose<S> T = forward_kinematics(arm, bolt_pose_q<S>());
  const Pose<S> D = perturbed(T, S(0.0067), S(2 * M_PI / 180));
  const auto e = pose_error(T, D);
  EXPECT_NEAR(e.template head<3>().norm(), S(0.0067), S(1e-6));
  EXPECT_NEAR(e.template tail<3>().norm(), S(2 * M_PI / 180), S(1e-5));
  // exp(e_phi) R_current = R_desired
  const Eigen::Matrix<S, 3, 3> Rr = Eigen::AngleAxis<S>(e.template tail<3>().norm(), e.template tail<3>().normalized()) * T.linear();
  EXPECT_LT(rel_err(Rr, D.linear()), S(1e-5));
  // An error measured in a tool frame A, expressed in the base: the same as measuring in the base.
  const Eigen::Matrix<S, 3, 3> R_B_A = T.linear();
  const Pose<S> TA = T.inverse() * T, DA = T.inverse() * D;  // poses in frame A
  const auto eA = pose_error(TA, DA);
  EXPECT_LT(rel_err(express_error(R_B_A, eA), e), S(1e-5));
}

TYPED_TEST(Adjustment, EulerErrorMapsThroughTheRateMatrix) {
  using S = TypeParam;
  const Vec3<S> rpy(S(0.3), S(-0.5), S(1.1));
  const Vec3<S> d(S(2e-3), S(-1e-3), S(1.5e-3));
  const Eigen::Matrix<S, 3, 3> R0 = rpy_to_rotation(rpy.x(), rpy.y(), rpy.z());
  const Eigen::Matrix<S, 3, 3> R1 = rpy_to_rotation(S(rpy.x() + d.x()), S(rpy.y() + d.y()), S(rpy.z() + d.z()));
  const Vec3<S> phi = detail::log_so3(R1 * R0.transpose());
  const Vec3<S> mapped = euler_rpy_error_to_rotation_vector(rpy, d);
  EXPECT_LT((mapped - phi).norm(), S(2e-5));                 // second order in |d| ~ 3e-3
  EXPECT_GT((d - phi).norm(), S(5e-4));                      // raw differences are not the rotation vector
}

// rmrc converges from a 6.7 mm, 2 deg error to below 0.05 mm on the PowerCube model in a bounded number of steps,
// also when the "real" arm differs from the model whose Jacobian the steps use.
TYPED_TEST(Adjustment, RmrcConvergesFromThePapersError) {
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
    const auto r = rmrc_loop(model, q0, [&](const Eigen::Matrix<S, 6, 1>& q) {
      return pose_error(forward_kinematics(*plant, q), desired);
    }, o);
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
TYPED_TEST(Adjustment, RmrcLoopUntilStopsOnTheCallersCriterion) {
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
  const auto never = rmrc_loop_until(model, q0, measure, [](const V6&) { return false; }, o);
  EXPECT_EQ(never.status, Status::not_converged);
  EXPECT_EQ(never.diagnostics.iterations, o.max_iterations);
  const auto nan = rmrc_loop_until(model, q0, [](const Eigen::Matrix<S, 6, 1>&) { return V6::Constant(S(NAN)); },
                                   within_1mm, o);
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

TYPED_TEST(Adjustment, RmrcReportsDampingBoundsAndClamps) {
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

TYPED_TEST(Adjustment, ScrewCouplingArithmetic) {
  using S = TypeParam;
  const ScrewCoupling<S> c(S(0.002));
  EXPECT_NEAR(c.spin_rate(S(0.001)), S(M_PI), S(1e-6));     // eq 18: pi rad/s
  EXPECT_NEAR(c.feed_distance(S(3)), S(0.006), S(1e-9));    // three turns take 6 mm
  EXPECT_NEAR(c.turns(S(0.006)), S(3), S(1e-6));
  EXPECT_NEAR(c.feed_speed(S(M_PI)), S(0.001), S(1e-9));
  EXPECT_LT(c.theta_dot_for(S(-0.001)), S(0));  // right hand: nut advancing (r_z decreasing) turns negatively
  const ScrewCoupling<S> l(S(0.002), Handedness::left);
  EXPECT_NEAR(l.theta_dot_for(S(-0.001)), -c.theta_dot_for(S(-0.001)), S(1e-6));
  // The paper's 0.6 pi rad/s quote would need 0.6 mm/s at 2 mm pitch.
  EXPECT_NEAR(c.feed_speed(S(0.6 * M_PI)), S(0.0006), S(1e-9));
}

TYPED_TEST(Adjustment, FeedProfileIsPitchMatchedAndStops) {
  using S = TypeParam;
  const ScrewCoupling<S> c(S(0.002));
  Grasp<S> g0;
  g0.r = Vec3<S>(0, 0, S(0.05));
  for (S ramp : {S(0), S(0.5)}) {
    const ScrewFeedProfile<S> p(c, g0, S(0.01), S(0.001), ramp);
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
TEST(AdjustmentStage4, ClosedChainStaysClosedWithTheCorrectSign) {
  using S = double;
  const auto cell = models::powercube_cell<S>();
  const ScrewCoupling<S> c(0.002);
  Grasp<S> g0;
  g0.r = Vec3<S>(0, 0, 0.05);
  const ScrewFeedProfile<S> p(c, g0, 0.01, 0.001);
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
      const auto v_sign = slave_velocity(cell, ArmState(q2, q2dot), ArmState(q1), g, no_limits);  // the rates integrated below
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

TYPED_TEST(Adjustment, AxisMisalignmentGeneralisesEq19) {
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

TYPED_TEST(Adjustment, KabschRecoversPoseFromNoisyMarkers) {
  using S = TypeParam;
  Eigen::Matrix<S, 3, 4> body;
  body << S(0.033), S(-0.02), S(0.01), S(0.0), S(-0.034), S(0.03), S(0.02), S(-0.03), S(-0.004), S(0.01),
      S(0.04), S(0.02);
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

TYPED_TEST(Adjustment, TrackerRegistrationAndMarkerOffset) {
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
    EXPECT_LT((tool_origin_from_marker(Vec3<S>(in_base.col(i)), Eigen::Matrix<S, 3, 3>(T.linear()), marker) - T.translation()).norm(), S(1e-6));
  }
  const auto reg = register_tracker(in_tracker, in_base);
  ASSERT_EQ(reg.status, Status::ok);
  EXPECT_LT(rel_err(reg.pose.matrix(), base_T_tracker.matrix()), S(1e-5));
  EXPECT_LT(reg.rms_error, S(1e-5));
}

// ---- Regression tests of issue 11 section 3 (geometry defects) -------------------------------------------------

template <typename S>
class ScrewFeedProfile : public ::testing::Test {};
TYPED_TEST_SUITE(ScrewFeedProfile, Scalars, ScalarName);
template <typename S>
class ScrewCoupling : public ::testing::Test {};
TYPED_TEST_SUITE(ScrewCoupling, Scalars, ScalarName);
template <typename S>
class AxisMisalignment : public ::testing::Test {};
TYPED_TEST_SUITE(AxisMisalignment, Scalars, ScalarName);
template <typename S>
class MarkerFit : public ::testing::Test {};
TYPED_TEST_SUITE(MarkerFit, Scalars, ScalarName);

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

// Issue 11: d = 10 mm, v = 1 mm/s, ramp 20 s: the old profile jumped from 7.5 mm back to 2.5 mm at t = 15 s.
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

// Issue 11: a zero feed distance moved +-0.125 mm. It must not move at all, with or without ramps.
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

// Issue 11: monotone, continuous, bounded and exact at the end for many (distance, speed, ramp), including zero,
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
  std::printf("[ feed ] %d profiles checked on 20000-step grids (%d triangular), %d refused as overflowing\n",
              checked, triangular, refused);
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
      {S(-0.01), S(0.001), S(0), Status::invalid_input},  {S(0.01), S(0), S(0), Status::invalid_input},
      {S(0.01), S(-1), S(0), Status::invalid_input},      {S(0.01), S(0.001), S(-1), Status::invalid_input},
      {S(-0), S(0.001), S(-mn), Status::invalid_input},   {nan, S(0.001), S(0), Status::non_finite_input},
      {S(0.01), nan, S(0), Status::non_finite_input},     {S(0.01), S(0.001), nan, Status::non_finite_input},
      {inf, S(0.001), S(0), Status::non_finite_input},    {S(0.01), inf, S(0), Status::non_finite_input},
      {S(0.01), S(0.001), inf, Status::non_finite_input}, {-inf, S(0.001), S(0), Status::non_finite_input},
      {mx, mn, S(0), Status::invalid_input},           // duration d / v overflows
      {S(0.01), mx, mn, Status::invalid_input},        // acceleration v / ramp overflows
      {mx / S(2), S(1), mx, Status::invalid_input},    // duration d / v + ramp overflows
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

// Issue 11: ScrewCoupling(1e-310) gave NaN rates with valid() true. A pitch whose 1 / P or 2 pi / P overflows is
// refused with a status; no exceptions, and an invalid coupling commands no motion.
TYPED_TEST(ScrewCoupling, DenormalPitchIsRefused) {
  using S = TypeParam;
  const S mx = std::numeric_limits<S>::max(), mn = std::numeric_limits<S>::min();
  const S denormal_pitch = std::is_same<S, double>::value ? S(1e-310) : S(1e-39);
  for (S pitch : {denormal_pitch, mn / S(4), std::numeric_limits<S>::denorm_min(), S(2) / mx, S(0), S(-0.002),
                  -mn}) {
    const ::coopkin::ScrewCoupling<S> c(pitch);
    EXPECT_FALSE(c.valid()) << pitch;
    EXPECT_EQ(c.status(), Status::invalid_input) << pitch;
    EXPECT_EQ(c.spin_rate(S(0.001)), S(0));
    EXPECT_EQ(c.theta_dot_for(S(0.001)), S(0));
    EXPECT_EQ(c.turns(S(0.01)), S(0));
  }
  for (S pitch : {std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity(),
                  -std::numeric_limits<S>::infinity()}) {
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

// Issue 11: poses at +-1e308 gave a NaN axial_gap with status ok. Far apart but representable: exact lengths; a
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

// Issue 11: the axis (0, 0, 1e200) normalised to a zero vector (norm overflows), so perpendicular parts gave angle 0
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

// Issue 11: a negative collinear_tolerance let collinear markers fit. Tolerances outside [sqrt(eps), 1) are refused.
TYPED_TEST(MarkerFit, NegativeCollinearToleranceIsRefused) {
  using S = TypeParam;
  const Pose<S> truth = make_pose<S>(Vec3<S>(S(0.1), S(0.4), S(0.45)), Vec3<S>(S(0.2), S(-0.4), S(1.0)));
  Eigen::Matrix<S, 3, 4> line, line_meas, body, meas;
  for (int i = 0; i < 4; ++i) line.col(i) = Vec3<S>(S(0.01) * S(i), S(0.02) * S(i), S(-0.01) * S(i));
  body << S(0.033), S(-0.02), S(0.01), S(0.0), S(-0.034), S(0.03), S(0.02), S(-0.03), S(-0.004), S(0.01),
      S(0.04), S(0.02);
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
