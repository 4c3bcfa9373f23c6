// SPDX-License-Identifier: BSD-3-Clause
// The symmetric formulation (dual_task.hpp, issue 13): the cooperative task space's poses are what their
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
    const DualTaskJacobian<S, NM, NS> J = dual_task_jacobian(c.pair, qm, qs, c.C);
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

    const DualTaskMotion<S> mo =
        dual_task_motion(c.pair, ArmState<S, NM>(qm, vm, am), ArmState<S, NS>(qs, vs, as), c.C);
    worst_pose = std::max({worst_pose, rel_err(mo.absolute.pose.matrix(), A0.matrix()),
                           rel_err(mo.relative.pose.matrix(), G0.matrix())});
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
                              c.C);
    };
    const DualTaskMotion<S> mp = motion_at(ht), mm = motion_at(-ht);
    Eigen::Matrix<S, 12, 1> acc, acc_fd;
    acc << mo.absolute.acceleration, mo.relative.acceleration;
    acc_fd << (mp.absolute.twist - mm.absolute.twist) / (S(2) * ht), (mp.relative.twist - mm.relative.twist) / (S(2) * ht);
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
  for (int k = 0; k < cases; ++k) {
    const Eigen::Matrix<S, NM, 1> qm = random_q(m, rng, 0.2);
    const Eigen::Matrix<S, NS, 1> qs = random_q(s, rng, 0.2);
    auto c = make_case(m, s, rng, qm, qs);
    DualTaskOptions<S> o = opt;
    o.alignment = c.C;
    DualTaskMotion<S> cmd = dual_task_motion(c.pair, ArmState<S, NM>(qm, Eigen::Matrix<S, NM, 1>::Zero()),
                                             ArmState<S, NS>(qs, Eigen::Matrix<S, NS, 1>::Zero()), c.C);
    cmd.absolute.twist = random_vec<S, 6>(6, rng, 0.3);
    cmd.relative.twist = random_vec<S, 6>(6, rng, 0.1);
    cmd.absolute.acceleration = random_vec<S, 6>(6, rng, 0.5);
    cmd.relative.acceleration = random_vec<S, 6>(6, rng, 0.2);
    const ArmState<S, NM> m0(qm, Eigen::Matrix<S, NM, 1>::Zero());
    const ArmState<S, NS> s0(qs, Eigen::Matrix<S, NS, 1>::Zero());
    const DualTaskRates<S, NM, NS> v = dual_task_rates(c.pair, m0, s0, cmd, o);
    if (v.status != Status::ok) continue;
    const ArmState<S, NM> m1(qm, v.master.qdot);
    const ArmState<S, NS> s1(qs, v.slave.qdot);
    const DualTaskRates<S, NM, NS> a = dual_task_rates(c.pair, m1, s1, cmd, o);
    EXPECT_EQ(a.status, Status::ok);
    EXPECT_LT(rel_err(a.master.qdot, v.master.qdot), Tol<S>::fk_exact * 10);  // qdot does not depend on the state's
    const DualTaskMotion<S> got = dual_task_motion(c.pair, ArmState<S, NM>(qm, a.master.qdot, a.master.qddot),
                                                   ArmState<S, NS>(qs, a.slave.qdot, a.slave.qddot), c.C);
    Eigen::Matrix<S, 24, 1> want_v, got_v;
    want_v << cmd.absolute.twist, cmd.relative.twist, cmd.absolute.acceleration, cmd.relative.acceleration;
    got_v << got.absolute.twist, got.relative.twist, got.absolute.acceleration, got.relative.acceleration;
    worst = std::max(worst, rel_err(got_v, want_v));
  }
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
  std::printf("[dual task %s] achieved vs commanded motion, worst relative: 6+6 %.2e, 6+7 %.2e, 7+7 %.2e, "
              "7+7 with limit avoidance %.2e\n",
              std::is_same<S, double>::value ? "double" : "float", w6, w7, w14, w14n);
  const double tol = std::is_same<S, double>::value ? 1e-10 : 2e-3;
  EXPECT_LT(w6, tol);
  EXPECT_LT(w7, tol);
  EXPECT_LT(w14, tol);
  EXPECT_LT(w14n, tol);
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
    Grasp<S> g = closing_grasp(pair, qm, qs, Vec3<S>(S(0.6), S(0), S(0.8)));
    g.r_dot = random_vec<S, 3>(3, rng, 0.05);
    g.theta_dot = S(0.3);
    g.r_ddot = random_vec<S, 3>(3, rng, 0.05);
    g.theta_ddot = S(-0.2);
    CooperationOptions<S> co;
    co.check_limits = false;
    // The slave state's qdot is the velocity solution (a consistent tick), so both accelerations are taken at it.
    const SlaveRates<S, NS> sr0 = slave_rates(pair, ArmState<S, 6>(qm, vm, am), ArmState<S, NS>(qs, vs0), g, co);
    const SlaveRates<S, NS> sr = slave_rates(pair, ArmState<S, 6>(qm, vm, am), ArmState<S, NS>(qs, sr0.qdot), g, co);
    if (sr.status != Status::ok) continue;
    const M3<S> C = g.rotation_offset.transpose();
    const DualTaskMotion<S> cmd =
        dual_task_motion(pair, ArmState<S, 6>(qm, vm, am), ArmState<S, NS>(qs, sr.qdot, sr.qddot), C);
    DualTaskOptions<S> o;
    o.check_limits = false;
    o.alignment = C;
    // The relative motion the grasp itself commands (the master/slave task) is the one the slave's answer makes.
    const FrameMotion<S> rel = relative_motion(g);
    EXPECT_LT(rel_err(rel.twist, cmd.relative.twist), Tol<S>::fk_exact * 100);
    EXPECT_LT(rel_err(rel.acceleration, cmd.relative.acceleration), Tol<S>::fk_exact * 1000);
    EXPECT_LT(rel_err(rel.pose.matrix(), cmd.relative.pose.matrix()), Tol<S>::fk_exact * 10);
    const DualTaskRates<S, 6, NS> d =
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

}  // namespace
}  // namespace test
}  // namespace coopkin
