// SPDX-License-Identifier: BSD-3-Clause
// The symmetric formulation (dual_task.hpp): the cooperative task space's poses are what their
// definitions say (computed here independently: FK and Eigen's slerp), its Jacobian and accelerations are their
// finite-difference derivatives, the solve achieves the command (checked through the forward map), master/slave is
// its special case, a redundant pair's null-space term leaves the task alone and stays consistent at acceleration
// level, the weights set the documented norm, the time scaling is linear, and bad input gets a status.
#include <cstdio>

#include "robots.hpp"
#include "support.hpp"

namespace coopkin {
namespace test {
namespace {

template <typename S>
using M3 = Eigen::Matrix<S, 3, 3>;

template <typename S>
M3<S> random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaternion<double> q(n(rng), n(rng), n(rng), n(rng));
  q.normalize();
  return q.toRotationMatrix().cast<S>();
}

template <typename S>
Pose<S> random_base(std::mt19937& rng) {
  Pose<S> T = Pose<S>::Identity();
  T.linear() = random_rotation<S>(rng);
  std::uniform_real_distribution<double> u(-0.8, 0.8);
  T.translation() = Vec3<S>(S(u(rng)), S(u(rng)), S(u(rng)));
  return T;
}

/// The absolute and relative poses from their definitions, with FK and Eigen's slerp (independent of dual_task.hpp):
/// p_a = (p1 + p2) / 2, R_a = slerp(R2, R1 C, 1/2); T2_T_T1 = T2^-1 T1.
template <typename S, int NM, int NS>
void reference_poses(const CooperativePair<S, NM, NS>& pair, const Eigen::Matrix<S, NM, 1>& qm,
                     const Eigen::Matrix<S, NS, 1>& qs, const M3<S>& C, Pose<S>& A, Pose<S>& G) {
  const Pose<S> T2 = forward_kinematics(pair.master(), qm);
  const Pose<S> T1 = pair.slave_base() * forward_kinematics(pair.slave(), qs);
  const Eigen::Quaternion<S> q2(T2.linear()), q1(M3<S>(T1.linear() * C));
  A = Pose<S>::Identity();
  A.linear() = q2.slerp(S(0.5), q1).toRotationMatrix();
  A.translation() = S(0.5) * (T1.translation() + T2.translation());
  G = T2.inverse() * T1;
}

/// [dp/dt; omega] of a pose path by central differences (omega from log(T+ T-^T) / 2h, the frame's own axes).
template <typename S>
Vec6<S> fd_pose_twist(const Pose<S>& Tp, const Pose<S>& Tm, S h) {
  Vec6<S> t;
  t.template head<3>() = (Tp.translation() - Tm.translation()) / (S(2) * h);
  t.template tail<3>() = detail::log_so3(M3<S>(Tp.linear() * Tm.linear().transpose())) / (S(2) * h);
  return t;
}

template <typename S, int NM, int NS>
struct PairCase {
  CooperativePair<S, NM, NS> pair;
  M3<S> C;
};

/// A pair of corpus arms with a random slave base, an alignment that keeps the aligned relative angle well below
/// pi at qm, qs (C = (R2^T R1)^T times a random rotation of up to 2 rad).
template <typename S, int NM, int NS>
PairCase<S, NM, NS> make_case(const Chain<S, NM>& m, const Chain<S, NS>& s, std::mt19937& rng,
                              const Eigen::Matrix<S, NM, 1>& qm, const Eigen::Matrix<S, NS, 1>& qs) {
  const CooperativePair<S, NM, NS> pair(m, s, random_base<S>(rng));
  const Pose<S> T2 = forward_kinematics(m, qm), T1 = pair.slave_base() * forward_kinematics(s, qs);
  std::uniform_real_distribution<double> u(-1, 1);
  Vec3<S> axis(S(u(rng)), S(u(rng)), S(u(rng)));
  axis.normalize();
  const M3<S> turn = Eigen::AngleAxis<S>(S(2.0 * std::fabs(u(rng))), axis).toRotationMatrix();
  const M3<S> C = detail::orthonormalized<S>(M3<S>((T2.linear().transpose() * T1.linear()).transpose() * turn));
  return {pair, C};
}

template <typename S, int N>
Chain<S, Eigen::Dynamic> dynamic_chain(const Chain<S, N>& c) {
  return Chain<S, Eigen::Dynamic>(typename Chain<S, Eigen::Dynamic>::Joints(c.joints().begin(), c.joints().end()),
                                  c.tool());
}

template <typename S>
class DualTask : public ::testing::Test {};
TYPED_TEST_SUITE(DualTask, Scalars, ScalarName);

/// Jacobian = FD of the defined poses; dual_task_motion's poses = the definitions, its twists = J qdot, its
/// accelerations = FD of its twists along q(t) = q + qdot t + qddot t^2 / 2. Over UR5e+iiwa14, Panda+hostile7 and
/// hostile6+prismatic7 (skew axes, rpy origins, prismatic joints).
template <typename S, int NM, int NS>
void check_jacobian_and_motion(const Chain<S, NM>& m, const Chain<S, NS>& s, std::mt19937& rng, double& worst_j,
                               double& worst_pose, double& worst_acc) {
  for (int k = 0; k < 12; ++k) {
    const Eigen::Matrix<S, NM, 1> qm = random_q(m, rng, 0.1), vm = random_vec<S, NM>(NM, rng, 1.0),
                                  am = random_vec<S, NM>(NM, rng, 1.0);
    const Eigen::Matrix<S, NS, 1> qs = random_q(s, rng, 0.1), vs = random_vec<S, NS>(NS, rng, 1.0),
                                  as = random_vec<S, NS>(NS, rng, 1.0);
    const auto c = make_case(m, s, rng, qm, qs);
    const DualTaskJacobian<S, NM, NS> J =
        dual_task_jacobian(c.pair, ArmState(qm), ArmState(qs), coopkin::test::aligned_options(c.C));
    Eigen::Matrix<S, NM + NS, 1> x;
    x << vm, vs;
    const S h = S(Tol<S>::fd_step);
    Pose<S> Ap, Gp, Am, Gm, A0, G0;
    reference_poses<S, NM, NS>(c.pair, Eigen::Matrix<S, NM, 1>(qm + h * vm), Eigen::Matrix<S, NS, 1>(qs + h * vs), c.C,
                               Ap, Gp);
    reference_poses<S, NM, NS>(c.pair, Eigen::Matrix<S, NM, 1>(qm - h * vm), Eigen::Matrix<S, NS, 1>(qs - h * vs), c.C,
                               Am, Gm);
    reference_poses<S, NM, NS>(c.pair, qm, qs, c.C, A0, G0);
    Eigen::Matrix<S, 12, 1> fd;
    fd.template head<6>() = fd_pose_twist<S>(Ap, Am, h);
    // Relative: r_dot and the angular velocity of T2_R_T1 in T2 (left: log(G+ G-^T)).
    fd.template tail<6>() = fd_pose_twist<S>(Gp, Gm, h);
    const Eigen::Matrix<S, 12, 1> Jx = J * x;
    worst_j = std::max(worst_j, rel_err(Jx, fd));
    EXPECT_LT(rel_err(Jx, fd), Tol<S>::jacobian * 10) << "case " << k;

    const DualTaskMotion<S> mo = dual_task_motion(c.pair, ArmState<S, NM>(qm, vm, am), ArmState<S, NS>(qs, vs, as),
                                                  coopkin::test::aligned_options(c.C));
    worst_pose = std::max(
        {worst_pose, rel_err(mo.absolute.pose.matrix(), A0.matrix()), rel_err(mo.relative.pose.matrix(), G0.matrix())});
    EXPECT_LT(rel_err(mo.absolute.pose.matrix(), A0.matrix()), Tol<S>::fk_exact);
    EXPECT_LT(rel_err(mo.relative.pose.matrix(), G0.matrix()), Tol<S>::fk_exact);
    EXPECT_LT(rel_err(mo.absolute.twist, Jx.template head<6>()), Tol<S>::fk_exact);
    EXPECT_LT(rel_err(mo.relative.twist, Jx.template tail<6>()), Tol<S>::fk_exact);
    // Accelerations: d/dt of the twists along the quadratic joint path.
    const S ht = S(Tol<S>::fd_step) * S(10);
    auto motion_at = [&](S t) {
      return dual_task_motion(c.pair,
                              ArmState<S, NM>(Eigen::Matrix<S, NM, 1>(qm + t * vm + S(0.5) * t * t * am),
                                              Eigen::Matrix<S, NM, 1>(vm + t * am), am),
                              ArmState<S, NS>(Eigen::Matrix<S, NS, 1>(qs + t * vs + S(0.5) * t * t * as),
                                              Eigen::Matrix<S, NS, 1>(vs + t * as), as),
                              coopkin::test::aligned_options(c.C));
    };
    const DualTaskMotion<S> mp = motion_at(ht), mm = motion_at(-ht);
    Eigen::Matrix<S, 12, 1> acc, acc_fd;
    acc << mo.absolute.acceleration, mo.relative.acceleration;
    acc_fd << (mp.absolute.twist - mm.absolute.twist) / (S(2) * ht),
        (mp.relative.twist - mm.relative.twist) / (S(2) * ht);
    worst_acc = std::max(worst_acc, rel_err(acc, acc_fd));
    EXPECT_LT(rel_err(acc, acc_fd), Tol<S>::jacobian * 30) << "case " << k;
  }
}

TYPED_TEST(DualTask, JacobianAndAccelerationsAreTheDerivativesOfTheDefinedPoses) {
  using S = TypeParam;
  std::mt19937 rng(11);
  double wj = 0, wp = 0, wa = 0;
  check_jacobian_and_motion<S, 6, 7>(robots::ur5e<S>(), robots::iiwa14<S>(), rng, wj, wp, wa);
  check_jacobian_and_motion<S, 7, 7>(robots::panda<S>(), robots::hostile7<S>(), rng, wj, wp, wa);
  check_jacobian_and_motion<S, 6, 7>(robots::hostile6<S>(), robots::prismatic7<S>(), rng, wj, wp, wa);
  std::printf("[dual task %s] worst: Jacobian vs FD %.2e, poses vs definitions %.2e, accelerations vs FD %.2e\n",
              std::is_same<S, double>::value ? "double" : "float", wj, wp, wa);
}

/// Solve, then check the result through the forward map: dual_task_motion at (q, qdot, qddot) has the commanded
/// twists and accelerations (the acceleration solve taken at the state qdot = the velocity solution).
template <typename S, int NM, int NS>
double check_solve_achieves(const Chain<S, NM>& m, const Chain<S, NS>& s, std::mt19937& rng,
                            const DualTaskOptions<S>& opt, int cases) {
  double worst = 0;
  int compared = 0;
  for (int k = 0; k < cases; ++k) {
    const Eigen::Matrix<S, NM, 1> qm = random_q(m, rng, 0.2);
    const Eigen::Matrix<S, NS, 1> qs = random_q(s, rng, 0.2);
    auto c = make_case(m, s, rng, qm, qs);
    DualTaskOptions<S> o = opt;
    o.alignment = c.C;
    DualTaskMotion<S> cmd =
        dual_task_motion(c.pair, ArmState<S, NM>(qm, Eigen::Matrix<S, NM, 1>::Zero()),
                         ArmState<S, NS>(qs, Eigen::Matrix<S, NS, 1>::Zero()), coopkin::test::aligned_options(c.C));
    cmd.absolute.twist = random_vec<S, 6>(6, rng, 0.3);
    cmd.relative.twist = random_vec<S, 6>(6, rng, 0.1);
    cmd.absolute.acceleration = random_vec<S, 6>(6, rng, 0.5);
    cmd.relative.acceleration = random_vec<S, 6>(6, rng, 0.2);
    const ArmState<S, NM> m0(qm, Eigen::Matrix<S, NM, 1>::Zero());
    const ArmState<S, NS> s0(qs, Eigen::Matrix<S, NS, 1>::Zero());
    const DualTaskRatesResult<S, NM, NS> v = dual_task_rates(c.pair, m0, s0, cmd, o);
    if (v.status != Status::ok) continue;  // near a singularity: damped, not exact
    ++compared;
    const ArmState<S, NM> m1(qm, v.master.qdot);
    const ArmState<S, NS> s1(qs, v.slave.qdot);
    const DualTaskRatesResult<S, NM, NS> a = dual_task_rates(c.pair, m1, s1, cmd, o);
    EXPECT_EQ(a.status, Status::ok);
    EXPECT_LT(rel_err(a.master.qdot, v.master.qdot), Tol<S>::fk_exact * 10);  // qdot does not depend on the state's
    const DualTaskMotion<S> got =
        dual_task_motion(c.pair, ArmState<S, NM>(qm, a.master.qdot, a.master.qddot),
                         ArmState<S, NS>(qs, a.slave.qdot, a.slave.qddot), coopkin::test::aligned_options(c.C));
    Eigen::Matrix<S, 24, 1> want_v, got_v;
    want_v << cmd.absolute.twist, cmd.relative.twist, cmd.absolute.acceleration, cmd.relative.acceleration;
    got_v << got.absolute.twist, got.relative.twist, got.absolute.acceleration, got.relative.acceleration;
    worst = std::max(worst, rel_err(got_v, want_v));
  }
  EXPECT_GE(compared,
            cases / 2);  // most random instants are away from singularities: a solve that damps them all fails
  return worst;
}

TYPED_TEST(DualTask, TheSolveAchievesTheCommandedMotion) {
  using S = TypeParam;
  std::mt19937 rng(12);
  DualTaskOptions<S> o;
  o.check_limits = false;
  const double w6 = check_solve_achieves<S, 6, 6>(robots::ur5e<S>(), robots::hostile6<S>(), rng, o, 40);
  const double w7 = check_solve_achieves<S, 6, 7>(robots::ur5e<S>(), robots::iiwa14<S>(), rng, o, 40);
  const double w14 = check_solve_achieves<S, 7, 7>(robots::panda<S>(), robots::iiwa14<S>(), rng, o, 40);
  o.null_space.objective = NullSpaceObjective::joint_limit_avoidance;
  o.null_space.gain = S(2);
  const double w14n = check_solve_achieves<S, 7, 7>(robots::panda<S>(), robots::iiwa14<S>(), rng, o, 40);
  std::printf(
      "[dual task %s] achieved vs commanded motion, worst relative: 6+6 %.2e, 6+7 %.2e, 7+7 %.2e, "
      "7+7 with limit avoidance %.2e\n",
      std::is_same<S, double>::value ? "double" : "float", w6, w7, w14, w14n);
  const double tol = std::is_same<S, double>::value ? 1e-10 : 2e-3;
  EXPECT_LT(w6, tol);
  EXPECT_LT(w7, tol);
  EXPECT_LT(w14, tol);
  EXPECT_LT(w14n, tol);
  // The relative task first (DualTaskPriority::relative_first): where all 12 rows can be met, the same motion.
  DualTaskOptions<S> p = o;
  p.priority = DualTaskPriority::relative_first;
  std::mt19937 rng2(12);
  const double p14n = check_solve_achieves<S, 7, 7>(robots::panda<S>(), robots::iiwa14<S>(), rng2, p, 40);
  p.null_space = DualTaskOptions<S>{}.null_space;
  const double p6 = check_solve_achieves<S, 6, 6>(robots::ur5e<S>(), robots::hostile6<S>(), rng2, p, 40);
  const double p7 = check_solve_achieves<S, 6, 7>(robots::ur5e<S>(), robots::prismatic7<S>(), rng2, p, 40);
  std::printf(
      "[dual task %s] relative first: achieved vs commanded, worst relative: 7+7 with limit avoidance %.2e, "
      "6+6 %.2e, 6+7 (prismatic) %.2e\n",
      std::is_same<S, double>::value ? "double" : "float", p14n, p6, p7);
  EXPECT_LT(p14n, tol);
  EXPECT_LT(p6, tol);
  EXPECT_LT(p7, tol);
}

/// detail::PriorityInverse on random 12 x n matrices (n = 12, 13 and a run-time 33): with both blocks of full rank it
/// is the pseudo-inverse (Eigen's complete orthogonal decomposition) and its solve_transpose is its transpose
/// (v . K b = K^T v . b); with a row of J_a in J_r's row space (J of rank 11) J_r K b = b_r still holds to rounding,
/// the status is singular and relative_status ok; with J_r itself of rank 5, relative_status is not ok.
template <int N>
void check_priority_inverse(Eigen::Index n, std::mt19937& rng, double& worst_pinv, double& worst_adjoint,
                            double& worst_relative) {
  using Mat = Eigen::Matrix<double, 12, N>;
  using Col = Eigen::Matrix<double, N, 1>;
  std::normal_distribution<double> gauss(0, 1);
  DampingOptions<double> exact;
  exact.damping_threshold = 1e-6;
  exact.singular_threshold = 1e-9;
  for (int k = 0; k < 10; ++k) {
    Mat J(12, n);
    for (int i = 0; i < 12; ++i)
      for (Eigen::Index j = 0; j < n; ++j) J(i, j) = gauss(rng);
    Eigen::Matrix<double, 12, 1> b;
    for (int i = 0; i < 12; ++i) b(i) = gauss(rng);
    detail::PriorityInverse<double, N> K;
    K.reserve(n);
    ASSERT_EQ(K.compute(J, exact), Status::ok) << "n " << n << " case " << k;
    Col x(n), v(n);
    K.solve(b, x);
    const Eigen::VectorXd ref =
        Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd>(Eigen::MatrixXd(J)).solve(Eigen::VectorXd(b));
    worst_pinv = std::max(worst_pinv, rel_err(x, ref));
    for (Eigen::Index j = 0; j < n; ++j) v(j) = gauss(rng);
    const Eigen::Matrix<double, 12, 1> t = K.solve_transpose(v);
    worst_adjoint =
        std::max(worst_adjoint, std::fabs(v.dot(x) - t.dot(b)) / (v.norm() * x.norm() + t.norm() * b.norm()));
    // Row 0 of J_a in J_r's row space: the 12 rows cannot all be met, the relative ones can.
    Mat Js = J;
    Eigen::Matrix<double, 6, 1> coef;
    for (int i = 0; i < 6; ++i) coef(i) = gauss(rng);
    Js.row(0) = coef.transpose() * J.template bottomRows<6>();
    EXPECT_EQ(K.compute(Js, DampingOptions<double>{}), Status::singular);
    EXPECT_EQ(K.relative_status(), Status::ok);
    K.solve(b, x);
    EXPECT_TRUE(detail::all_finite(x));
    const Eigen::Matrix<double, 6, 1> rr = Js.template bottomRows<6>() * x - b.template tail<6>();
    worst_relative = std::max(worst_relative, rr.norm() / b.template tail<6>().norm());
    // Row 11 of J_r in the span of rows 6-10: the relative task itself cannot be met.
    Mat Jr5 = J;
    Jr5.row(11) = coef.template head<5>().transpose() * J.template middleRows<5>(6);
    K.compute(Jr5, DampingOptions<double>{});
    EXPECT_NE(K.relative_status(), Status::ok);
    EXPECT_NE(K.status(), Status::ok);
    K.solve(b, x);
    EXPECT_TRUE(detail::all_finite(x));
    // Damped J_r: solve_transpose is still the transpose of what solve applies (the redundant null-space terms use it).
    const Eigen::Matrix<double, 12, 1> t5 = K.solve_transpose(v);
    worst_adjoint =
        std::max(worst_adjoint, std::fabs(v.dot(x) - t5.dot(b)) / (v.norm() * x.norm() + t5.norm() * b.norm()));
  }
}

/// What `ok` means with the relative task first (docs/math.md): the two 6-row blocks are undamped, which can hold
/// where the 12 rows' sigma_min is below the singular threshold. The review's example: J_r = 0.03 [I, 0],
/// J_a = [I, 0.03 I]. The weighted inverse says singular, the priority inverse ok with sigma_min 0.03, both tasks met,
/// the rates within the documented bound and sigma_min(J) within the documented factor of the blocks'.
TEST(DualTaskPriority, OkMeansTheBlocksAreUndampedAndTheRatesKeepTheirBound) {
  using Mat = Eigen::Matrix<double, 12, Eigen::Dynamic>;
  Mat J = Mat::Zero(12, 12);
  J.topLeftCorner<6, 6>().setIdentity();
  J.topRightCorner<6, 6>() = 0.03 * Eigen::Matrix<double, 6, 6>::Identity();
  J.bottomLeftCorner<6, 6>() = 0.03 * Eigen::Matrix<double, 6, 6>::Identity();
  Eigen::Matrix<double, 12, 1> b = Eigen::Matrix<double, 12, 1>::Zero();
  b.tail<6>().setConstant(0.01);
  detail::DampedInverse<double, Eigen::Dynamic, 12> whole;
  whole.reserve(12);
  EXPECT_EQ(whole.compute(J, DampingOptions<double>{}), Status::singular);
  detail::PriorityInverse<double, Eigen::Dynamic> K;
  K.reserve(12);
  EXPECT_EQ(K.compute(J, DampingOptions<double>{}), Status::ok);
  EXPECT_NEAR(K.min_singular_value(), 0.03, 1e-12);
  Eigen::VectorXd x(12);
  K.solve(b, x);
  EXPECT_LT((J * x - b).norm(), 1e-13);
  const double sigma_j = Eigen::JacobiSVD<Eigen::MatrixXd>(Eigen::MatrixXd(J)).singularValues().minCoeff();
  const double ja = J.topRows<6>().norm(), sr = 0.03, sh = K.min_singular_value();
  const double bound = b.tail<6>().norm() / sr + (b.head<6>().norm() + ja * b.tail<6>().norm() / sr) / sh;
  std::printf("[dual task priority] review's example: sigma_min(J) %.2e, blocks %.2e, |x| %.2f <= bound %.2f\n",
              sigma_j, sh, x.norm(), bound);
  EXPECT_LT(x.norm(), bound);
  EXPECT_GT(x.norm(), 1);  // large rates, as the bound allows: the status does not promise J's conditioning
  EXPECT_GE(sigma_j * (1 + ja / sr), std::min(sr, sh) * (1 - 1e-12));
}

TEST(DualTaskPriority, PriorityInverseIsThePseudoInverseAndKeepsTheRelativeRows) {
  std::mt19937 rng(33);
  double worst_pinv = 0, worst_adjoint = 0, worst_relative = 0;
  // Run-time sizes only (the same arithmetic as the fixed sizes, which the solves' tests run): compiling the
  // fixed-size inverses here cost this file a third of its compile.
  check_priority_inverse<Eigen::Dynamic>(12, rng, worst_pinv, worst_adjoint, worst_relative);
  check_priority_inverse<Eigen::Dynamic>(13, rng, worst_pinv, worst_adjoint, worst_relative);
  check_priority_inverse<Eigen::Dynamic>(33, rng, worst_pinv, worst_adjoint, worst_relative);
  std::printf(
      "[dual task priority] PriorityInverse on random 12 x 12, 13, 33: vs the COD pseudo-inverse %.2e, "
      "adjoint %.2e, relative rows at rank 11 %.2e\n",
      worst_pinv, worst_adjoint, worst_relative);
  EXPECT_LT(worst_pinv, 1e-10);
  EXPECT_LT(worst_adjoint, 1e-12);
  EXPECT_LT(worst_relative, 1e-11);
}

/// Where all 12 rows can be met, the relative-first answer is the weighted one (both are the minimum-norm solution
/// in the arms' weighted norm: docs/math.md, task priority), velocity and acceleration, with uneven task and arm
/// weights, feedback and the null-space objective of a redundant pair.
template <typename S, int NM, int NS>
double check_priority_matches_weighted(const Chain<S, NM>& m, const Chain<S, NS>& s, std::mt19937& rng,
                                       NullSpaceObjective objective, int cases, int& compared) {
  double worst = 0;
  for (int k = 0; k < cases; ++k) {
    const Eigen::Matrix<S, NM, 1> qm = random_q(m, rng, 0.2), vm = random_vec<S, NM>(NM, rng, 0.3);
    const Eigen::Matrix<S, NS, 1> qs = random_q(s, rng, 0.2), vs = random_vec<S, NS>(NS, rng, 0.3);
    const auto c = make_case(m, s, rng, qm, qs);
    DualTaskMotion<S> cmd =
        dual_task_motion(c.pair, ArmState<S, NM>(qm, vm), ArmState<S, NS>(qs, vs), coopkin::test::aligned_options(c.C));
    cmd.absolute.twist = random_vec<S, 6>(6, rng, 0.3);
    cmd.relative.acceleration = random_vec<S, 6>(6, rng, 0.2);
    cmd.absolute.pose.translation() += random_vec<S, 3>(3, rng, 0.01);  // a pose error for the feedback
    DualTaskOptions<S> o;
    o.alignment = c.C;
    o.pose_gain = S(5);
    o.accel_stiffness = S(20);
    o.accel_damping = S(4);
    o.weights.master = S(2);
    o.weights.relative_angular = S(0.3);
    o.null_space.objective = objective;
    o.null_space.gain = S(1.5);
    // Exact solves: a low damping threshold (the random instants of these arms have sigma_min near 0.02).
    o.damping.damping_threshold = S(2e-3);
    o.damping.singular_threshold = S(1e-4);
    const auto w = dual_task_rates(c.pair, ArmState<S, NM>(qm, vm), ArmState<S, NS>(qs, vs), cmd, o);
    o.priority = DualTaskPriority::relative_first;
    const auto p = dual_task_rates(c.pair, ArmState<S, NM>(qm, vm), ArmState<S, NS>(qs, vs), cmd, o);
    if (w.status != Status::ok || p.status != Status::ok) continue;
    ++compared;
    EXPECT_EQ(p.relative_status, Status::ok);
    EXPECT_EQ(w.relative_status, Status::ok);
    worst = std::max({worst, rel_err(p.master.qdot, w.master.qdot), rel_err(p.slave.qdot, w.slave.qdot),
                      rel_err(p.master.qddot, w.master.qddot), rel_err(p.slave.qddot, w.slave.qddot)});
  }
  return worst;
}

TYPED_TEST(DualTask, RelativeFirstIsTheWeightedAnswerWhereAllRowsCanBeMet) {
  using S = TypeParam;
  std::mt19937 rng(31);
  int c6 = 0, c7 = 0, c14 = 0;
  const double w6 = check_priority_matches_weighted<S, 6, 6>(robots::ur5e<S>(), robots::hostile6<S>(), rng,
                                                             NullSpaceObjective::none, 30, c6);
  const double w7 = check_priority_matches_weighted<S, 6, 7>(robots::hostile6<S>(), robots::iiwa14<S>(), rng,
                                                             NullSpaceObjective::joint_centering, 30, c7);
  const double w14 = check_priority_matches_weighted<S, 7, 7>(robots::panda<S>(), robots::hostile7<S>(), rng,
                                                              NullSpaceObjective::joint_limit_avoidance, 30, c14);
  std::printf(
      "[dual task %s] relative first vs weighted where both are ok, worst relative: 6+6 %.2e (%d of 30), "
      "6+7 centering %.2e (%d), 7+7 limit avoidance %.2e (%d)\n",
      std::is_same<S, double>::value ? "double" : "float", w6, c6, w7, c7, w14, c14);
  EXPECT_GE(c6, 15);
  EXPECT_GE(c7, 15);
  EXPECT_GE(c14, 15);
  const double tol = std::is_same<S, double>::value ? 1e-9 : 2e-3;
  EXPECT_LT(w6, tol);
  EXPECT_LT(w7, tol);
  EXPECT_LT(w14, tol);
}

/// Where the 12 rows cannot all be met (a master at its wrist singularity, q5 = 0 and 1e-4 rad from it; a slave at
/// its stretched, aligned zero pose), the relative task first keeps the grasp: the achieved relative twist (central
/// differences of T2^-1 T1 from FK, independent of dual_task.hpp) and acceleration (dual_task_motion of the answer)
/// are the commanded ones, relative_status is ok, the status damped or singular, and the absolute motion gave way
/// (its residual is not 0). The weighted solve of the same tick gives way on the relative rows too.
template <typename S, int NM, int NS>
void check_relative_first_keeps_the_grasp(const Chain<S, NM>& m, const Chain<S, NS>& s,
                                          const Eigen::Matrix<S, NM, 1>& qm, const Eigen::Matrix<S, NS, 1>& qs,
                                          std::mt19937& rng, NullSpaceObjective objective, double& worst_v,
                                          double& worst_a, double& weighted_v) {
  const auto c = make_case(m, s, rng, qm, qs);
  DualTaskMotion<S> cmd = dual_task_motion(c.pair, ArmState(qm), ArmState(qs), coopkin::test::aligned_options(c.C));
  cmd.absolute.twist = random_vec<S, 6>(6, rng, 0.3);
  cmd.absolute.acceleration = random_vec<S, 6>(6, rng, 0.3);
  cmd.relative.twist = random_vec<S, 6>(6, rng, 0.1);
  cmd.relative.acceleration = random_vec<S, 6>(6, rng, 0.2);
  DualTaskOptions<S> o;
  o.check_limits = false;
  o.alignment = c.C;
  o.null_space.objective = objective;
  o.priority = DualTaskPriority::relative_first;
  const ArmState<S, NM> m0(qm, Eigen::Matrix<S, NM, 1>::Zero());
  const ArmState<S, NS> s0(qs, Eigen::Matrix<S, NS, 1>::Zero());
  const auto v = dual_task_rates(c.pair, m0, s0, cmd, o);
  EXPECT_TRUE(v.status == Status::damped || v.status == Status::singular) << to_string(v.status);
  EXPECT_EQ(v.relative_status, Status::ok);
  {  // The run-time-sized solver object (its fixed-size twin) reports the same, field by field.
    using Dyn = Eigen::Matrix<S, Eigen::Dynamic, 1>;
    const CooperativePair<S, Eigen::Dynamic, Eigen::Dynamic> pd(dynamic_chain(c.pair.master()),
                                                                dynamic_chain(c.pair.slave()), c.pair.slave_base());
    DualTaskSolver<S, Eigen::Dynamic, Eigen::Dynamic> solver(pd);
    const ArmState<S, Eigen::Dynamic> md(Dyn(qm), Dyn::Zero(NM)), sd(Dyn(qs), Dyn::Zero(NS));
    const auto& r = solver.rates(md, sd, cmd, o);
    EXPECT_EQ(r.status, v.status);
    EXPECT_EQ(r.relative_status, v.relative_status);
    EXPECT_EQ(r.absolute_residual_norm, v.absolute_residual_norm);
    EXPECT_EQ(r.relative_residual_norm, v.relative_residual_norm);
    EXPECT_TRUE(r.master.qdot == Dyn(v.master.qdot) && r.slave.qdot == Dyn(v.slave.qdot));
  }
  const auto a = dual_task_rates(c.pair, ArmState<S, NM>(qm, v.master.qdot), ArmState<S, NS>(qs, v.slave.qdot), cmd, o);
  EXPECT_EQ(a.relative_status, Status::ok);
  EXPECT_TRUE(detail::all_finite(a.master.qddot) && detail::all_finite(a.slave.qddot));
  // The relative twist by central differences of the defined relative pose along qdot.
  const S h = S(Tol<S>::fd_step);
  Pose<S> Ap, Gp, Am, Gm;
  reference_poses<S, NM, NS>(c.pair, Eigen::Matrix<S, NM, 1>(qm + h * v.master.qdot),
                             Eigen::Matrix<S, NS, 1>(qs + h * v.slave.qdot), c.C, Ap, Gp);
  reference_poses<S, NM, NS>(c.pair, Eigen::Matrix<S, NM, 1>(qm - h * v.master.qdot),
                             Eigen::Matrix<S, NS, 1>(qs - h * v.slave.qdot), c.C, Am, Gm);
  const Vec6<S> rel_fd = fd_pose_twist<S>(Gp, Gm, h), abs_fd = fd_pose_twist<S>(Ap, Am, h);
  // Central differences: O(h^2) and rounding (double 1e-9, float 2e-4 measured); the weighted solve is off by 1e-2.
  const double fd_tol = std::is_same<S, double>::value ? 1e-7 : 1e-3;
  worst_v = std::max(worst_v, rel_err(rel_fd, cmd.relative.twist));
  EXPECT_LT(rel_err(rel_fd, cmd.relative.twist), fd_tol);
  // The absolute motion gave way, and the result's residuals say which rows did.
  EXPECT_GT((abs_fd - cmd.absolute.twist).norm(), 1e-3 * cmd.absolute.twist.norm());
  EXPECT_GT(v.absolute_residual_norm, S(1e-3) * cmd.absolute.twist.norm());
  EXPECT_LT(v.relative_residual_norm, (std::is_same<S, double>::value ? S(1e-11) : S(1e-4)));
  const DualTaskMotion<S> got =
      dual_task_motion(c.pair, ArmState<S, NM>(qm, a.master.qdot, a.master.qddot),
                       ArmState<S, NS>(qs, a.slave.qdot, a.slave.qddot), coopkin::test::aligned_options(c.C));
  worst_a = std::max(worst_a, rel_err(got.relative.acceleration, cmd.relative.acceleration));
  EXPECT_LT(rel_err(got.relative.acceleration, cmd.relative.acceleration),
            (std::is_same<S, double>::value ? 1e-11 : 1e-4));
  // The weighted compromise on the same tick gives up some of the relative motion.
  o.priority = DualTaskPriority::weighted;
  const auto w = dual_task_rates(c.pair, m0, s0, cmd, o);
  EXPECT_NE(w.relative_status, Status::ok);
  reference_poses<S, NM, NS>(c.pair, Eigen::Matrix<S, NM, 1>(qm + h * w.master.qdot),
                             Eigen::Matrix<S, NS, 1>(qs + h * w.slave.qdot), c.C, Ap, Gp);
  reference_poses<S, NM, NS>(c.pair, Eigen::Matrix<S, NM, 1>(qm - h * w.master.qdot),
                             Eigen::Matrix<S, NS, 1>(qs - h * w.slave.qdot), c.C, Am, Gm);
  weighted_v = std::min(weighted_v, rel_err(fd_pose_twist<S>(Gp, Gm, h), cmd.relative.twist));
}

TYPED_TEST(DualTask, RelativeFirstKeepsTheGraspWhereTheAbsoluteMotionGivesWay) {
  using S = TypeParam;
  std::mt19937 rng(32);
  double worst_v = 0, worst_a = 0, weighted_v = 1e300;
  int cases = 0;
  for (int k = 0; k < 8; ++k) {
    // UR5e master at (q5 = 0) and near (1e-4) its wrist singularity, hostile6 or iiwa14 slave at random.
    const auto m = robots::ur5e<S>();
    Eigen::Matrix<S, 6, 1> qm = random_q(m, rng, 0.3);
    qm(4) = k % 2 ? S(1e-4) : S(0);
    const auto s6 = robots::hostile6<S>();
    const auto s7 = robots::iiwa14<S>();
    check_relative_first_keeps_the_grasp<S, 6, 6>(m, s6, qm, random_q(s6, rng, 0.3), rng, NullSpaceObjective::none,
                                                  worst_v, worst_a, weighted_v);
    check_relative_first_keeps_the_grasp<S, 6, 7>(m, s7, qm, random_q(s7, rng, 0.3), rng,
                                                  NullSpaceObjective::joint_centering, worst_v, worst_a, weighted_v);
    // Panda master at random, iiwa14 slave stretched with its axes aligned (q = 0: rank 5 of its 6 x 7 Jacobian).
    const auto pm = robots::panda<S>();
    check_relative_first_keeps_the_grasp<S, 7, 7>(pm, s7, random_q(pm, rng, 0.3), Eigen::Matrix<S, 7, 1>::Zero(), rng,
                                                  NullSpaceObjective::joint_limit_avoidance, worst_v, worst_a,
                                                  weighted_v);
    cases += 3;
  }
  std::printf(
      "[dual task %s] relative first at %d singular ticks: relative twist vs command (FD of FK) worst %.2e, "
      "relative acceleration %.2e; the weighted solve's relative twist off by at least %.2e\n",
      std::is_same<S, double>::value ? "double" : "float", cases, worst_v, worst_a, weighted_v);
  EXPECT_GT(weighted_v, 1e-3);
}

/// Master/slave is the special case with the master's rates given: slave_rates' answer, turned into a command by
/// dual_task_motion, is dual_task_rates' answer (unique for 6+6; for 6+7 the null space is the slave's alone and both
/// are minimum-norm there).
template <typename S, int NS>
double check_master_slave(const Chain<S, 6>& m, const Chain<S, NS>& s, std::mt19937& rng, int cases) {
  double worst = 0;
  int compared = 0;
  for (int k = 0; k < cases; ++k) {
    const Eigen::Matrix<S, 6, 1> qm = random_q(m, rng, 0.2), vm = random_vec<S, 6>(6, rng, 0.5),
                                 am = random_vec<S, 6>(6, rng, 0.5);
    const Eigen::Matrix<S, NS, 1> qs = random_q(s, rng, 0.2), vs0 = random_vec<S, NS>(NS, rng, 0.3);
    const CooperativePair<S, 6, NS> pair(m, s, random_base<S>(rng));
    Grasp<S> g = closing_grasp(pair, ArmState(qm), ArmState(qs), Vec3<S>(S(0.6), S(0), S(0.8)));
    g.r_dot = random_vec<S, 3>(3, rng, 0.05);
    g.theta_dot = S(0.3);
    g.r_ddot = random_vec<S, 3>(3, rng, 0.05);
    g.theta_ddot = S(-0.2);
    CooperationOptions<S> co;
    co.check_limits = false;
    // The slave state's qdot is the velocity solution (a consistent tick), so both accelerations are taken at it.
    const SlaveRatesResult<S, NS> sr0 = slave_rates(pair, ArmState<S, 6>(qm, vm, am), ArmState<S, NS>(qs, vs0), g, co);
    const SlaveRatesResult<S, NS> sr =
        slave_rates(pair, ArmState<S, 6>(qm, vm, am), ArmState<S, NS>(qs, sr0.qdot), g, co);
    if (sr.status != Status::ok) continue;
    const M3<S> C = g.rotation_offset.transpose();
    const DualTaskMotion<S> cmd = dual_task_motion(
        pair, ArmState<S, 6>(qm, vm, am), ArmState<S, NS>(qs, sr.qdot, sr.qddot), coopkin::test::aligned_options(C));
    DualTaskOptions<S> o;
    o.check_limits = false;
    o.alignment = C;
    // The relative motion the grasp itself commands (the master/slave task) is the one the slave's answer makes.
    const FrameMotion<S> rel = relative_motion(g);
    EXPECT_LT(rel_err(rel.twist, cmd.relative.twist), Tol<S>::fk_exact * 100);
    EXPECT_LT(rel_err(rel.acceleration, cmd.relative.acceleration), Tol<S>::fk_exact * 1000);
    EXPECT_LT(rel_err(rel.pose.matrix(), cmd.relative.pose.matrix()), Tol<S>::fk_exact * 10);
    const DualTaskRatesResult<S, 6, NS> d =
        dual_task_rates(pair, ArmState<S, 6>(qm, vm), ArmState<S, NS>(qs, sr.qdot), cmd, o);
    if (d.status != Status::ok) continue;
    ++compared;
    const double e = std::max({rel_err(d.master.qdot, vm), rel_err(d.slave.qdot, sr.qdot), rel_err(d.master.qddot, am),
                               rel_err(d.slave.qddot, sr.qddot)});
    worst = std::max(worst, e);
  }
  EXPECT_GT(compared, cases / 2);
  return worst;
}

TYPED_TEST(DualTask, MasterSlaveIsTheSpecialCase) {
  using S = TypeParam;
  std::mt19937 rng(13);
  const double w6 = check_master_slave<S, 6>(robots::ur5e<S>(), robots::hostile6<S>(), rng, 40);
  const double w7 = check_master_slave<S, 7>(robots::ur5e<S>(), robots::iiwa14<S>(), rng, 40);
  std::printf("[dual task %s] symmetric vs master/slave rates, worst relative: 6+6 %.2e, 6+7 %.2e\n",
              std::is_same<S, double>::value ? "double" : "float", w6, w7);
  const double tol = std::is_same<S, double>::value ? 1e-9 : 5e-3;
  EXPECT_LT(w6, tol);
  EXPECT_LT(w7, tol);
}

/// The four pose errors a feedback term closes, measured through the forward map (dual_task_motion): absolute
/// position and rotation against the commanded absolute pose (O2), relative position and rotation against the
/// commanded relative pose (T2).
template <typename S>
Eigen::Matrix<double, 4, 1> pose_errors(const DualTaskMotion<S>& actual, const DualTaskMotion<S>& cmd) {
  const Pose<S>& A = actual.absolute.pose;
  const Pose<S>& G = actual.relative.pose;
  Eigen::Matrix<double, 4, 1> e;
  e << double((cmd.absolute.pose.translation() - A.translation()).norm()),
      double(detail::log_so3(M3<S>(cmd.absolute.pose.linear() * A.linear().transpose())).norm()),
      double((cmd.relative.pose.translation() - G.translation()).norm()),
      double(detail::log_so3(M3<S>(cmd.relative.pose.linear() * G.linear().transpose())).norm());
  return e;
}

/// The pose feedback closes on the documented errors, with their signs and frames: commanded absolute and relative
/// poses offset from the actual ones and zero commanded twists and accelerations.
/// - Velocity level (pose_gain k, q integrated by RK4 at 1 ms): each of the four errors decays as exp(-k t) exactly
///   (docs/math.md: d/dt |e| = -k |e| for each; a wrong sign grows, a wrong frame turns the error and changes the
///   rate).
/// - Acceleration level (accel_stiffness k_s = w^2, accel_damping k_d = 2 w, from rest, (q, qdot) by RK4): the
///   critically damped (1 + w t) exp(-w t), to second order in the errors (4 mm and 20 mrad absolute, 2 mm and
///   10 mrad relative).
/// UR5e master, iiwa14 slave (6+7: the task rows are met exactly, the slave's null space is free).
template <typename S>
void check_feedback(double& worst_v, double& worst_a, int& skipped) {
  const auto m = robots::ur5e<S>();
  const auto sl = robots::iiwa14<S>();
  std::mt19937 rng(27);
  int run = 0;
  for (int attempt = 0; attempt < 50 && run < 3; ++attempt) {
    const Eigen::Matrix<S, 6, 1> qm0 = random_q(m, rng, 0.25);
    const Eigen::Matrix<S, 7, 1> qs0 = random_q(sl, rng, 0.25);
    const auto c = make_case(m, sl, rng, qm0, qs0);
    DualTaskMotion<S> cmd =
        dual_task_motion(c.pair, ArmState<S, 6>(qm0, Eigen::Matrix<S, 6, 1>::Zero()),
                         ArmState<S, 7>(qs0, Eigen::Matrix<S, 7, 1>::Zero()), coopkin::test::aligned_options(c.C));
    {  // well away from singularities (the decay laws hold where the task is met exactly, status ok)
      DualTaskOptions<S> o;
      o.alignment = c.C;
      const auto r = dual_task_rates(c.pair, ArmState<S, 6>(qm0, Eigen::Matrix<S, 6, 1>::Zero()),
                                     ArmState<S, 7>(qs0, Eigen::Matrix<S, 7, 1>::Zero()), cmd, o);
      if (!(r.status == Status::ok && r.diagnostics.min_singular_value > S(0.05))) continue;
    }
    // A run whose path comes near a singularity (a solve not ok: damped, so the decay law does not hold) is
    // skipped and another configuration drawn; three must complete.
    bool near_singular = false;
    double dev_v = 0, dev_a = 0;
    cmd.absolute.twist.setZero();
    cmd.absolute.acceleration.setZero();
    cmd.relative.twist.setZero();
    cmd.relative.acceleration.setZero();
    auto offset = [&](Pose<S>& T, double dp, double dr) {
      Vec3<S> u = random_vec<S, 3>(3, rng, 1.0), w = random_vec<S, 3>(3, rng, 1.0);
      T.translation() += S(dp) * u.normalized();
      T.linear() =
          detail::orthonormalized<S>(M3<S>(Eigen::AngleAxis<S>(S(dr), w.normalized()).toRotationMatrix() * T.linear()));
    };
    // Velocity level: errors of any size decay exactly; acceleration level: small ones (second order).
    for (int level = 0; level < 2; ++level) {
      DualTaskMotion<S> target = cmd;
      const double size = level == 0 ? 0.5 : 0.2;
      offset(target.absolute.pose, 0.02 * size, 0.1 * size);
      offset(target.relative.pose, 0.01 * size, 0.05 * size);
      DualTaskOptions<S> o;
      o.check_limits = false;
      o.alignment = c.C;
      const double k = 5, w = 10;
      if (level == 0)
        o.pose_gain = S(k);
      else {
        o.accel_stiffness = S(w * w);
        o.accel_damping = S(2 * w);
      }
      // The state is integrated in double for both scalars (float rounding of q += dt q_dot at 1 ms would swamp
      // the small late errors); the solve and the forward map run in S.
      using V13 = Eigen::Matrix<double, 13, 1>;
      V13 q, v = V13::Zero();
      q << qm0.template cast<double>(), qs0.template cast<double>();
      // (qdot, qddot) of the solve at (q, v).
      auto rates = [&](const V13& qq, const V13& vv, V13& qd, V13& qdd) {
        const Eigen::Matrix<S, 13, 1> qs = qq.cast<S>(), vs = vv.cast<S>();
        const auto r = dual_task_rates(c.pair, ArmState<S, 6>(qs.template head<6>(), vs.template head<6>()),
                                       ArmState<S, 7>(qs.template tail<7>(), vs.template tail<7>()), target, o);
        if (r.status != Status::ok) near_singular = true;
        qd << r.master.qdot.template cast<double>(), r.slave.qdot.template cast<double>();
        qdd << r.master.qddot.template cast<double>(), r.slave.qddot.template cast<double>();
      };
      auto errors = [&]() {
        const Eigen::Matrix<S, 13, 1> qs = q.cast<S>(), vs = v.cast<S>();
        return pose_errors(dual_task_motion(c.pair, ArmState<S, 6>(qs.template head<6>(), vs.template head<6>()),
                                            ArmState<S, 7>(qs.template tail<7>(), vs.template tail<7>()),
                                            coopkin::test::aligned_options(c.C)),
                           target);
      };
      const Eigen::Matrix<double, 4, 1> e0 = errors();
      const double dt = 1e-3;
      const int steps = 400;
      for (int i = 0; i < steps; ++i) {
        V13 d1, a1, d2, a2, d3, a3, d4, a4;
        if (level == 0) {  // q' = qdot(q)
          rates(q, v, d1, a1);
          rates(q + 0.5 * dt * d1, v, d2, a2);
          rates(q + 0.5 * dt * d2, v, d3, a3);
          rates(q + dt * d3, v, d4, a4);
          q += dt / 6 * (d1 + 2 * d2 + 2 * d3 + d4);
        } else {  // (q, v)' = (v, qddot(q, v))
          rates(q, v, d1, a1);
          const V13 q2 = q + 0.5 * dt * v, v2 = v + 0.5 * dt * a1;
          rates(q2, v2, d2, a2);
          const V13 q3 = q + 0.5 * dt * v2, v3 = v + 0.5 * dt * a2;
          rates(q3, v3, d3, a3);
          const V13 q4 = q + dt * v3, v4 = v + dt * a3;
          rates(q4, v4, d4, a4);
          q += dt / 6 * (v + 2 * v2 + 2 * v3 + v4);
          v += dt / 6 * (a1 + 2 * a2 + 2 * a3 + a4);
        }
      }
      const double t = steps * 1e-3;
      const double decay = level == 0 ? std::exp(-k * t) : (1 + w * t) * std::exp(-w * t);
      const Eigen::Matrix<double, 4, 1> e = errors();
      for (int j = 0; j < 4; ++j) {
        const double dev = std::fabs(e(j) / (e0(j) * decay) - 1);
        (level == 0 ? dev_v : dev_a) = std::max(level == 0 ? dev_v : dev_a, dev);
      }
    }
    if (near_singular) {
      ++skipped;
      continue;
    }
    ++run;
    worst_v = std::max(worst_v, dev_v);
    worst_a = std::max(worst_a, dev_a);
  }
  EXPECT_EQ(run, 3);
}

TYPED_TEST(DualTask, PoseErrorsDecayAtTheGainRates) {
  using S = TypeParam;
  double worst_v = 0, worst_a = 0;
  int skipped = 0;
  check_feedback<S>(worst_v, worst_a, skipped);
  std::printf(
      "[dual task %s] feedback: error / predicted decay - 1, worst of 4 errors x 3 runs: pose_gain %.2e, "
      "accel_stiffness + accel_damping %.2e (%d runs skipped near a singularity)\n",
      std::is_same<S, double>::value ? "double" : "float", worst_v, worst_a, skipped);
  // Measured gcc / clang: velocity 2.5e-11 / 3.6e-11 double, 5.0e-4 / 9.9e-4 float; acceleration 1.1e-4 /
  // 7.6e-5 double (the second-order term of 4 mm / 20 mrad errors), 2.0e-3 / 5.4e-3 float.
  const bool dbl = std::is_same<S, double>::value;
  const double tol_v = dbl ? 1e-9 : 1e-2, tol_a = dbl ? 1e-3 : 2e-2;
  EXPECT_LT(worst_v, tol_v);
  EXPECT_LT(worst_a, tol_a);
}

/// A 33-joint run-time chain (axes cycling through x, y, z; limits +-3 rad, 2 rad/s, 5 rad/s^2).
Chain<double, Eigen::Dynamic> long_chain() {
  typename Chain<double, Eigen::Dynamic>::Joints js;
  for (int i = 0; i < 33; ++i)
    js.push_back(Joint<double>::revolute(pose_xyz_rpy<double>(0.02, 0.01, 0.03, 0.3 * i, 0.1, 0.2),
                                         Vec3<double>(double(i % 3 == 0), double(i % 3 == 1), double(i % 3 == 2)),
                                         JointLimits<double>{-3, 3, 2, 5}));
  return Chain<double, Eigen::Dynamic>(js);
}

/// A 7+7 pair (Panda master, iiwa14 slave) at a random instant with a random command.
struct Instant {
  CooperativePair<double, 7, 7> pair;
  Eigen::Matrix<double, 7, 1> qm, qs, vm, vs;
  DualTaskMotion<double> cmd;
  Eigen::Matrix3d C;
};
Instant random_instant(std::mt19937& rng) {
  const auto m = robots::panda<double>();
  const auto s = robots::iiwa14<double>();
  const Eigen::Matrix<double, 7, 1> qm = random_q(m, rng, 0.3), qs = random_q(s, rng, 0.3);
  const auto c = make_case(m, s, rng, qm, qs);
  Instant in{c.pair, qm, qs, random_vec<double, 7>(7, rng, 0.3), random_vec<double, 7>(7, rng, 0.3), {}, c.C};
  in.cmd = dual_task_motion(c.pair, ArmState<double, 7>(qm, in.vm), ArmState<double, 7>(qs, in.vs),
                            coopkin::test::aligned_options(c.C));
  in.cmd.absolute.twist = random_vec<double, 6>(6, rng, 0.2);
  in.cmd.absolute.acceleration = random_vec<double, 6>(6, rng, 0.3);
  in.cmd.relative.twist = random_vec<double, 6>(6, rng, 0.05);
  return in;
}

/// Undamped, the weights change nothing (docs/math.md): the answer is the minimum-norm solution of the task (checked
/// against Eigen's complete orthogonal decomposition of J, and of J D: the weighted norm's minimiser is the same,
/// because the null space is the product of the arms'), for uneven task and arm weights alike.
TEST(DualTaskWeights, UndampedSolutionsIgnoreTheWeights) {
  std::mt19937 rng(21);
  double worst = 0, worst_task_weights = 0;
  int compared = 0, compared_uneven = 0;
  for (int k = 0; k < 30; ++k) {
    const Instant in = random_instant(rng);
    DualTaskOptions<double> o;
    o.check_limits = false;
    o.alignment = in.C;
    o.weights.master = 3.0;
    o.weights.slave = 0.5;
    // Exact solves only (the comparison is of the undamped weighted minimum norm): a low damping threshold.
    o.damping.damping_threshold = 1e-4;
    o.damping.singular_threshold = 1e-6;
    const auto r =
        dual_task_rates(in.pair, ArmState<double, 7>(in.qm, in.vm), ArmState<double, 7>(in.qs, in.vs), in.cmd, o);
    if (r.status != Status::ok) continue;  // a random configuration near a singularity (damped: not exact)
    ++compared;
    const DualTaskJacobian<double, 7, 7> J =
        dual_task_jacobian(in.pair, ArmState(in.qm), ArmState(in.qs), coopkin::test::aligned_options(in.C));
    Eigen::Matrix<double, 12, 1> b;
    b << in.cmd.absolute.twist, in.cmd.relative.twist;
    Eigen::Matrix<double, 14, 1> d;
    d << Eigen::Matrix<double, 7, 1>::Constant(1 / 3.0), Eigen::Matrix<double, 7, 1>::Constant(1 / 0.5);
    const Eigen::MatrixXd JD = J * d.asDiagonal();
    const Eigen::VectorXd y = Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd>(JD).solve(Eigen::VectorXd(b));
    const Eigen::VectorXd x_ref = d.asDiagonal() * y;
    const Eigen::VectorXd x_plain =
        Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd>(Eigen::MatrixXd(J)).solve(Eigen::VectorXd(b));
    EXPECT_LT(rel_err(x_ref, x_plain), 1e-8);
    Eigen::Matrix<double, 14, 1> x;
    x << r.master.qdot, r.slave.qdot;
    worst = std::max(worst, rel_err(x, x_ref));
    // Task weights change nothing while the task is met exactly.
    DualTaskOptions<double> o2 = o;
    o2.weights.absolute_linear = 2;
    o2.weights.relative_angular = 0.5;
    const auto r2 =
        dual_task_rates(in.pair, ArmState<double, 7>(in.qm, in.vm), ArmState<double, 7>(in.qs, in.vs), in.cmd, o2);
    // Uneven weights lower sigma_min of the weighted matrix: where that damps, it says so (and is not compared).
    if (r2.status != Status::ok) continue;
    ++compared_uneven;
    Eigen::Matrix<double, 14, 1> x2;
    x2 << r2.master.qdot, r2.slave.qdot;
    worst_task_weights = std::max(worst_task_weights, rel_err(x2, x));
  }
  std::printf(
      "[dual task weights] undamped: vs the COD minimum norm %.2e (%d of 30 instants ok); uneven task weights "
      "%.2e (%d ok)\n",
      worst, compared, worst_task_weights, compared_uneven);
  EXPECT_GE(compared_uneven, 20);
  // Near-singular instants are kept (sigma_min down to 1e-4): the fast path's (J J^T)^-1 squares their condition.
  EXPECT_GE(compared, 25);
  EXPECT_LT(worst, 2e-9);
  EXPECT_LT(worst_task_weights, 2e-9);
}

/// Near a singularity the weights decide the damped compromise: with a heavy relative weight the relative rows'
/// residual shrinks (the grasp is kept, the absolute motion is given up first); a heavy master weight moves the
/// master less; and scaling every weight alike (to the valid bounds 1e-6 and 1e6) changes nothing, status included.
TEST(DualTaskWeights, NearASingularityTheHeavierBlockIsKept) {
  const auto m = robots::ur5e<double>();
  const auto s = robots::hostile6<double>();
  std::mt19937 rng(22);
  Eigen::Matrix<double, 6, 1> qm = random_q(m, rng, 0.3);
  qm(4) = 1e-4;  // UR5e wrist singularity (q5 = 0)
  const Eigen::Matrix<double, 6, 1> qs = random_q(s, rng, 0.3);
  const auto c = make_case(m, s, rng, qm, qs);
  DualTaskMotion<double> cmd = dual_task_motion(c.pair, ArmState<double, 6>(qm, Eigen::Matrix<double, 6, 1>::Zero()),
                                                ArmState<double, 6>(qs, Eigen::Matrix<double, 6, 1>::Zero()),
                                                coopkin::test::aligned_options(c.C));
  cmd.absolute.twist << 0.05, 0.02, 0.0, 0.3, -0.2, 0.4;
  cmd.relative.twist << 0.01, 0.0, 0.02, 0.1, 0.2, -0.1;
  auto solve = [&](double w_rel, double w_master, double scale) {
    DualTaskOptions<double> o;
    o.check_limits = false;
    o.alignment = c.C;
    o.damping.damping_threshold = 0.05;
    o.damping.max_damping = 0.05;
    o.damping.singular_threshold = 1e-6;  // uneven weights lower sigma_min: keep the compromise `damped`
    o.weights.absolute_linear = o.weights.absolute_angular = scale;
    o.weights.relative_linear = o.weights.relative_angular = w_rel * scale;
    o.weights.master = w_master * scale;
    o.weights.slave = scale;
    return dual_task_rates(c.pair, ArmState<double, 6>(qm, Eigen::Matrix<double, 6, 1>::Zero()),
                           ArmState<double, 6>(qs, Eigen::Matrix<double, 6, 1>::Zero()), cmd, o);
  };
  auto rel_residual = [&](double w_rel) {
    const auto r = solve(w_rel, 1, 1);
    EXPECT_TRUE(r.status == Status::damped || r.status == Status::singular) << to_string(r.status);
    Eigen::Matrix<double, 12, 1> x;
    x << r.master.qdot, r.slave.qdot;
    const Eigen::Matrix<double, 12, 1> t =
        dual_task_jacobian(c.pair, ArmState(qm), ArmState(qs), coopkin::test::aligned_options(c.C)) * x;
    return (t.tail<6>() - cmd.relative.twist).norm();
  };
  const double even = rel_residual(1), heavy = rel_residual(100);
  const auto m1 = solve(1, 1, 1), m10 = solve(1, 10, 1);
  std::printf(
      "[dual task weights] damped relative residual: weight 1 %.2e, weight 100 %.2e; master |qdot| with "
      "master weight 1 %.3f, 10 %.3f\n",
      even, heavy, m1.master.qdot.norm(), m10.master.qdot.norm());
  EXPECT_GT(even, 0);
  EXPECT_LT(heavy, 0.2 * even);
  EXPECT_EQ(m10.status, Status::damped);
  EXPECT_LT(m10.master.qdot.norm(), 0.9 * m1.master.qdot.norm());
  for (double scale : {1e-6, 1e6}) {
    const auto r = solve(1, 1, scale);
    EXPECT_EQ(r.status, m1.status) << scale;
    EXPECT_LT(rel_err(r.master.qdot, m1.master.qdot) + rel_err(r.slave.qdot, m1.slave.qdot), 1e-9) << scale;
  }
}

/// A redundant pair's acceleration is the time derivative of its velocity solution, with limit avoidance and uneven
/// weights: central differences of qdot(q(t), command(t)) along q(t) = q + qdot t + qddot t^2 / 2 (O(h^2)).
TEST(DualTaskRedundant, AccelerationIsTheDerivativeOfTheVelocitySolution) {
  std::mt19937 rng(26);
  double worst = 0;
  int compared = 0;
  for (int k = 0; k < 60; ++k) {
    const Instant in = random_instant(rng);
    DualTaskOptions<double> o;
    o.check_limits = false;
    o.alignment = in.C;
    o.weights.master = 2;
    o.weights.slave = 1;
    o.null_space.objective = k % 2 ? NullSpaceObjective::joint_limit_avoidance : NullSpaceObjective::joint_centering;
    o.null_space.gain = 1.5;
    const ArmState<double, 7> m0(in.qm, Eigen::Matrix<double, 7, 1>::Zero()),
        s0(in.qs, Eigen::Matrix<double, 7, 1>::Zero());
    const auto v = dual_task_rates(in.pair, m0, s0, in.cmd, o);
    if (v.status != Status::ok) continue;
    const auto a = dual_task_rates(in.pair, ArmState<double, 7>(in.qm, v.master.qdot),
                                   ArmState<double, 7>(in.qs, v.slave.qdot), in.cmd, o);
    if (a.status != Status::ok) continue;
    ++compared;
    const double h = 1e-5;
    auto qdot_at = [&](double t) {
      const Eigen::Matrix<double, 7, 1> qm = in.qm + t * v.master.qdot + 0.5 * t * t * a.master.qddot;
      const Eigen::Matrix<double, 7, 1> qs = in.qs + t * v.slave.qdot + 0.5 * t * t * a.slave.qddot;
      DualTaskMotion<double> c = in.cmd;
      c.absolute.twist += t * in.cmd.absolute.acceleration;
      c.relative.twist += t * in.cmd.relative.acceleration;
      const auto r = dual_task_rates(in.pair, ArmState<double, 7>(qm, Eigen::Matrix<double, 7, 1>::Zero()),
                                     ArmState<double, 7>(qs, Eigen::Matrix<double, 7, 1>::Zero()), c, o);
      Eigen::Matrix<double, 14, 1> x;
      x << r.master.qdot, r.slave.qdot;
      return x;
    };
    Eigen::Matrix<double, 14, 1> fd = (qdot_at(h) - qdot_at(-h)) / (2 * h), acc;
    acc << a.master.qddot, a.slave.qddot;
    worst = std::max(worst, rel_err(acc, fd));
  }
  std::printf(
      "[dual task redundant] qddot vs d/dt of the velocity solution (limit avoidance / centering, weights 2 / "
      "1): worst %.2e relative over %d undamped instants of 60\n",
      worst, compared);
  EXPECT_GE(compared, 20);
  EXPECT_LT(worst, 1e-6);
}

/// Every option at its bounds, every size, NaN and overflow: a status, and finite outputs of the right sizes.
TEST(DualTaskBounds, BadInputGetsAStatusAndFiniteOutputs) {
  std::mt19937 rng(23);
  const Instant in = random_instant(rng);
  const ArmState<double, 7> ms(in.qm, in.vm), ss(in.qs, in.vs);
  DualTaskOptions<double> base;
  base.alignment = in.C;
  auto expect = [&](const DualTaskRatesResult<double, 7, 7>& r, Status st, const char* what) {
    EXPECT_EQ(r.status, st) << what << ": " << to_string(r.status);
    EXPECT_TRUE(detail::all_finite(r.master.qdot) && detail::all_finite(r.slave.qdot) &&
                detail::all_finite(r.master.qddot) && detail::all_finite(r.slave.qddot))
        << what;
    EXPECT_EQ(r.master.qdot.size(), 7);
    if (!usable(st)) {
      EXPECT_TRUE(r.master.qdot.isZero() && r.slave.qddot.isZero()) << what;
    }
  };
  expect(dual_task_rates(in.pair, ms, ss, in.cmd, base), Status::ok, "nominal");
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  for (double w : {0.0, -1.0, nan, inf, 1e300, 1e-300}) {
    for (int field = 0; field < 6; ++field) {
      DualTaskOptions<double> o = base;
      double* f[6] = {&o.weights.absolute_linear,  &o.weights.absolute_angular, &o.weights.relative_linear,
                      &o.weights.relative_angular, &o.weights.master,           &o.weights.slave};
      *f[field] = w;
      expect(dual_task_rates(in.pair, ms, ss, in.cmd, o), Status::invalid_input, "weight");
    }
  }
  {  // The priority: a value outside the enum is refused, and a refusal's relative_status is the status it returns.
    DualTaskOptions<double> o = base;
    o.priority = static_cast<DualTaskPriority>(7);
    const auto r = dual_task_rates(in.pair, ms, ss, in.cmd, o);
    expect(r, Status::invalid_input, "priority 7");
    EXPECT_EQ(r.relative_status, Status::invalid_input);
    o.priority = DualTaskPriority::relative_first;
    expect(dual_task_rates(in.pair, ms, ss, in.cmd, o), Status::ok, "relative first");
    Eigen::Matrix<double, 7, 1> qnan = in.qm;
    qnan(2) = nan;
    const auto rn = dual_task_rates(in.pair, ArmState<double, 7>(qnan, in.vm), ss, in.cmd, o);
    expect(rn, Status::non_finite_input, "relative first, NaN joint");
    EXPECT_EQ(rn.relative_status, Status::non_finite_input);
    o.hold_limits = true;  // held in the weighted priority only (test_saturation): refused with relative_first
    expect(dual_task_rates(in.pair, ms, ss, in.cmd, o), Status::invalid_input, "relative first, hold_limits");
    // Damping at its bounds: max_damping 0 (the singular inverse as it is) and huge.
    o.hold_limits = false;
    for (double md : {0.0, 1e6}) {
      o.damping.max_damping = md;
      const auto rd = dual_task_rates(in.pair, ms, ss, in.cmd, o);
      EXPECT_TRUE(detail::all_finite(rd.master.qdot) && detail::all_finite(rd.slave.qddot)) << md;
    }
  }
  for (double g : {-1.0, nan, inf}) {
    DualTaskOptions<double> o = base;
    o.pose_gain = g;
    expect(dual_task_rates(in.pair, ms, ss, in.cmd, o), Status::invalid_input, "pose_gain");
    o = base;
    o.accel_damping = g;
    expect(dual_task_rates(in.pair, ms, ss, in.cmd, o), Status::invalid_input, "accel_damping");
    o = base;
    o.null_space.gain = g;
    expect(dual_task_rates(in.pair, ms, ss, in.cmd, o), Status::invalid_input, "null_space.gain");
    o = base;
    o.accel_stiffness = g;
    expect(dual_task_rates(in.pair, ms, ss, in.cmd, o), Status::invalid_input, "accel_stiffness");
    o = base;
    o.limit_horizon = g;
    expect(dual_task_rates(in.pair, ms, ss, in.cmd, o), Status::invalid_input, "limit_horizon");
    for (int field = 0; field < 3; ++field) {
      o = base;
      double* f[3] = {&o.damping.damping_threshold, &o.damping.max_damping, &o.damping.singular_threshold};
      *f[field] = g;
      expect(dual_task_rates(in.pair, ms, ss, in.cmd, o), Status::invalid_input, "damping option");
    }
  }
  {
    DualTaskOptions<double> o = base;
    o.damping.max_damping = 1e4;  // above DampingOptions' bound (1e3)
    expect(dual_task_rates(in.pair, ms, ss, in.cmd, o), Status::invalid_input, "max_damping 1e4");
    // Zero gains and thresholds are valid; zero horizon too.
    o = base;
    o.limit_horizon = 0;
    o.damping.damping_threshold = o.damping.max_damping = o.damping.singular_threshold = 0;
    const auto r0 = dual_task_rates(in.pair, ms, ss, in.cmd, o);
    EXPECT_TRUE(usable(r0.status)) << to_string(r0.status);
    // Huge finite gains on a pose error: a term or the solution overflows; a status, finite rates, never ok.
    DualTaskMotion<double> off = in.cmd;
    off.absolute.pose.translation().x() += 0.1;
    for (double k : {1e300, std::numeric_limits<double>::max()}) {
      o = base;
      o.pose_gain = o.accel_stiffness = o.accel_damping = k;
      const auto r = dual_task_rates(in.pair, ms, ss, off, o);
      // invalid_input (a term overflows), singular (the solution does), or usable rates flagged at their limits.
      EXPECT_TRUE(r.status == Status::invalid_input || r.status == Status::singular ||
                  (usable(r.status) && (r.master.limits.any() || r.slave.limits.any())))
          << k << ": " << to_string(r.status);
      EXPECT_TRUE(detail::all_finite(r.master.qdot) && detail::all_finite(r.slave.qdot) &&
                  detail::all_finite(r.master.qddot) && detail::all_finite(r.slave.qddot));
      EXPECT_FALSE(r.ok());
    }
  }
  {
    DualTaskOptions<double> o = base;
    o.alignment(0, 0) += 0.1;
    expect(dual_task_rates(in.pair, ms, ss, in.cmd, o), Status::invalid_input, "alignment not a rotation");
    // An alignment accepted as a rotation (to is_rotation's 1e-6) is used projected onto SO(3), as every accepted
    // rotation is: the quaternion of an unprojected matrix would not turn with the frames, and J would not be the
    // derivative of the reported pose (by 2.8e-7 for this stretch).
    const Eigen::Matrix3d stretch =
        Eigen::Matrix3d::Identity() + 4e-7 * Eigen::Vector3d(1, -0.5, 0.3).asDiagonal().toDenseMatrix();
    o.alignment = base.alignment * stretch;
    ASSERT_TRUE(o.valid());
    DualTaskOptions<double> p = base;
    p.alignment = detail::orthonormalized<double>(o.alignment);
    const auto ra = dual_task_rates(in.pair, ms, ss, in.cmd, o), rp = dual_task_rates(in.pair, ms, ss, in.cmd, p);
    EXPECT_EQ(ra.status, rp.status);
    EXPECT_TRUE(ra.master.qdot == rp.master.qdot && ra.slave.qddot == rp.slave.qddot);
    EXPECT_TRUE(dual_task_jacobian(in.pair, ArmState(in.qm), ArmState(in.qs), o) ==
                dual_task_jacobian(in.pair, ArmState(in.qm), ArmState(in.qs), p));
    EXPECT_TRUE(dual_task_motion(in.pair, ms, ss, o).absolute.pose.matrix() ==
                dual_task_motion(in.pair, ms, ss, p).absolute.pose.matrix());
    // The aligned relative rotation at pi: C such that R2^T R1 C = Rot_x(pi).
    const Pose<double> T2 = forward_kinematics(in.pair.master(), in.qm);
    const Pose<double> T1 = in.pair.slave_base() * forward_kinematics(in.pair.slave(), in.qs);
    o.alignment = (T2.linear().transpose() * T1.linear()).transpose() *
                  Eigen::Matrix3d(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
    expect(dual_task_rates(in.pair, ms, ss, in.cmd, o), Status::invalid_input, "aligned relative rotation at pi");
    // Near pi the frame is about to flip: refused beyond max_aligned_angle() (174.3 deg), solved below it, and
    // the angle is reported either way.
    auto at_angle = [&](double phi) {
      o.alignment = (T2.linear().transpose() * T1.linear()).transpose() *
                    Eigen::Matrix3d(Eigen::AngleAxisd(phi, Eigen::Vector3d(0.6, 0.0, 0.8)));
      return dual_task_rates(in.pair, ms, ss, in.cmd, o);
    };
    const auto near_pi = at_angle(M_PI - 1e-3);
    expect(near_pi, Status::invalid_input, "aligned relative rotation near pi");
    EXPECT_NEAR(near_pi.aligned_angle, M_PI - 1e-3, 1e-9);
    const auto below = at_angle(max_aligned_angle<double>() - 1e-6);
    EXPECT_TRUE(usable(below.status)) << to_string(below.status);
    EXPECT_NEAR(below.aligned_angle, max_aligned_angle<double>() - 1e-6, 1e-9);
    EXPECT_EQ(at_angle(max_aligned_angle<double>() + 1e-6).status, Status::invalid_input);
    EXPECT_NEAR(max_aligned_angle<double>(), 3.0415, 1e-4);
  }
  {
    DualTaskMotion<double> cmd = in.cmd;
    cmd.relative.pose.linear()(0, 1) += 0.1;
    expect(dual_task_rates(in.pair, ms, ss, cmd, base), Status::invalid_input, "command rotation");
    cmd = in.cmd;
    cmd.absolute.twist(2) = nan;
    expect(dual_task_rates(in.pair, ms, ss, cmd, base), Status::non_finite_input, "NaN command");
    cmd = in.cmd;
    cmd.absolute.acceleration(4) = 1e300;
    cmd.absolute.twist(4) = 1e300;
    const auto r = dual_task_rates(in.pair, ms, ss, cmd, base);
    EXPECT_TRUE(r.status == Status::invalid_input || r.status == Status::ok) << to_string(r.status);
    EXPECT_TRUE(detail::all_finite(r.master.qdot) && detail::all_finite(r.slave.qddot));
    if (r.status == Status::ok) {
      EXPECT_TRUE(r.master.limits.any());
    }
  }
  {
    ArmState<double, 7> bad = ms;
    bad.q(3) = nan;
    expect(dual_task_rates(in.pair, bad, ss, in.cmd, base), Status::non_finite_input, "NaN q");
    bad = ss;
    bad.qdot(0) = inf;
    expect(dual_task_rates(in.pair, ms, bad, in.cmd, base), Status::non_finite_input, "Inf qdot");
    bad = ss;
    bad.qdot(0) = 1e300;
    const auto r = dual_task_rates(in.pair, ms, bad, in.cmd, base);
    EXPECT_TRUE(r.status == Status::invalid_input || r.status == Status::singular) << to_string(r.status);
    EXPECT_TRUE(detail::all_finite(r.master.qddot) && detail::all_finite(r.slave.qddot));
  }
  // Too few joints (4 + 6 < 12), and run-time sizes that do not match.
  {
    const auto scara = robots::scara<double>();
    const auto ur = robots::ur5e<double>();
    const CooperativePair<double, 4, 6> small(scara, ur, Pose<double>::Identity());
    const auto r = dual_task_rates(small, ArmState<double, 4>(), ArmState<double, 6>(), DualTaskMotion<double>{});
    EXPECT_EQ(r.status, Status::invalid_input);
    EXPECT_EQ(r.master.qdot.size(), 4);
    using Dyn = Eigen::VectorXd;
    const CooperativePair<double, Eigen::Dynamic, Eigen::Dynamic> pd(
        dynamic_chain(in.pair.master()), dynamic_chain(in.pair.slave()), in.pair.slave_base());
    const ArmState<double, Eigen::Dynamic> md(Dyn(in.qm), Dyn(in.vm)), sd(Dyn(in.qs), Dyn(in.vs));
    DualTaskOptions<double> o = base;
    o.null_space.objective = NullSpaceObjective::joint_limit_avoidance;
    const auto rf = dual_task_rates(in.pair, ms, ss, in.cmd, o);
    const auto rd = dual_task_rates(pd, md, sd, in.cmd, o);
    EXPECT_EQ(rd.status, rf.status);
    EXPECT_LT(rel_err(rd.master.qdot, rf.master.qdot) + rel_err(rd.slave.qddot, rf.slave.qddot), 1e-12);
    {  // the relative task first at run-time sizes: the fixed-size answer
      DualTaskOptions<double> op = o;
      op.priority = DualTaskPriority::relative_first;
      const auto pf = dual_task_rates(in.pair, ms, ss, in.cmd, op);
      const auto pdyn = dual_task_rates(pd, md, sd, in.cmd, op);
      EXPECT_EQ(pdyn.status, pf.status);
      EXPECT_EQ(pdyn.relative_status, pf.relative_status);
      EXPECT_LT(rel_err(pdyn.master.qdot, pf.master.qdot) + rel_err(pdyn.slave.qddot, pf.slave.qddot), 1e-12);
    }
    const ArmState<double, Eigen::Dynamic> short_state(Dyn(in.qs.head(6)), Dyn(in.vs.head(6)));
    const auto rs = dual_task_rates(pd, md, short_state, in.cmd, o);
    EXPECT_EQ(rs.status, Status::invalid_input);
    EXPECT_EQ(rs.slave.qdot.size(), 7);
    const ArmState<double, Eigen::Dynamic> empty;
    EXPECT_EQ(dual_task_rates(pd, empty, sd, in.cmd, o).status, Status::invalid_input);
    // 33 + 33 joints: a long run-time chain pair still answers (bounded work, a status, finite rates).
    const Chain<double, Eigen::Dynamic> longc = long_chain();
    const CooperativePair<double, Eigen::Dynamic, Eigen::Dynamic> lp(longc, longc,
                                                                     pose_xyz_rpy<double>(0.3, 0, 0, 0, 0, 0));
    const ArmState<double, Eigen::Dynamic> l0(Dyn::Constant(33, 0.2), Dyn::Zero(33));
    DualTaskOptions<double> lo;
    lo.null_space.objective = NullSpaceObjective::joint_centering;
    const auto cmd = dual_task_motion(lp, l0, l0);
    const auto rl = dual_task_rates(lp, l0, l0, cmd, lo);
    EXPECT_TRUE(usable(rl.status) || rl.status == Status::singular) << to_string(rl.status);
    EXPECT_TRUE(detail::all_finite(rl.master.qdot) && detail::all_finite(rl.slave.qddot));
    lo.priority = DualTaskPriority::relative_first;
    const auto rlp = dual_task_rates(lp, l0, l0, cmd, lo);
    EXPECT_TRUE(usable(rlp.status) || rlp.status == Status::singular) << to_string(rlp.status);
    EXPECT_TRUE(detail::all_finite(rlp.master.qdot) && detail::all_finite(rlp.slave.qddot));
    lo.priority = DualTaskPriority::weighted;
    // 4 + 33 joints: enough in total, but a 4-joint arm makes the 12-row task rank deficient on every tick.
    const CooperativePair<double, Eigen::Dynamic, Eigen::Dynamic> short_master(
        dynamic_chain(scara), longc, pose_xyz_rpy<double>(0.3, 0, 0, 0, 0, 0));
    const ArmState<double, Eigen::Dynamic> s4(Dyn::Zero(4), Dyn::Zero(4));
    const auto r4 = dual_task_rates(short_master, s4, l0, cmd, lo);
    EXPECT_EQ(r4.status, Status::invalid_input);
    EXPECT_EQ(r4.master.qdot.size(), 4);
    EXPECT_EQ(r4.slave.qdot.size(), 33);
  }
}

/// Time scaling: at scale s and path acceleration sdot both arms' rates are s V and s^2 A + sdot V (the solve run on
/// the scaled command), max_scale keeps every speed and acceleration limit and a little more breaks one, and a bad
/// scale is invalid_input.
TEST(DualTaskScaling, RatesScaleAsDocumentedAndMaxScaleIsTheLimit) {
  std::mt19937 rng(24);
  double worst = 0;
  int bound = 0, usable_count = 0;
  for (int k = 0; k < 30; ++k) {
    Instant in = random_instant(rng);
    in.cmd.absolute.twist *= 8;  // too fast for the arms in places
    in.cmd.absolute.acceleration *= 30;
    DualTaskOptions<double> o;
    o.alignment = in.C;
    const auto ts = dual_task_time_scaling(in.pair, ArmState(in.qm), ArmState(in.qs), in.cmd, 0.7, o);
    if (!usable(ts.status)) {  // a random configuration at a singularity: no scale, and it says so
      EXPECT_EQ(ts.max_scale, 0);
      EXPECT_FALSE(ts.ok());
      continue;
    }
    ++usable_count;
    const double s = 0.7, sdot = 0.3;
    DualTaskMotion<double> c = in.cmd;
    c.absolute.twist = s * in.cmd.absolute.twist;
    c.relative.twist = s * in.cmd.relative.twist;
    c.absolute.acceleration = s * s * in.cmd.absolute.acceleration + sdot * in.cmd.absolute.twist;
    c.relative.acceleration = s * s * in.cmd.relative.acceleration + sdot * in.cmd.relative.twist;
    o.check_limits = false;
    const auto v = dual_task_rates(in.pair, ArmState<double, 7>(in.qm, Eigen::Matrix<double, 7, 1>::Zero()),
                                   ArmState<double, 7>(in.qs, Eigen::Matrix<double, 7, 1>::Zero()), c, o);
    const auto a = dual_task_rates(in.pair, ArmState<double, 7>(in.qm, v.master.qdot),
                                   ArmState<double, 7>(in.qs, v.slave.qdot), c, o);
    worst =
        std::max({worst, rel_err(v.master.qdot, Eigen::Matrix<double, 7, 1>(s * ts.master.qdot_nominal)),
                  rel_err(v.slave.qdot, Eigen::Matrix<double, 7, 1>(s * ts.slave.qdot_nominal)),
                  rel_err(a.master.qddot,
                          Eigen::Matrix<double, 7, 1>(s * s * ts.master.qddot_nominal + sdot * ts.master.qdot_nominal)),
                  rel_err(a.slave.qddot,
                          Eigen::Matrix<double, 7, 1>(s * s * ts.slave.qddot_nominal + sdot * ts.slave.qdot_nominal))});
    // max_scale against the limits of both arms.
    auto within = [&](double sc) {
      bool ok = true;
      for (int i = 0; i < 7; ++i) {
        const auto& lm = in.pair.master().joint(i).limits();
        const auto& ls = in.pair.slave().joint(i).limits();
        // The products in TimeScalingResult's order (|V| s, (|A| s) s): max_scale is rounded to pass exactly these.
        ok = ok && std::fabs(ts.master.qdot_nominal(i)) * sc <= lm.velocity &&
             (std::fabs(ts.master.qddot_nominal(i)) * sc) * sc <= lm.acceleration &&
             std::fabs(ts.slave.qdot_nominal(i)) * sc <= ls.velocity &&
             (std::fabs(ts.slave.qddot_nominal(i)) * sc) * sc <= ls.acceleration;
      }
      return ok;
    };
    EXPECT_TRUE(within(ts.max_scale));
    EXPECT_EQ(ts.max_scale, std::min(ts.master.max_scale, ts.slave.max_scale));
    if (ts.max_scale < 1) {
      ++bound;
      EXPECT_FALSE(within(ts.max_scale * (1 + 1e-9)));
    }
    EXPECT_EQ(ts.feasible,
              ts.master.feasible && ts.slave.feasible &&
                  std::max(ts.master.sdot_min, ts.slave.sdot_min) <= std::min(ts.master.sdot_max, ts.slave.sdot_max));
    if (ts.feasible) {
      EXPECT_EQ(ts.sdot_min, std::max(ts.master.sdot_min, ts.slave.sdot_min));
      EXPECT_EQ(ts.sdot_max, std::min(ts.master.sdot_max, ts.slave.sdot_max));
    }
  }
  std::printf("[dual task scaling] scaled solves vs s V and s^2 A + sdot V: %.2e; max_scale < 1 in %d of %d usable\n",
              worst, bound, usable_count);
  EXPECT_GE(usable_count, 20);
  // Exact algebra; the rounding is that of the solves at instants with sigma_min down to the damping threshold
  // (measured 2.3e-12 with gcc, 1.4e-11 with clang).
  EXPECT_LT(worst, 1e-9);
  EXPECT_GT(bound, 10);
  std::mt19937 rng2(25);
  const Instant in = random_instant(rng2);
  DualTaskOptions<double> o;
  o.alignment = in.C;
  for (double bad : {-1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    const auto ts = dual_task_time_scaling(in.pair, ArmState(in.qm), ArmState(in.qs), in.cmd, bad, o);
    EXPECT_EQ(ts.status, Status::invalid_input);
    EXPECT_EQ(ts.max_scale, 0);
    EXPECT_FALSE(ts.ok());
  }
  // Invalid options (a weight, the damping, the alignment), NaN joints, wrong run-time sizes, a 33-joint pair.
  auto refused = [&](const DualTaskScalingResult<double, Eigen::Dynamic, Eigen::Dynamic>& ts, Status st,
                     const char* what) {
    EXPECT_EQ(ts.status, st) << what << ": " << to_string(ts.status);
    EXPECT_EQ(ts.max_scale, 0) << what;
    EXPECT_FALSE(ts.ok()) << what;
    EXPECT_TRUE(detail::all_finite(ts.master.qdot_nominal) && detail::all_finite(ts.slave.qddot_nominal)) << what;
  };
  {
    const auto ok = dual_task_time_scaling(in.pair, ArmState(in.qm), ArmState(in.qs), in.cmd, 0.5, o);
    EXPECT_TRUE(usable(ok.status)) << to_string(ok.status);
    DualTaskOptions<double> b = o;
    b.weights.slave = 0;
    EXPECT_EQ(dual_task_time_scaling(in.pair, ArmState(in.qm), ArmState(in.qs), in.cmd, 0.5, b).status,
              Status::invalid_input);
    b = o;
    b.damping.max_damping = -1;
    EXPECT_EQ(dual_task_time_scaling(in.pair, ArmState(in.qm), ArmState(in.qs), in.cmd, 0.5, b).status,
              Status::invalid_input);
    b = o;
    b.alignment *= 2;
    EXPECT_EQ(dual_task_time_scaling(in.pair, ArmState(in.qm), ArmState(in.qs), in.cmd, 0.5, b).status,
              Status::invalid_input);
    Eigen::Matrix<double, 7, 1> qn = in.qm;
    qn(2) = std::numeric_limits<double>::quiet_NaN();
    const auto tn = dual_task_time_scaling(in.pair, ArmState(qn), ArmState(in.qs), in.cmd, 0.5, o);
    EXPECT_EQ(tn.status, Status::non_finite_input);
    EXPECT_EQ(tn.max_scale, 0);
    using Dyn = Eigen::VectorXd;
    const CooperativePair<double, Eigen::Dynamic, Eigen::Dynamic> pd(
        dynamic_chain(in.pair.master()), dynamic_chain(in.pair.slave()), in.pair.slave_base());
    const auto td = dual_task_time_scaling(pd, ArmState(Dyn(in.qm)), ArmState(Dyn(in.qs)), in.cmd, 0.5, o);
    EXPECT_EQ(td.status, ok.status);
    EXPECT_EQ(td.max_scale, ok.max_scale);
    refused(dual_task_time_scaling(pd, ArmState(Dyn(in.qm.head(6))), ArmState(Dyn(in.qs)), in.cmd, 0.5, o),
            Status::invalid_input, "short master q");
    refused(dual_task_time_scaling(pd, ArmState(Dyn(in.qm)), ArmState(Dyn()), in.cmd, 0.5, o), Status::invalid_input,
            "empty slave q");
    const Chain<double, Eigen::Dynamic> longc = long_chain();
    const CooperativePair<double, Eigen::Dynamic, Eigen::Dynamic> lp(longc, longc,
                                                                     pose_xyz_rpy<double>(0.3, 0, 0, 0, 0, 0));
    const ArmState<double, Eigen::Dynamic> l0(Dyn::Constant(33, 0.2), Dyn::Zero(33));
    DualTaskMotion<double> lc = dual_task_motion(lp, l0, l0);
    lc.absolute.twist << 0.01, 0, 0, 0, 0, 0.02;
    const auto tl = dual_task_time_scaling(lp, ArmState(l0.q), ArmState(l0.q), lc, 1.0, DualTaskOptions<double>{});
    EXPECT_TRUE(usable(tl.status) || tl.status == Status::singular) << to_string(tl.status);
    EXPECT_TRUE(detail::all_finite(tl.master.qdot_nominal) && detail::all_finite(tl.slave.qddot_nominal));
    EXPECT_TRUE(tl.max_scale >= 0 && tl.max_scale <= 1);
  }
}

}  // namespace
}  // namespace test
}  // namespace coopkin
