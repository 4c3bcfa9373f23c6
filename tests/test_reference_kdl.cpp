// SPDX-License-Identifier: BSD-3-Clause
// Differential test against an independent implementation: every robot of the corpus
// tests/data/robots/*.urdf, and pairs of them, through load_urdf (Eigen::Dynamic chains) and through the C++
// models of tests/robots.hpp (fixed-size chains, double and float), against Orocos KDL 1.5 chains that kdl_parser
// builds from the same URDF files: FK, Jacobian, Jdot qdot, and slave_target, constraint_residual, slave_velocity,
// slave_acceleration, slave_rates against the same quantities composed from KDL's solvers (docs/math.md), and the
// symmetric formulation's dual_task_jacobian and dual_task_motion (dual_task.hpp) likewise. The composition of
// the rates is itself checked against finite differences of the KDL-composed velocity (FK and Jacobians only).
// Every case is drawn in the joint limits; a fixed seed per robot / pair.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <gtest/gtest.h>

#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacdotsolver.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/jntarrayvel.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>

#include "coopkin/coopkin.hpp"
#include "coopkin/urdf.hpp"
#include "robots.hpp"

#ifndef COOPKIN_ROBOTS_DIR
#error "COOPKIN_ROBOTS_DIR must name tests/data/robots"
#endif

namespace coopkin {
namespace test {
namespace {

using Vec3d = Eigen::Vector3d;
using Vec6d = Eigen::Matrix<double, 6, 1>;
using Mat6Xd = Eigen::Matrix<double, 6, Eigen::Dynamic>;

constexpr int kCases = 200;  // random in-limit cases per robot and per pair

// ---- tolerances, in one place -------------------------------------------------------------------------------------
/// Against KDL in double. position: FK / slave_target translations [m], rotation-matrix entries, residual entries;
/// jacobian: entries; rate: relative (||a - b||_inf / max(||b||_inf, kRateFloor)) for Jdot qdot, slave velocity and
/// acceleration.
template <typename S>
struct RefTol;
template <>
struct RefTol<double> {
  static constexpr double position = 1e-12;
  static constexpr double jacobian = 1e-12;
  static constexpr double rate = 1e-9;
};
/// The float C++ models against KDL in double, KDL fed the float-rounded inputs, so only float arithmetic (and the
/// float rounding of the model's numbers) is measured. The values are about 4x the worst errors measured over the
/// corpus (docs/testing.md).
template <>
struct RefTol<float> {
  static constexpr double position = 4e-6;
  static constexpr double jacobian = 4e-6;
  static constexpr double rate = 1e-3;
};
constexpr double kModelEqual = 1e-13;      // C++ model vs URDF chain, to_fixed vs load_urdf: FK and Jacobian entries
constexpr double kRateFloor = 1e-6;        // denominator floor of the relative rate errors
constexpr double kSigmaMin = 0.03;         // rate cases need sigma_min(J_s) above this (the damping threshold is 0.02)
constexpr double kMaxResidualAngle = 3.0;  // [rad] residual cases beyond it skipped: log(R) is ill-posed near pi
constexpr double kFdTolerance = 1e-6;      // relative: composed acceleration vs finite differences of the velocity

// ---- the corpus -----------------------------------------------------------------------------------------------------
struct RobotInfo {
  const char* name;
  const char* base;
  const char* tip;
  int dof;
  const char* file = nullptr;  // tests/data/robots/<file>.urdf; nullptr: <name>.urdf
};
const RobotInfo kRobots[] = {
    {"ur5e", "base_link", "flange", 6},
    {"iiwa14", "link_0", "flange", 7},
    {"panda", "panda_link0", "panda_hand_tcp", 7},
    {"scara", "base", "tool", 4},
    {"hostile6", "base_plate", "tool", 6},
    {"hostile7", "base", "tool", 7},
    {"prismatic7", "base", "tool", 7},
    // The paper's arm (models/): a spherical wrist, so the solves take the block inverse at the wrist centre.
    {"powercube6", "base_link", "tool", 6},
    // Real xacro-generated vendor files (each names its source): a 7R arm under `world`, a two-arm robot (mimic
    // fingers in side branches), a 6R arm with a mimic-jointed gripper, a mobile manipulator's prismatic torso
    // and continuous rolls.
    {"iiwa14_generated", "world", "iiwa_link_ee", 7, "kuka_iiwa14_xacro_generated"},
    {"yumi_right", "world", "gripper_r_base", 7, "abb_yumi"},
    {"yumi_left", "yumi_body", "yumi_link_7_l", 7, "abb_yumi"},
    {"ur5_robotiq", "world", "ee_link", 6, "ur5_robotiq_2f85"},
    {"pr2_right", "base_footprint", "r_gripper_tool_frame", 8, "pr2"},
    // A cell in one description (two_arm_cell.urdf): both arms under `world`, on rotated mounts.
    {"cell_left", "left_base_link", "left_flange", 6, "two_arm_cell"},
    {"cell_right", "world", "right_flange", 7, "two_arm_cell"},
};

std::string robot_file(const std::string& name) {
  if (name == "powercube6") return std::string(COOPKIN_MODELS_DIR) + "/powercube6.urdf";
  for (const RobotInfo& r : kRobots)
    if (name == r.name && r.file != nullptr) return std::string(COOPKIN_ROBOTS_DIR) + "/" + r.file + ".urdf";
  return std::string(COOPKIN_ROBOTS_DIR) + "/" + name + ".urdf";
}

/// One corpus robot: the KDL chain kdl_parser builds from the file, KDL's solvers, and coopkin's load_urdf chain.
struct Robot {
  std::string name;
  KDL::Chain kdl;
  std::unique_ptr<KDL::ChainFkSolverPos_recursive> fk;
  std::unique_ptr<KDL::ChainJntToJacSolver> jac;
  std::unique_ptr<KDL::ChainJntToJacDotSolver> jdot;
  ChainXd urdf;
  int dof = 0;
};

Robot& robot(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Robot>> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return *it->second;
  const RobotInfo* info = nullptr;
  for (const RobotInfo& r : kRobots)
    if (name == r.name) info = &r;
  if (info == nullptr) throw std::runtime_error("no corpus robot " + name);
  auto r = std::make_unique<Robot>();
  r->name = name;
  KDL::Tree tree;
  if (!kdl_parser::treeFromFile(robot_file(name), tree)) throw std::runtime_error("kdl_parser failed on " + name);
  if (!tree.getChain(info->base, info->tip, r->kdl)) throw std::runtime_error("KDL getChain failed on " + name);
  r->fk = std::make_unique<KDL::ChainFkSolverPos_recursive>(r->kdl);
  r->jac = std::make_unique<KDL::ChainJntToJacSolver>(r->kdl);
  r->jdot = std::make_unique<KDL::ChainJntToJacDotSolver>(r->kdl);
  r->jdot->setRepresentation(KDL::ChainJntToJacDotSolver::HYBRID);  // base axes, tool-origin reference point
  r->urdf = load_urdf(robot_file(name), info->base, info->tip);
  r->dof = info->dof;
  Robot& out = *r;
  cache.emplace(name, std::move(r));
  return out;
}

// ---- KDL side -------------------------------------------------------------------------------------------------
Vec3d eig(const KDL::Vector& v) { return Vec3d(v.x(), v.y(), v.z()); }
Eigen::Matrix3d eig(const KDL::Rotation& R) {
  Eigen::Matrix3d M;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) M(i, j) = R(i, j);
  return M;
}
Vec6d eig(const KDL::Twist& t) {
  Vec6d v;
  v << eig(t.vel), eig(t.rot);
  return v;
}
KDL::Frame kdl_frame(const Pose<double>& T) {
  const auto& R = T.linear();
  return KDL::Frame(KDL::Rotation(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2)),
                    KDL::Vector(T(0, 3), T(1, 3), T(2, 3)));
}
KDL::JntArray kdl_joints(const Eigen::VectorXd& q) {
  KDL::JntArray a(static_cast<unsigned>(q.size()));
  a.data = q;
  return a;
}

/// Everything KDL says about one chain state.
struct KdlState {
  KDL::Frame T;       // tool frame in the chain base
  Eigen::Matrix3d R;  // its rotation
  Vec3d p;            // its origin
  Mat6Xd J;           // ChainJntToJacSolver: base axes, tool-origin reference point
  Vec6d jdqd;         // ChainJntToJacDotSolver (HYBRID) twist: Jdot qdot
  Mat6Xd Jdot;        // ChainJntToJacDotSolver (HYBRID) matrix
};

KdlState kdl_state(Robot& r, const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  KdlState s;
  const KDL::JntArray kq = kdl_joints(q);
  EXPECT_GE(r.fk->JntToCart(kq, s.T), 0) << r.name;
  KDL::Jacobian J(r.kdl.getNrOfJoints()), Jd(r.kdl.getNrOfJoints());
  EXPECT_GE(r.jac->JntToJac(kq, J), 0) << r.name;
  KDL::Twist t;
  const KDL::JntArrayVel qv(kq, kdl_joints(qd));
  EXPECT_GE(r.jdot->JntToJacDot(qv, t), 0) << r.name;
  EXPECT_GE(r.jdot->JntToJacDot(qv, Jd), 0) << r.name;
  s.R = eig(s.T.M);
  s.p = eig(s.T.p);
  s.J = J.data;
  s.jdqd = eig(t);
  s.Jdot = Jd.data;
  return s;
}

/// T2_T_T1 of the grasp, composed with KDL's rotations: R(theta) = Rz(theta + pi) Rx(pi) (eq 7), or, for a general
/// grasp, Rot(spin_axis, theta) * rotation_offset (KDL::Rotation::Rot).
KDL::Frame kdl_grasp(const Graspd& g) {
  const KDL::Vector r(g.r.x(), g.r.y(), g.r.z());
  if (g.is_eq7()) return KDL::Frame(KDL::Rotation::RotZ(g.theta + M_PI) * KDL::Rotation::RotX(M_PI), r);
  const Eigen::Matrix3d& O = g.rotation_offset;
  const KDL::Rotation off(O(0, 0), O(0, 1), O(0, 2), O(1, 0), O(1, 1), O(1, 2), O(2, 0), O(2, 1), O(2, 2));
  const KDL::Vector a(g.spin_axis.x(), g.spin_axis.y(), g.spin_axis.z());
  return KDL::Frame(KDL::Rotation::Rot(a, g.theta) * off, r);
}

/// Demanded slave tool twist (eq 11's right side) in O2 from the master's KDL state: [v2 + w2 x (R2 r) + R2 r_dot;
/// w2 + theta_dot R2 z].
Vec6d demanded_twist(const KdlState& m, const Eigen::VectorXd& qdm, const Graspd& g) {
  const Vec6d t2 = m.J * qdm;
  const Vec3d w = m.R * g.r, omega2 = t2.tail<3>();
  Vec6d b;
  b << t2.head<3>() + omega2.cross(w) + m.R * g.r_dot, omega2 + g.theta_dot * (m.R * g.spin_axis);
  return b;
}

/// Demanded slave tool classical acceleration (docs/math.md, eqs 12-13 correctly differentiated) in O2.
Vec6d demanded_acceleration(const KdlState& m, const Eigen::VectorXd& qdm, const Eigen::VectorXd& qddm,
                            const Graspd& g) {
  const Vec6d t2 = m.J * qdm;
  const Vec6d a = m.J * qddm + m.jdqd;
  const Vec3d omega2 = t2.tail<3>(), a2 = a.head<3>(), alpha2 = a.tail<3>();
  const Vec3d w = m.R * g.r, wd = m.R * g.r_dot, o = m.R * g.spin_axis;
  Vec6d acc;
  acc << a2 + alpha2.cross(w) + omega2.cross(omega2.cross(w)) + 2 * omega2.cross(wd) + m.R * g.r_ddot,
      alpha2 + g.theta_ddot * o + g.theta_dot * omega2.cross(o);
  return acc;
}

Vec6d to_o1(const Eigen::Matrix3d& Rb, const Vec6d& v) {
  Vec6d out;
  out << Rb.transpose() * v.head<3>(), Rb.transpose() * v.tail<3>();
  return out;
}

/// J^-1 b for a square J (full-pivot LU), the minimum-norm J^T (J J^T)^-1 b for a wide one.
Eigen::VectorXd min_norm_solve(const Mat6Xd& J, const Vec6d& b) {
  if (J.cols() == 6) return Eigen::Matrix<double, 6, 6>(J).fullPivLu().solve(b);
  const Eigen::Matrix<double, 6, 6> JJt = J * J.transpose();
  return J.transpose() * JJt.fullPivLu().solve(b);
}

/// The time derivative of the minimum-norm velocity qd = J^+ b along the motion (qd itself, bdot the demanded
/// acceleration, Jdot at qd): J^+ (bdot - Jdot qd) + (I - J^+ J) Jdot^T (J J^T)^-1 b. For a square J the second
/// term vanishes and this is J^-1 (bdot - Jdot qd), eq 13.
Eigen::VectorXd consistent_acceleration(const Mat6Xd& J, const Mat6Xd& Jdot, const Vec6d& b, const Vec6d& bdot) {
  const Eigen::VectorXd qd = min_norm_solve(J, b);
  const Eigen::VectorXd task = min_norm_solve(J, bdot - Jdot * qd);
  if (J.cols() == 6) return task;
  const Eigen::Matrix<double, 6, 6> JJt = J * J.transpose();
  const Eigen::VectorXd y = Jdot.transpose() * JJt.fullPivLu().solve(b);
  return task + y - min_norm_solve(J, J * y);
}

double sigma_min(const Mat6Xd& J) { return Eigen::JacobiSVD<Mat6Xd>(J).singularValues().minCoeff(); }

// ---- random in-limit draws ------------------------------------------------------------------------------------------
double uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

Eigen::VectorXd random_q(const ChainXd& c, std::mt19937_64& rng) {
  Eigen::VectorXd q(c.size());
  for (int i = 0; i < c.size(); ++i) {
    const auto& l = c.joint(i).limits();
    const bool bounded = std::isfinite(l.lower) && std::isfinite(l.upper);
    q(i) = bounded ? uniform(rng, l.lower, l.upper) : uniform(rng, -M_PI, M_PI);
  }
  return q;
}
Eigen::VectorXd random_qd(const ChainXd& c, std::mt19937_64& rng) {  // within 80 % of the speed limits
  Eigen::VectorXd qd(c.size());
  for (int i = 0; i < c.size(); ++i) {
    const double v = std::isfinite(c.joint(i).limits().velocity) ? 0.8 * c.joint(i).limits().velocity : 1.0;
    qd(i) = uniform(rng, -v, v);
  }
  return qd;
}
Eigen::VectorXd random_qdd(int n, std::mt19937_64& rng) {
  Eigen::VectorXd a(n);
  for (int i = 0; i < n; ++i) a(i) = uniform(rng, -2, 2);
  return a;
}
Vec3d random_vec(std::mt19937_64& rng, double s) {
  return Vec3d(uniform(rng, -s, s), uniform(rng, -s, s), uniform(rng, -s, s));
}
Graspd random_grasp(std::mt19937_64& rng) {
  Graspd g;
  g.r = random_vec(rng, 0.2);
  g.r_dot = random_vec(rng, 0.1);
  g.r_ddot = random_vec(rng, 0.1);
  g.theta = uniform(rng, -M_PI, M_PI);
  g.theta_dot = uniform(rng, -1, 1);
  g.theta_ddot = uniform(rng, -1, 1);
  // Three grasps in four are general: a random offset rotation and spin axis; the rest are eq 7's.
  if (uniform(rng, 0, 1) < 0.75) {
    Eigen::Quaterniond q(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1));
    g.rotation_offset = q.normalized().toRotationMatrix();
    g.spin_axis = random_vec(rng, 1.0).normalized();
  }
  return g;
}
Pose<double> random_base(std::mt19937_64& rng) {
  Eigen::Quaterniond q(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1));
  Pose<double> B = Pose<double>::Identity();
  B.linear() = q.normalized().toRotationMatrix();
  B.translation() = random_vec(rng, 1.0);
  return B;
}

/// Round to the scalar S and back, so the KDL reference sees exactly the inputs coopkin got.
template <typename S, typename D>
Eigen::VectorXd rounded(const Eigen::MatrixBase<D>& v) {
  return v.template cast<S>().template cast<double>();
}
template <typename S>
Graspd rounded(const Graspd& g) {
  return g.cast<S>().template cast<double>();
}

// ---- error bookkeeping ----------------------------------------------------------------------------------------------
struct Max {
  double v = 0;
  void operator()(double x) {
    if (std::isnan(v)) return;
    if (!(x <= v)) v = x;  // NaN sticks
  }
};
template <typename A, typename B>
double abs_err(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  return (a.template cast<double>() - b).cwiseAbs().maxCoeff();
}
template <typename A, typename B>
double rel_err(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  return (a.template cast<double>() - b).cwiseAbs().maxCoeff() / std::max(b.cwiseAbs().maxCoeff(), kRateFloor);
}

struct ChainErrors {
  Max position, rotation, jacobian, jdqd, jdot;
};

/// FK, Jacobian and Jdot qdot of `chain` (any scalar, any size) against KDL on robot `r`'s URDF.
template <typename S, int N>
ChainErrors compare_chain(const Chain<S, N>& chain, Robot& r, std::uint64_t seed) {
  ChainErrors e;
  std::mt19937_64 rng(seed);
  for (int k = 0; k < kCases; ++k) {
    const Eigen::VectorXd q = rounded<S>(random_q(r.urdf, rng)), qd = rounded<S>(random_qd(r.urdf, rng));
    const Eigen::Matrix<S, N, 1> qs = q.cast<S>(), qds = qd.cast<S>();
    const KdlState ref = kdl_state(r, q, qd);
    const Pose<S> T = forward_kinematics(chain, qs);
    e.position(abs_err(T.translation(), ref.p));
    e.rotation(abs_err(T.linear(), ref.R));
    e.jacobian(abs_err(jacobian(chain, qs), ref.J));
    e.jdqd(rel_err(jacobian_dot_times_qdot(chain, qs, qds), ref.jdqd));
    e.jdot(rel_err(jacobian_derivative(chain, qs, qds), ref.Jdot));  // the full dJ/dt matrix
  }
  return e;
}

template <typename S>
void expect_chain(const std::string& what, const ChainErrors& e) {
  std::printf("  %-28s fk pos %.1e  fk rot %.1e  J %.1e  Jdot*qdot %.1e  Jdot %.1e (rel)\n", what.c_str(), e.position.v,
              e.rotation.v, e.jacobian.v, e.jdqd.v, e.jdot.v);
  EXPECT_LE(e.position.v, RefTol<S>::position) << what;
  EXPECT_LE(e.rotation.v, RefTol<S>::position) << what;
  EXPECT_LE(e.jacobian.v, RefTol<S>::jacobian) << what;
  EXPECT_LE(e.jdqd.v, RefTol<S>::rate) << what;
  EXPECT_LE(e.jdot.v, RefTol<S>::rate) << what;
}

struct PairErrors {
  Max target_position, target_rotation, residual, velocity, acceleration, acceleration_task;
  int rate_cases = 0, skipped_conditioning = 0, skipped_residual_angle = 0, not_ok = 0;
  bool square_slave = false;
};

/// slave_target, constraint_residual, slave_velocity and slave_acceleration of the pair (master, slave, random
/// base) against their KDL compositions. The acceleration is solved at the velocity the KDL composition gives.
/// Square slaves: qddot itself; every slave: the task part J qddot + Jdot qdot = demanded acceleration.
template <typename S, int NM, int NS>
PairErrors compare_pair(const Chain<S, NM>& master, Robot& rm, const Chain<S, NS>& slave, Robot& rs,
                        std::uint64_t seed) {
  PairErrors e;
  std::mt19937_64 rng(seed);
  e.square_slave = rs.dof == 6;
  CooperationOptions<S> opt;
  opt.check_limits = false;  // the comparison is of the numbers; limit reports are not this test's subject
  for (int k = 0; k < kCases; ++k) {
    const Pose<S> Bs = random_base(rng).template cast<S>();
    const Pose<double> B = Bs.template cast<double>();  // what coopkin got (float: not quite orthonormal)
    const CooperativePair<S, NM, NS> pair(master, slave, Bs);
    const Eigen::VectorXd qm = rounded<S>(random_q(rm.urdf, rng)), qdm = rounded<S>(random_qd(rm.urdf, rng)),
                          qddm = rounded<S>(random_qdd(rm.dof, rng)), qs = rounded<S>(random_q(rs.urdf, rng));
    const Graspd g = rounded<S>(random_grasp(rng));
    const Eigen::Matrix<S, NM, 1> qm_s = qm.cast<S>(), qdm_s = qdm.cast<S>(), qddm_s = qddm.cast<S>();
    const Eigen::Matrix<S, NS, 1> qs_s = qs.cast<S>();
    const Grasp<S> g_s = g.cast<S>();

    const KdlState m = kdl_state(rm, qm, qdm);
    const KdlState s = kdl_state(rs, qs, Eigen::VectorXd::Zero(rs.dof));
    const KDL::Frame Bk = kdl_frame(B), G = kdl_grasp(g);

    // Eqs 5-6: O1_T_T1 = B^-1 T2 G.
    const KDL::Frame target = Bk.Inverse() * m.T * G;
    const Pose<S> t = slave_target(pair, ArmState(qm_s), g_s);
    e.target_position(abs_err(t.translation(), eig(target.p)));
    e.target_rotation(abs_err(t.linear(), eig(target.M)));

    // Residual [p_target - p1; log(R_target R1^T)] in O2: KDL::diff(actual, target).
    const KDL::Twist d = KDL::diff(Bk * s.T, m.T * G);
    if (d.rot.Norm() < kMaxResidualAngle)
      e.residual(abs_err(constraint_residual(pair, ArmState(qm_s), ArmState(qs_s), g_s), eig(d)));
    else
      ++e.skipped_residual_angle;

    // Eq 11 and eqs 12-13 need a well-conditioned slave Jacobian.
    if (sigma_min(s.J) < kSigmaMin) {
      ++e.skipped_conditioning;
      continue;
    }
    ++e.rate_cases;
    const Eigen::Matrix3d Rb = B.linear();
    const Vec6d b1 = to_o1(Rb, demanded_twist(m, qdm, g));
    const Eigen::VectorXd qds_ref = min_norm_solve(s.J, b1);
    const auto vel = slave_velocity(pair, ArmState(qm_s, qdm_s), ArmState(qs_s), g_s, opt);
    if (vel.status != Status::ok) ++e.not_ok;
    e.velocity(rel_err(vel.qdot, qds_ref));

    const Eigen::VectorXd qds = rounded<S>(qds_ref);
    const Eigen::Matrix<S, NS, 1> qds_s = qds.cast<S>();
    const KdlState s2 = kdl_state(rs, qs, qds);
    const Vec6d acc1 = to_o1(Rb, demanded_acceleration(m, qdm, qddm, g));
    const auto acc = slave_acceleration(pair, ArmState(qm_s, qdm_s, qddm_s), ArmState(qs_s, qds_s), g_s, opt);
    if (acc.status != Status::ok) ++e.not_ok;
    const Eigen::VectorXd qdd = acc.qddot.template cast<double>();
    // Relative to the larger of the two terms the solve balances (the demanded acceleration and Jdot qdot).
    e.acceleration_task(abs_err(s.J * qdd + s2.jdqd, acc1) /
                        std::max({acc1.cwiseAbs().maxCoeff(), s2.jdqd.cwiseAbs().maxCoeff(), kRateFloor}));
    if (rs.dof == 6) e.acceleration(rel_err(qdd, min_norm_solve(s.J, acc1 - s2.jdqd)));

    // The one-tick call (slave_rates) on the same states: both levels against the same references.
    const auto rates = slave_rates(pair, ArmState<S, NM>(qm_s, qdm_s, qddm_s), ArmState<S, NS>(qs_s, qds_s), g_s, opt);
    if (rates.status != Status::ok) ++e.not_ok;
    // The closure the rate solves report: the norms of KDL::diff's two parts.
    if (d.rot.Norm() < kMaxResidualAngle) {
      e.residual(std::abs(double(rates.diagnostics.closure_position) - d.vel.Norm()));
      e.residual(std::abs(double(rates.diagnostics.closure_rotation) - d.rot.Norm()));
    }
    e.velocity(rel_err(rates.qdot, qds_ref));
    const Eigen::VectorXd qdd_r = rates.qddot.template cast<double>();
    e.acceleration_task(abs_err(s.J * qdd_r + s2.jdqd, acc1) /
                        std::max({acc1.cwiseAbs().maxCoeff(), s2.jdqd.cwiseAbs().maxCoeff(), kRateFloor}));
    if (rs.dof == 6) e.acceleration(rel_err(qdd_r, min_norm_solve(s.J, acc1 - s2.jdqd)));
  }
  return e;
}

template <typename S>
void expect_pair(const std::string& what, const PairErrors& e) {
  char qdd[16] = "  n/a  ";  // qddot itself is compared for square slaves only
  if (e.square_slave) std::snprintf(qdd, sizeof qdd, "%.1e", e.acceleration.v);
  std::printf(
      "  %-26s target %.1e/%.1e  resid %.1e  qdot %.1e  qddot %s  task %.1e  (%d rate cases, %d "
      "ill-conditioned, %d near-pi residuals skipped)\n",
      what.c_str(), e.target_position.v, e.target_rotation.v, e.residual.v, e.velocity.v, qdd, e.acceleration_task.v,
      e.rate_cases, e.skipped_conditioning, e.skipped_residual_angle);
  EXPECT_LE(e.target_position.v, RefTol<S>::position) << what;
  EXPECT_LE(e.target_rotation.v, RefTol<S>::position) << what;
  EXPECT_LE(e.residual.v, RefTol<S>::position) << what;
  EXPECT_LE(e.velocity.v, RefTol<S>::rate) << what;
  EXPECT_LE(e.acceleration.v, RefTol<S>::rate) << what;
  EXPECT_LE(e.acceleration_task.v, RefTol<S>::rate) << what;
  EXPECT_EQ(e.not_ok, 0) << what << ": a well-conditioned case without status ok";
  EXPECT_GE(e.rate_cases, kCases / 8) << what << ": too few well-conditioned cases to mean anything";
}

// ---- the C++ models -----------------------------------------------------------------------------------------------
template <typename S, typename F>
void for_each_model(F&& f) {
  f("ur5e", robots::ur5e<S>());
  f("iiwa14", robots::iiwa14<S>());
  f("panda", robots::panda<S>());
  f("scara", robots::scara<S>());
  f("hostile6", robots::hostile6<S>());
  f("hostile7", robots::hostile7<S>());
  f("prismatic7", robots::prismatic7<S>());
  f("powercube6", models::powercube6<S>());
}

/// Fixed-size pairs: every >= 6-joint model is a slave at least once and every one but the PowerCube a master, in
/// sizes the shared instances hold. Every combination, the 4-joint SCARA master among them, runs through load_urdf
/// above, and the SCARA's fixed-size chain is compared alone (FixedSizeModelsMatchKdl*): a (4, 6) fixed-size pair is
/// instantiated here, not by the instances, and cost 38 of this file's 84 CPU s of gcc (-O1).
template <typename S, typename F>
void for_each_model_pair(F&& f) {
  f("ur5e", robots::ur5e<S>(), "iiwa14", robots::iiwa14<S>());
  f("iiwa14", robots::iiwa14<S>(), "panda", robots::panda<S>());
  f("panda", robots::panda<S>(), "hostile6", robots::hostile6<S>());
#ifdef COOPKIN_REFERENCE_SCARA_PAIR  // COOPKIN_TEST_REFERENCE_SCARA_PAIR=ON
  f("scara", robots::scara<S>(), "ur5e", robots::ur5e<S>());
#endif
  f("hostile6", robots::hostile6<S>(), "hostile7", robots::hostile7<S>());
  f("hostile7", robots::hostile7<S>(), "prismatic7", robots::prismatic7<S>());
  f("prismatic7", robots::prismatic7<S>(), "ur5e", robots::ur5e<S>());
  f("iiwa14", robots::iiwa14<S>(), "powercube6", models::powercube6<S>());
}

std::uint64_t seed_of(const std::string& a, const std::string& b = "") {
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a, so a robot's cases do not depend on the corpus order
  for (char c : a + "/" + b) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  return h;
}

// ---- tests ----------------------------------------------------------------------------------------------------------

TEST(ReferenceKdl, CorpusLoadsInBothParsers) {
  for (const RobotInfo& info : kRobots) {
    Robot& r = robot(info.name);
    EXPECT_EQ(r.urdf.size(), info.dof) << info.name;
    EXPECT_EQ(static_cast<int>(r.kdl.getNrOfJoints()), info.dof) << info.name;
    EXPECT_TRUE(r.urdf.valid()) << info.name;
    for (int i = 0; i < r.urdf.size(); ++i) {  // every corpus joint has a position (or continuous) and speed limit
      EXPECT_TRUE(std::isfinite(r.urdf.joint(i).limits().velocity)) << info.name << " joint " << i;
      EXPECT_LE(r.urdf.joint(i).limits().lower, r.urdf.joint(i).limits().upper) << info.name << " joint " << i;
    }
  }
}

TEST(ReferenceKdl, LoadUrdfChainsMatchKdl) {
  for (const RobotInfo& info : kRobots) {
    Robot& r = robot(info.name);
    expect_chain<double>(std::string(info.name) + " (load_urdf)", compare_chain(r.urdf, r, seed_of(info.name)));
  }
}

TEST(ReferenceKdl, FixedSizeModelsMatchKdlDouble) {
  for_each_model<double>([](const char* name, const auto& chain) {
    expect_chain<double>(std::string(name) + " (C++ model)", compare_chain(chain, robot(name), seed_of(name, "fixed")));
  });
}

TEST(ReferenceKdl, FixedSizeModelsMatchKdlFloat) {
  for_each_model<float>([](const char* name, const auto& chain) {
    expect_chain<float>(std::string(name) + " (C++ model, float)",
                        compare_chain(chain, robot(name), seed_of(name, "float")));
  });
}

/// The C++ model and the load_urdf chain describe the same robot; to_fixed<N> copies the load_urdf chain.
TEST(ReferenceKdl, ModelsToFixedAndUrdfAgree) {
  for_each_model<double>([](const char* name, const auto& model) {
    using C = std::decay_t<decltype(model)>;
    constexpr int N = C::joints_at_compile_time;
    Robot& r = robot(name);
    Chain<double, N> fixed;
    ASSERT_TRUE(to_fixed<N>(r.urdf, fixed)) << name;
    ASSERT_TRUE(model.valid()) << name;
    std::mt19937_64 rng(seed_of(name, "models"));
    Max model_fk, model_jac, fixed_fk, fixed_jac;
    for (int k = 0; k < kCases; ++k) {
      const Eigen::VectorXd q = random_q(r.urdf, rng);
      const Eigen::Matrix<double, N, 1> qn = q;
      const Eigen::Matrix4d T = forward_kinematics(r.urdf, q).matrix();
      const Mat6Xd J = jacobian(r.urdf, q);
      model_fk(abs_err(forward_kinematics(model, qn).matrix(), T));
      model_jac(abs_err(jacobian(model, qn), J));
      fixed_fk(abs_err(forward_kinematics(fixed, qn).matrix(), T));
      fixed_jac(abs_err(jacobian(fixed, qn), J));
    }
    std::printf("  %-12s C++ model vs load_urdf: FK %.1e J %.1e; to_fixed vs load_urdf: FK %.1e J %.1e\n", name,
                model_fk.v, model_jac.v, fixed_fk.v, fixed_jac.v);
    EXPECT_LE(model_fk.v, kModelEqual) << name;
    EXPECT_LE(model_jac.v, kModelEqual) << name;
    EXPECT_LE(fixed_fk.v, kModelEqual) << name;
    EXPECT_LE(fixed_jac.v, kModelEqual) << name;
    // and the same limits (to the last digit the URDF file holds: 17 significant digits round-trip, within 1 ulp)
    auto same = [](double a, double b) { return a == b || std::fabs(a - b) <= 2.3e-16 * std::fabs(b); };
    for (int i = 0; i < N; ++i) {
      EXPECT_TRUE(same(model.joint(i).limits().lower, r.urdf.joint(i).limits().lower)) << name << " joint " << i;
      EXPECT_TRUE(same(model.joint(i).limits().upper, r.urdf.joint(i).limits().upper)) << name << " joint " << i;
      EXPECT_NEAR(model.joint(i).limits().velocity, r.urdf.joint(i).limits().velocity, 1e-15) << name << " joint " << i;
      EXPECT_EQ(model.joint(i).type(), r.urdf.joint(i).type()) << name << " joint " << i;
    }
  });
}

/// Every (master, slave) combination of the corpus through load_urdf (Eigen::Dynamic on both sides).
TEST(ReferenceKdl, LoadUrdfPairsMatchKdl) {
  int total_rate = 0, total_skipped = 0, total_angle = 0;
  for (const RobotInfo& mi : kRobots)
    for (const RobotInfo& si : kRobots) {
      if (si.dof < 6) continue;
      Robot& rm = robot(mi.name);
      Robot& rs = robot(si.name);
      const PairErrors e = compare_pair(rm.urdf, rm, rs.urdf, rs, seed_of(mi.name, si.name));
      expect_pair<double>(std::string(mi.name) + "->" + si.name, e);
      total_rate += e.rate_cases;
      total_skipped += e.skipped_conditioning;
      total_angle += e.skipped_residual_angle;
    }
  std::printf("  all load_urdf pairs: %d rate cases, %d skipped as ill-conditioned, %d near-pi residuals skipped\n",
              total_rate, total_skipped, total_angle);
}

/// The 4-joint master in float: its fixed-size pairs are not in the default run (COOPKIN_TEST_REFERENCE_SCARA_PAIR),
/// so the SCARA master's load_urdf chain cast to float, against two slaves (the run-time-size float solves).
TEST(ReferenceKdl, LoadUrdfScaraPairsMatchKdlFloat) {
  Robot& rm = robot("scara");
  for (const char* slave : {"ur5e", "iiwa14"}) {
    Robot& rs = robot(slave);
    const PairErrors e = compare_pair(rm.urdf.cast<float>(), rm, rs.urdf.cast<float>(), rs, seed_of("scara", slave));
    expect_pair<float>(std::string("scara->") + slave + " (load_urdf, float)", e);
  }
}

TEST(ReferenceKdl, FixedSizePairsMatchKdlDouble) {
  for_each_model_pair<double>([](const char* mn, const auto& master, const char* sn, const auto& slave) {
    const PairErrors e = compare_pair(master, robot(mn), slave, robot(sn), seed_of(mn, std::string(sn) + "fixed"));
    expect_pair<double>(std::string(mn) + "->" + sn + " (C++)", e);
  });
}

TEST(ReferenceKdl, FixedSizePairsMatchKdlFloat) {
  for_each_model_pair<float>([](const char* mn, const auto& master, const char* sn, const auto& slave) {
    const PairErrors e = compare_pair(master, robot(mn), slave, robot(sn), seed_of(mn, std::string(sn) + "float"));
    expect_pair<float>(std::string(mn) + "->" + sn + " (C++, float)", e);
  });
}

/// The KDL-composed reference itself, formula-free: the demanded acceleration and consistent_acceleration must be
/// the time derivative of the KDL-composed minimum-norm velocity along a motion of the master (second order), the
/// grasp (second order) and the slave (at that velocity): Richardson-combined central differences, KDL FK and
/// Jacobians only. This is what the pair tests above and the redundant-slave test below compare coopkin with.
TEST(ReferenceKdl, ComposedAccelerationIsTheDerivativeOfComposedVelocity) {
  Max worst;
  std::string worst_case;
  int cases = 0;
  for (const RobotInfo& mi : kRobots)
    for (const RobotInfo& si : kRobots) {
      if (si.dof < 6) continue;
      Robot& rm = robot(mi.name);
      Robot& rs = robot(si.name);
      std::mt19937_64 rng(seed_of(mi.name, std::string(si.name) + "fd"));
      for (int k = 0; k < 20; ++k) {
        const Pose<double> B = random_base(rng);
        const Eigen::VectorXd qm = random_q(rm.urdf, rng), qdm = random_qd(rm.urdf, rng),
                              qddm = random_qdd(rm.dof, rng), qs = random_q(rs.urdf, rng);
        const Graspd g = random_grasp(rng);
        const Eigen::Matrix3d Rb = B.linear();
        const KdlState s = kdl_state(rs, qs, Eigen::VectorXd::Zero(rs.dof));
        if (sigma_min(s.J) < kSigmaMin) continue;
        const KdlState m = kdl_state(rm, qm, qdm);
        const Vec6d b1 = to_o1(Rb, demanded_twist(m, qdm, g));
        const Eigen::VectorXd qds = min_norm_solve(s.J, b1);
        const KdlState s2 = kdl_state(rs, qs, qds);
        const Eigen::VectorXd qdd =
            consistent_acceleration(s.J, s2.Jdot, b1, to_o1(Rb, demanded_acceleration(m, qdm, qddm, g)));
        auto velocity_at = [&](double t) {
          Graspd gt = g;
          gt.r = g.r + t * g.r_dot + 0.5 * t * t * g.r_ddot;
          gt.r_dot = g.r_dot + t * g.r_ddot;
          gt.theta = g.theta + t * g.theta_dot + 0.5 * t * t * g.theta_ddot;
          gt.theta_dot = g.theta_dot + t * g.theta_ddot;
          const Eigen::VectorXd qdm_t = qdm + t * qddm;
          const KdlState mt = kdl_state(rm, qm + t * qdm + 0.5 * t * t * qddm, qdm_t);
          const KdlState st = kdl_state(rs, qs + t * qds, Eigen::VectorXd::Zero(rs.dof));
          return Eigen::VectorXd(min_norm_solve(st.J, to_o1(Rb, demanded_twist(mt, qdm_t, gt))));
        };
        const double h = 2.5e-5;  // Richardson over h and h/2: truncation ~h^4, rounding ~1e-16/h
        const Eigen::VectorXd d1 = (velocity_at(h) - velocity_at(-h)) / (2 * h);
        const Eigen::VectorXd d2 = (velocity_at(h / 2) - velocity_at(-h / 2)) / h;
        const Eigen::VectorXd fd = (4 * d2 - d1) / 3;
        const double err = rel_err(qdd, fd);
        if (err > worst.v)
          worst_case = std::string(mi.name) + "->" + si.name + " sigma_min " + std::to_string(sigma_min(s.J)) +
                       " |qdd| " + std::to_string(qdd.norm());
        worst(err);
        ++cases;
      }
    }
  std::printf(
      "  composed acceleration vs finite differences of the composed velocity: %d cases, worst %.1e (rel, "
      "%s)\n",
      cases, worst.v, worst_case.c_str());
  EXPECT_GT(cases, 200);
  EXPECT_LE(worst.v, kFdTolerance);
}

/// The demanded slave tool motion itself, formula-free: demanded_twist and demanded_acceleration (the references the
/// pair tests compare coopkin with) must be the first and second time derivatives of the KDL-composed target pose
/// T2(t) G(t) (eqs 5-6), for general grasps (random offset rotation and spin axis) and eq 7's: central differences
/// of KDL FK and KDL::diff only. This is what pins the general grasp's angular velocity theta_dot R2 a.
TEST(ReferenceKdl, DemandedMotionIsTheDerivativeOfTheComposedTarget) {
  Max worst_v, worst_a;
  int cases = 0, general = 0;
  for (const RobotInfo& mi : kRobots) {
    Robot& rm = robot(mi.name);
    std::mt19937_64 rng(seed_of(mi.name, "target-fd"));
    for (int k = 0; k < 40; ++k) {
      const Eigen::VectorXd qm = random_q(rm.urdf, rng), qdm = random_qd(rm.urdf, rng), qddm = random_qdd(rm.dof, rng);
      const Graspd g = random_grasp(rng);
      general += g.is_eq7() ? 0 : 1;
      auto target_at = [&](double t) {
        Graspd gt = g;
        gt.r = g.r + t * g.r_dot + 0.5 * t * t * g.r_ddot;
        gt.theta = g.theta + t * g.theta_dot + 0.5 * t * t * g.theta_ddot;
        return kdl_state(rm, qm + t * qdm + 0.5 * t * t * qddm, qdm + t * qddm).T * kdl_grasp(gt);
      };
      const double h = 1e-4;
      const KDL::Frame T0 = target_at(0);
      // Twist: [dp/dt; omega], omega from KDL::diff (the rotation vector from T(-h) to T(h), O2 axes).
      const Vec6d v = eig(KDL::diff(target_at(-h), target_at(h))) / (2 * h);
      // Classical acceleration: second difference of the position, first difference of omega.
      const Vec3d p_m = eig(target_at(-h).p), p_0 = eig(T0.p), p_p = eig(target_at(h).p);
      const double h2 = 5e-4;
      const Vec3d w_p = eig(KDL::diff(target_at(h2 - h), target_at(h2 + h)).rot) / (2 * h);
      const Vec3d w_m = eig(KDL::diff(target_at(-h2 - h), target_at(-h2 + h)).rot) / (2 * h);
      Vec6d a;
      a << (p_p - 2 * p_0 + p_m) / (h * h), (w_p - w_m) / (2 * h2);
      const KdlState m = kdl_state(rm, qm, qdm);
      const Vec6d bv = demanded_twist(m, qdm, g), ba = demanded_acceleration(m, qdm, qddm, g);
      worst_v(abs_err(bv, v) / std::max(1.0, bv.cwiseAbs().maxCoeff()));
      worst_a(abs_err(ba, a) / std::max(1.0, ba.cwiseAbs().maxCoeff()));
      ++cases;
    }
  }
  std::printf(
      "  demanded twist / acceleration vs differences of the KDL target: %d cases (%d general grasps), "
      "worst %.1e / %.1e\n",
      cases, general, worst_v.v, worst_a.v);
  EXPECT_GT(general, cases / 2);
  EXPECT_LE(worst_v.v, 1e-6);
  EXPECT_LE(worst_a.v, 1e-4);
}

/// Redundant (7-DOF) slaves: slave_acceleration at the velocity slave_velocity returned must be the time derivative
/// of that minimum-norm velocity, null-space part included: consistent_acceleration above,
/// validated by ComposedAccelerationIsTheDerivativeOfComposedVelocity. The pair tests check only the task part.
TEST(ReferenceKdl, RedundantSlaveAccelerationIsDerivativeOfMinimumNormVelocity) {
  // Regression: slave_acceleration returned J^+ (bdot - Jdot qdot) only, missing
  // (I - J^+ J) Jdot^T (J J^T)^-1 b (median 0.13, worst 1.2 relative over these cases before the fix).
  Max worst;
  std::vector<double> errors;
  int cases = 0;
  for (const RobotInfo& mi : kRobots)
    for (const RobotInfo& si : kRobots) {
      if (si.dof != 7) continue;
      Robot& rm = robot(mi.name);
      Robot& rs = robot(si.name);
      std::mt19937_64 rng(seed_of(mi.name, std::string(si.name) + "nullspace"));
      for (int k = 0; k < kCases; ++k) {
        const Pose<double> B = random_base(rng);
        const CooperativePair<double, Eigen::Dynamic, Eigen::Dynamic> pair(rm.urdf, rs.urdf, B);
        const Eigen::VectorXd qm = random_q(rm.urdf, rng), qdm = random_qd(rm.urdf, rng),
                              qddm = random_qdd(rm.dof, rng), qs = random_q(rs.urdf, rng);
        const Graspd g = random_grasp(rng);
        const KdlState s = kdl_state(rs, qs, Eigen::VectorXd::Zero(rs.dof));
        if (sigma_min(s.J) < kSigmaMin) continue;
        CooperationOptions<double> opt;
        opt.check_limits = false;
        const auto vel = slave_velocity(pair, ArmState(qm, qdm), ArmState(qs), g, opt);
        const auto acc = slave_acceleration(pair, ArmState(qm, qdm, qddm), ArmState(qs, vel.qdot), g, opt);
        ASSERT_EQ(vel.status, Status::ok);
        ASSERT_EQ(acc.status, Status::ok);
        const KdlState m = kdl_state(rm, qm, qdm);
        const KdlState s2 = kdl_state(rs, qs, vel.qdot);
        const Eigen::Matrix3d Rb = B.linear();
        const Eigen::VectorXd ref = consistent_acceleration(s.J, s2.Jdot, to_o1(Rb, demanded_twist(m, qdm, g)),
                                                            to_o1(Rb, demanded_acceleration(m, qdm, qddm, g)));
        worst(rel_err(acc.qddot, ref));
        errors.push_back(rel_err(acc.qddot, ref));
        ++cases;
      }
    }
  std::sort(errors.begin(), errors.end());
  std::printf(
      "  redundant slave acceleration vs d/dt of the minimum-norm velocity: %d cases, median %.1e, worst %.1e "
      "(rel)\n",
      cases, errors.empty() ? 0.0 : errors[errors.size() / 2], worst.v);
  EXPECT_LE(worst.v, RefTol<double>::rate);
}

/// Regression (position limits at velocity level): integrated 1 s motions of iiwa/Panda slaves
/// left their position limits in 59-64 % of runs with `ok` throughout. Now every run whose integrated slave leaves a
/// position range has that joint flagged (Limit::position, look-ahead limit_horizon = 0.1 s) at a tick before it
/// leaves, and a flagged result is never ok().
TEST(ReferenceKdl, IntegratedRedundantSlavesAreFlaggedBeforeTheyLeaveTheirLimits) {
  for (const char* slave_name : {"iiwa14", "panda"}) {
    Robot& rm = robot("ur5e");
    Robot& rs = robot(slave_name);
    std::mt19937_64 rng(seed_of("ur5e", std::string(slave_name) + "limits"));
    int runs = 0, left = 0, flagged_in_time = 0;
    for (int run = 0; run < 40; ++run) {
      const Eigen::VectorXd qm0 = random_q(rm.urdf, rng), qs0 = random_q(rs.urdf, rng);
      const Eigen::VectorXd qdm = random_qd(rm.urdf, rng) * 0.5;
      const Graspd g = random_grasp(rng);
      Pose<double> T21 = Pose<double>::Identity();
      T21.linear() = relative_rotation(g.theta);
      T21.translation() = g.r;
      const Pose<double> B = forward_kinematics(rm.urdf, qm0) * T21 * forward_kinematics(rs.urdf, qs0).inverse();
      const CooperativePair<double, Eigen::Dynamic, Eigen::Dynamic> pair(rm.urdf, rs.urdf, B);
      Graspd gs = g;
      gs.r_dot.setZero();
      gs.r_ddot.setZero();
      gs.theta_dot = gs.theta_ddot = 0;
      CooperationOptions<double> opt;
      opt.pose_gain = 5;
      Eigen::VectorXd qs = qs0;
      std::vector<int> first_flag(static_cast<std::size_t>(rs.dof), -1);
      bool this_left = false, in_time = true;
      const double dt = 1e-3;
      for (int k = 0; k < 1000; ++k) {
        const Eigen::VectorXd qm = qm0 + qdm * (k * dt);
        const auto v = slave_velocity(pair, ArmState(qm, qdm), ArmState(qs), gs, opt);
        if (!usable(v.status)) break;  // a singular slave: the run ends here, honestly
        if (v.limits.any()) {
          EXPECT_FALSE(v.ok());
        }
        for (int i = 0; i < rs.dof; ++i)
          if (v.limits.has(i, Limit::position) && first_flag[std::size_t(i)] < 0) first_flag[std::size_t(i)] = k;
        qs += dt * v.qdot;
        for (int i = 0; i < rs.dof; ++i) {
          const auto& l = rs.urdf.joint(i).limits();
          if ((qs(i) < l.lower || qs(i) > l.upper) && !this_left) {
            this_left = true;
            in_time = first_flag[std::size_t(i)] >= 0 && first_flag[std::size_t(i)] <= k;
          }
        }
        if (this_left) break;
      }
      ++runs;
      if (this_left) {
        ++left;
        if (in_time) ++flagged_in_time;
        EXPECT_TRUE(in_time) << slave_name << " run " << run << ": left a position range without a flag first";
      }
    }
    std::printf("  %s slave: %d runs, %d left a position range within 1 s, %d of them flagged beforehand\n", slave_name,
                runs, left, flagged_in_time);
    EXPECT_GT(left, 0) << "the scenario must exercise the limits";
  }
}

// Regression: a base beside the arm (the UR description's `base`, fixed under `base_link` and turned by pi about z)
// and a tool offset. KDL's Tree::getChain walks up from `base` and down to the tip the same way; FK and the
// Jacobian agree at random configurations.
/// A cell in one description: the slave base the model reads from the file is KDL's frame of the chain between the
/// two bases (kdl_parser's tree, getChain across the root), and the cell's chains are KDL's chains.
TEST(ReferenceKdl, CellModelSlaveBaseAndChainsMatchKdl) {
  struct Cell {
    const char* file;
    ArmLinks master, slave;
  };
  const Cell cells[] = {
      {"two_arm_cell", {"left_base_link", "left_flange"}, {"right_link_0", "right_flange"}},
      {"two_arm_cell", {"world", "right_flange"}, {"table", "left_flange"}},
      {"abb_yumi", {"world", "gripper_r_base"}, {"yumi_body", "yumi_link_7_l"}},
      {"pr2", {"torso_lift_link", "r_gripper_tool_frame"}, {"torso_lift_link", "l_gripper_tool_frame"}},
  };
  for (const Cell& c : cells) {
    const std::string path = std::string(COOPKIN_ROBOTS_DIR) + "/" + c.file + ".urdf";
    const UrdfModel model = load_urdf_model(path);
    const auto pair = model.pair(c.master, c.slave);
    ASSERT_TRUE(pair.valid()) << c.file;
    KDL::Tree tree;
    ASSERT_TRUE(kdl_parser::treeFromFile(path, tree)) << c.file;
    KDL::Chain between;
    ASSERT_TRUE(tree.getChain(c.master.base, c.slave.base, between)) << c.file;
    ASSERT_EQ(between.getNrOfJoints(), 0u) << c.file;
    KDL::Frame B;
    KDL::ChainFkSolverPos_recursive fk(between);
    KDL::JntArray none(0);
    ASSERT_GE(fk.JntToCart(none, B), 0);
    const double err =
        std::max(abs_err(pair.slave_base_rotation(), eig(B.M)), abs_err(pair.slave_base_translation(), eig(B.p)));
    std::printf("  %-14s %s -> %s: slave base vs KDL %.1e\n", c.file, c.master.base.c_str(), c.slave.base.c_str(), err);
    EXPECT_LE(err, 1e-15) << c.file;
    // Both chains against KDL's, at random joint values.
    const ArmLinks* arms[2] = {&c.master, &c.slave};
    const ChainXd* chains[2] = {&pair.master(), &pair.slave()};
    std::mt19937_64 rng(seed_of(c.file, c.slave.tip));
    for (int a = 0; a < 2; ++a) {
      KDL::Chain kc;
      ASSERT_TRUE(tree.getChain(arms[a]->base, arms[a]->tip, kc));
      ASSERT_EQ(static_cast<int>(kc.getNrOfJoints()), chains[a]->size());
      KDL::ChainFkSolverPos_recursive kfk(kc);
      KDL::ChainJntToJacSolver kjac(kc);
      double fk_err = 0, jac_err = 0;
      for (int k = 0; k < 50; ++k) {
        const Eigen::VectorXd q = random_q(*chains[a], rng);
        KDL::Frame T;
        KDL::Jacobian J(kc.getNrOfJoints());
        ASSERT_GE(kfk.JntToCart(kdl_joints(q), T), 0);
        ASSERT_GE(kjac.JntToJac(kdl_joints(q), J), 0);
        const Pose<double> X = forward_kinematics(*chains[a], q);
        fk_err = std::max({fk_err, abs_err(X.linear(), eig(T.M)), abs_err(X.translation(), eig(T.p))});
        jac_err = std::max(jac_err, abs_err(jacobian(*chains[a], q), J.data));
      }
      EXPECT_LE(fk_err, RefTol<double>::position) << c.file << " arm " << a;
      EXPECT_LE(jac_err, RefTol<double>::jacobian) << c.file << " arm " << a;
    }
  }
}

TEST(ReferenceKdl, BaseBesideTheArmAndAToolOffsetMatchKdl) {
  const std::string xml = R"(<robot name="ur_like">
  <link name="world"/><link name="base_link"/><link name="base"/><link name="shoulder"/><link name="upper_arm"/>
  <link name="forearm"/><link name="wrist_1"/><link name="wrist_2"/><link name="wrist_3"/><link name="flange"/>
  <link name="tool0"/>
  <joint name="world_joint" type="fixed"><parent link="world"/><child link="base_link"/>
    <origin xyz="0.1 -0.2 0.3" rpy="0.01 0.02 0.3"/></joint>
  <joint name="base_link-base_fixed_joint" type="fixed"><parent link="base_link"/><child link="base"/>
    <origin xyz="0 0 0" rpy="0 0 3.141592653589793"/></joint>
  <joint name="shoulder_pan" type="revolute"><parent link="base_link"/><child link="shoulder"/>
    <origin xyz="0 0 0.1625"/><axis xyz="0 0 1"/><limit lower="-6.28" upper="6.28" effort="1" velocity="3.14"/></joint>
  <joint name="shoulder_lift" type="revolute"><parent link="shoulder"/><child link="upper_arm"/>
    <origin rpy="1.570796327 0 0"/><axis xyz="0 0 1"/><limit lower="-6.28" upper="6.28" effort="1" velocity="3.14"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper_arm"/><child link="forearm"/>
    <origin xyz="-0.425 0 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="3.14"/></joint>
  <joint name="wrist_1_joint" type="revolute"><parent link="forearm"/><child link="wrist_1"/>
    <origin xyz="-0.3922 0 0.1333"/><axis xyz="0 0 1"/><limit lower="-6.28" upper="6.28" effort="1" velocity="3.14"/></joint>
  <joint name="wrist_2_joint" type="revolute"><parent link="wrist_1"/><child link="wrist_2"/>
    <origin xyz="0 -0.0997 0" rpy="1.570796327 0 0"/><axis xyz="0 0 1"/><limit lower="-6.28" upper="6.28" effort="1" velocity="3.14"/></joint>
  <joint name="wrist_3_joint" type="revolute"><parent link="wrist_2"/><child link="wrist_3"/>
    <origin xyz="0 0.0996 0" rpy="1.570796327 3.141592653589793 3.141592653589793"/><axis xyz="0 0 1"/><limit lower="-6.28" upper="6.28" effort="1" velocity="3.14"/></joint>
  <joint name="flange_joint" type="fixed"><parent link="wrist_3"/><child link="flange"/>
    <origin rpy="0 -1.570796327 -1.570796327"/></joint>
  <joint name="tool0_joint" type="fixed"><parent link="flange"/><child link="tool0"/>
    <origin rpy="1.570796327 0 1.570796327"/></joint>
</robot>)";
  KDL::Tree tree;
  ASSERT_TRUE(kdl_parser::treeFromString(xml, tree));
  Pose<double> offset = Pose<double>::Identity();
  offset.linear() = Eigen::AngleAxisd(0.4, Vec3d(1, 2, 3).normalized()).toRotationMatrix();
  offset.translation() = Vec3d(0.01, -0.02, 0.15);
  struct Case {
    const char* base;
    const char* tip;
    bool with_offset;
  };
  for (const Case c : {Case{"base", "tool0", false}, Case{"base", "flange", true}, Case{"world", "tool0", true},
                       Case{"base_link", "tool0", false}}) {
    const ChainXd ours =
        c.with_offset ? load_urdf_string(xml, c.base, c.tip, "ur_like", offset) : load_urdf_string(xml, c.base, c.tip);
    KDL::Chain kc;
    ASSERT_TRUE(tree.getChain(c.base, c.tip, kc)) << c.base;
    if (c.with_offset) kc.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::None), kdl_frame(offset)));
    ASSERT_EQ(int(kc.getNrOfJoints()), ours.size()) << c.base;
    KDL::ChainFkSolverPos_recursive fk(kc);
    KDL::ChainJntToJacSolver jac(kc);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-3.0, 3.0);
    double fk_err = 0, j_err = 0;
    for (int k = 0; k < 50; ++k) {
      Eigen::VectorXd q(ours.size());
      for (int i = 0; i < q.size(); ++i) q(i) = u(rng);
      KDL::Frame T;
      KDL::Jacobian J(kc.getNrOfJoints());
      ASSERT_GE(fk.JntToCart(kdl_joints(q), T), 0);
      ASSERT_GE(jac.JntToJac(kdl_joints(q), J), 0);
      const Pose<double> P = forward_kinematics(ours, q);
      fk_err = std::max({fk_err, (P.translation() - eig(T.p)).norm(), (P.linear() - eig(T.M)).norm()});
      j_err = std::max(j_err, (jacobian(ours, q) - J.data).norm());
    }
    EXPECT_LT(fk_err, 1e-12) << c.base << " -> " << c.tip;
    EXPECT_LT(j_err, 1e-12) << c.base << " -> " << c.tip;
    std::printf("%s -> %s%s: max |FK - KDL| %.1e, max |J - KDL| %.1e over 50 configurations\n", c.base, c.tip,
                c.with_offset ? " + tool offset" : "", fk_err, j_err);
  }
  // The base beside the arm is base_link turned by pi about z: its FK is that rotation times base_link's.
  const ChainXd from_link = load_urdf_string(xml, "base_link", "tool0"),
                from_base = load_urdf_string(xml, "base", "tool0");
  Eigen::VectorXd q(6);
  q << 0.3, -1.1, 0.7, 0.2, -0.5, 1.4;
  const Pose<double> d = forward_kinematics(from_base, q) * forward_kinematics(from_link, q).inverse();
  EXPECT_LT((d.linear() - Eigen::AngleAxisd(M_PI, Vec3d::UnitZ()).toRotationMatrix()).norm(), 1e-12);
  EXPECT_LT(d.translation().norm(), 1e-12);
}

// ---- the symmetric formulation (dual_task.hpp) against KDL --------------------------------------------------------
// The cooperative task space (absolute frame A, relative pose T2_T_T1, their twists and accelerations) composed from
// KDL's FK, Jacobian and Jdot solvers only, with the definitions of dual_task.hpp's file comment; the composition is
// checked formula-free against central differences of its own poses (DualTaskCompositionIsTheDerivativeOfItsPoses).

/// Tolerances of the dual-task comparisons. pose: absolute error of A's and T2_T_T1's entries [m, rotation entries];
/// rate: relative error (rel_err) of each 6-row block of the twists (J qdot and dual_task_motion) and accelerations.
/// Measured worst over the corpus: double pose 6.7e-15, rate 1.6e-14; float pose 1.3e-6, rate 2.0e-6.
template <typename S>
struct DualTol;
template <>
struct DualTol<double> {
  static constexpr double pose = 1e-13;
  static constexpr double rate = 1e-12;
};
template <>
struct DualTol<float> {
  static constexpr double pose = 4e-6;
  static constexpr double rate = 1e-4;
};
/// The KDL composition vs central differences of itself (Richardson-combined; measured worst 1.6e-11).
constexpr double kDualFdTolerance = 1e-9;

KDL::Rotation kdl_rotation(const Eigen::Matrix3d& R) {
  return KDL::Rotation(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2));
}
Vec6d rotated(const Eigen::Matrix3d& R, const Vec6d& v) {
  Vec6d out;
  out << R * v.head<3>(), R * v.tail<3>();
  return out;
}

/// The cooperative task space of one state of both arms, from KDL alone (O2 the master base; B = O2_T_O1; C the
/// alignment T1_R_T1').
struct KdlDual {
  KDL::Frame A;      // absolute frame in O2: p_a = (p1 + p2) / 2, R_a = R2 (R2^T R1 C)^(1/2)
  KDL::Frame G;      // relative pose T2_T_T1
  Vec6d abs_twist;   // [p_a dot; omega_a], O2
  Vec6d rel_twist;   // [r_dot; omega_rel], T2
  Vec6d abs_acc;     // d/dt abs_twist
  Vec6d rel_acc;     // d/dt rel_twist
  double angle = 0;  // aligned relative angle [rad]
};

/// Unit quaternion (x, y, z, w) of a KDL rotation with w >= 0 (KDL::Rotation::GetQuaternion).
Eigen::Vector4d kdl_quaternion(const KDL::Rotation& R) {
  double x, y, z, w;
  R.GetQuaternion(x, y, z, w);
  Eigen::Vector4d q(x, y, z, w);
  q.normalize();
  return q(3) < 0 ? Eigen::Vector4d(-q) : q;
}

KdlDual kdl_dual(Robot& rm, Robot& rs, const KDL::Frame& B, const KDL::Rotation& C, const Eigen::VectorXd& qm,
                 const Eigen::VectorXd& qdm, const Eigen::VectorXd& qddm, const Eigen::VectorXd& qs,
                 const Eigen::VectorXd& qds, const Eigen::VectorXd& qdds) {
  const KdlState m = kdl_state(rm, qm, qdm), s = kdl_state(rs, qs, qds);
  const KDL::Frame& T2 = m.T;
  const KDL::Frame T1 = B * s.T;
  KdlDual out;
  // Absolute pose: the half-angle quaternion (1 + w, v) / |.| of the aligned relative rotation R2^T R1 C (in T2).
  const Eigen::Vector4d qr = kdl_quaternion(T2.M.Inverse() * T1.M * C);
  out.angle = 2 * std::atan2(qr.head<3>().norm(), qr(3));
  const Eigen::Vector4d h = Eigen::Vector4d(qr(0), qr(1), qr(2), 1 + qr(3)).normalized();
  out.A = KDL::Frame(T2.M * KDL::Rotation::Quaternion(h(0), h(1), h(2), h(3)), (T1.p + T2.p) * 0.5);
  out.G = T2.Inverse() * T1;
  // sigma: the modified Rodrigues parameters tan(phi / 4) k of Q = R1 C R2^T (O2 axes), from Q's own quaternion.
  const KDL::Rotation Qk = T1.M * C * T2.M.Inverse();
  const Eigen::Vector4d qq = kdl_quaternion(Qk);
  const Vec3d sigma = qq.head<3>() / (1 + qq(3));
  // Tool twists and classical accelerations in O2 (KDL: base axes, tool-origin reference point).
  const Eigen::Matrix3d Rb = eig(B.M), R2 = eig(T2.M), Q = eig(Qk);
  const Vec6d t2 = m.J * qdm, a2 = m.J * qddm + m.jdqd;
  const Vec6d t1 = rotated(Rb, s.J * qds), a1 = rotated(Rb, s.J * qdds + s.jdqd);
  const Vec3d v1 = t1.head<3>(), w1 = t1.tail<3>(), v2 = t2.head<3>(), w2 = t2.tail<3>();
  const Vec3d ac1 = a1.head<3>(), al1 = a1.tail<3>(), ac2 = a2.head<3>(), al2 = a2.tail<3>();
  const Vec3d p12 = eig(T1.p) - eig(T2.p), wr = w1 - w2, vr = v1 - v2 - w2.cross(p12);
  out.abs_twist << (v1 + v2) / 2, (w1 + w2) / 2 + wr.cross(sigma) / 2;
  out.rel_twist << R2.transpose() * vr, R2.transpose() * wr;
  // sigma_dot from w_Q = w1 - Q w2, the angular velocity of Q (O2).
  const Vec3d wq = w1 - Q * w2;
  const double s2 = sigma.squaredNorm();
  const Vec3d sigma_dot = ((1 - s2) * wq - 2 * sigma.cross(wq) + 2 * sigma * sigma.dot(wq)) / 4;
  out.abs_acc << (ac1 + ac2) / 2, (al1 + al2) / 2 + (al1 - al2).cross(sigma) / 2 + wr.cross(sigma_dot) / 2;
  const Vec3d vr_dot = ac1 - ac2 - al2.cross(p12) - w2.cross(v1 - v2), ar = al1 - al2;
  out.rel_acc << R2.transpose() * (vr_dot - w2.cross(vr)), R2.transpose() * (ar - w2.cross(wr));
  return out;
}

/// One random case of a pair: slave base B, states of both arms, and an alignment C that turns the aligned relative
/// rotation R2^T R1 C into a random rotation of at most 2 rad (C = (R2^T R1)^T Rot(axis, angle)); every number
/// rounded to S, so the KDL reference sees what coopkin gets.
struct DualCase {
  Pose<double> B;
  Eigen::Matrix3d C;
  Eigen::VectorXd qm, qdm, qddm, qs, qds, qdds;
};
template <typename S>
DualCase random_dual_case(Robot& rm, Robot& rs, std::mt19937_64& rng) {
  DualCase c;
  c.B = random_base(rng).template cast<S>().template cast<double>();
  c.qm = rounded<S>(random_q(rm.urdf, rng));
  c.qdm = rounded<S>(random_qd(rm.urdf, rng));
  c.qddm = rounded<S>(random_qdd(rm.dof, rng));
  c.qs = rounded<S>(random_q(rs.urdf, rng));
  c.qds = rounded<S>(random_qd(rs.urdf, rng));
  c.qdds = rounded<S>(random_qdd(rs.dof, rng));
  KDL::Frame T2, T1;
  EXPECT_GE(rm.fk->JntToCart(kdl_joints(c.qm), T2), 0) << rm.name;
  EXPECT_GE(rs.fk->JntToCart(kdl_joints(c.qs), T1), 0) << rs.name;
  T1 = kdl_frame(c.B) * T1;
  const KDL::Vector axis = [&] {
    KDL::Vector a(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1));
    a.Normalize();
    return a;
  }();
  const KDL::Rotation turn = KDL::Rotation::Rot2(axis, uniform(rng, 0, 2));
  const Eigen::Matrix3d C = eig((T2.M.Inverse() * T1.M).Inverse() * turn);
  c.C = C.cast<S>().template cast<double>();
  return c;
}

struct DualErrors {
  Max abs_position, abs_rotation, rel_position, rel_rotation;  // poses (absolute errors)
  Max jac_abs, jac_rel;                                        // dual_task_jacobian * [qdot_m; qdot_s]
  Max twist_abs, twist_rel, acc_abs, acc_rel;                  // dual_task_motion
  double max_angle = 0;
  int cases = 0;
};

/// dual_task_jacobian and dual_task_motion of the pair (random slave base and alignment) against kdl_dual.
template <typename S, int NM, int NS>
DualErrors compare_dual(const Chain<S, NM>& master, Robot& rm, const Chain<S, NS>& slave, Robot& rs,
                        std::uint64_t seed) {
  DualErrors e;
  std::mt19937_64 rng(seed);
  for (int k = 0; k < kCases; ++k) {
    const DualCase c = random_dual_case<S>(rm, rs, rng);
    const CooperativePair<S, NM, NS> pair(master, slave, c.B.cast<S>());
    const KdlDual ref = kdl_dual(rm, rs, kdl_frame(c.B), kdl_rotation(c.C), c.qm, c.qdm, c.qddm, c.qs, c.qds, c.qdds);
    const Eigen::Matrix<S, NM, 1> qm = c.qm.cast<S>(), qdm = c.qdm.cast<S>(), qddm = c.qddm.cast<S>();
    const Eigen::Matrix<S, NS, 1> qs = c.qs.cast<S>(), qds = c.qds.cast<S>(), qdds = c.qdds.cast<S>();
    const Eigen::Matrix<S, 3, 3> C = c.C.cast<S>();

    const DualTaskJacobian<S, NM, NS> J =
        dual_task_jacobian(pair, ArmState(qm), ArmState(qs), coopkin::test::aligned_options(C));
    JointVector<S, dual_size<NM, NS>> x(qm.size() + qs.size());
    x << qdm, qds;
    const Eigen::Matrix<S, 12, 1> Jx = J * x;
    e.jac_abs(rel_err(Jx.template head<6>(), ref.abs_twist));
    e.jac_rel(rel_err(Jx.template tail<6>(), ref.rel_twist));

    const DualTaskMotion<S> mo = dual_task_motion(pair, ArmState<S, NM>(qm, qdm, qddm), ArmState<S, NS>(qs, qds, qdds),
                                                  coopkin::test::aligned_options(C));
    e.abs_position(abs_err(mo.absolute.pose.translation(), eig(ref.A.p)));
    e.abs_rotation(abs_err(mo.absolute.pose.linear(), eig(ref.A.M)));
    e.rel_position(abs_err(mo.relative.pose.translation(), eig(ref.G.p)));
    e.rel_rotation(abs_err(mo.relative.pose.linear(), eig(ref.G.M)));
    e.twist_abs(rel_err(mo.absolute.twist, ref.abs_twist));
    e.twist_rel(rel_err(mo.relative.twist, ref.rel_twist));
    e.acc_abs(rel_err(mo.absolute.acceleration, ref.abs_acc));
    e.acc_rel(rel_err(mo.relative.acceleration, ref.rel_acc));
    e.max_angle = std::max(e.max_angle, ref.angle);
    ++e.cases;
  }
  return e;
}

/// Worst errors over all pairs of one run, for the summary line.
struct DualSummary {
  Max pose, twist, acc;
  double max_angle = 0;
  int cases = 0;
  void add(const DualErrors& e) {
    for (double v : {e.abs_position.v, e.abs_rotation.v, e.rel_position.v, e.rel_rotation.v}) pose(v);
    for (double v : {e.jac_abs.v, e.jac_rel.v, e.twist_abs.v, e.twist_rel.v}) twist(v);
    for (double v : {e.acc_abs.v, e.acc_rel.v}) acc(v);
    max_angle = std::max(max_angle, e.max_angle);
    cases += e.cases;
  }
};

template <typename S>
void expect_dual(const std::string& what, const DualErrors& e) {
  std::printf(
      "[kdl dual task] %-26s A %.1e/%.1e  G %.1e/%.1e  J*qdot %.1e/%.1e  twist %.1e/%.1e  accel "
      "%.1e/%.1e (abs/rel)\n",
      what.c_str(), e.abs_position.v, e.abs_rotation.v, e.rel_position.v, e.rel_rotation.v, e.jac_abs.v, e.jac_rel.v,
      e.twist_abs.v, e.twist_rel.v, e.acc_abs.v, e.acc_rel.v);
  EXPECT_EQ(e.cases, kCases) << what;
  EXPECT_LT(e.max_angle, 2.0 + 1e-6) << what << ": the aligned relative angle must stay well below pi";
  for (double v : {e.abs_position.v, e.abs_rotation.v, e.rel_position.v, e.rel_rotation.v})
    EXPECT_LE(v, DualTol<S>::pose) << what;
  for (double v : {e.jac_abs.v, e.jac_rel.v, e.twist_abs.v, e.twist_rel.v, e.acc_abs.v, e.acc_rel.v})
    EXPECT_LE(v, DualTol<S>::rate) << what;
}

void print_dual_summary(const char* what, const DualSummary& s) {
  std::printf(
      "[kdl dual task] %s: %d cases, worst pose %.1e (abs), twist %.1e, acceleration %.1e (rel); aligned "
      "relative angle up to %.2f rad\n",
      what, s.cases, s.pose.v, s.twist.v, s.acc.v, s.max_angle);
}

/// The KDL composition of the cooperative task space, formula-free: kdl_dual's twists are the time derivatives of
/// its poses (A and T2_T_T1) and its accelerations those of its twists, along q(t) = q + qdot t + qddot t^2 / 2 of
/// both arms: Richardson-combined central differences, KDL::diff for the rotations. This pins the sigma terms of
/// omega_a and its rate (and the T2 coordinates of the relative rows) that DualTaskSpaceMatchesKdl compares with.
TEST(ReferenceKdl, DualTaskCompositionIsTheDerivativeOfItsPoses) {
  Max worst_v, worst_a;
  int cases = 0;
  double max_angle = 0;
  for (const RobotInfo& mi : kRobots)
    for (const RobotInfo& si : kRobots) {
      if (si.dof < 6) continue;
      Robot& rm = robot(mi.name);
      Robot& rs = robot(si.name);
      std::mt19937_64 rng(seed_of(mi.name, std::string(si.name) + "dual-fd"));
      for (int k = 0; k < 20; ++k) {
        const DualCase c = random_dual_case<double>(rm, rs, rng);
        const KDL::Frame B = kdl_frame(c.B);
        const KDL::Rotation C = kdl_rotation(c.C);
        auto at = [&](double t) {
          return kdl_dual(rm, rs, B, C, c.qm + t * c.qdm + 0.5 * t * t * c.qddm, c.qdm + t * c.qddm, c.qddm,
                          c.qs + t * c.qds + 0.5 * t * t * c.qdds, c.qds + t * c.qdds, c.qdds);
        };
        const KdlDual r0 = at(0);
        max_angle = std::max(max_angle, r0.angle);
        Eigen::Matrix<double, 24, 1> want, fd[2];
        want << r0.abs_twist, r0.rel_twist, r0.abs_acc, r0.rel_acc;
        const double h = 1e-4;
        for (int i = 0; i < 2; ++i) {
          const double hi = i == 0 ? h : h / 2;
          const KdlDual p = at(hi), m = at(-hi);
          // KDL::diff(F-, F+): [p+ - p-; log(R+ R-^T)] in the frames' reference axes (O2 for A, T2 for T2_T_T1).
          fd[i] << eig(KDL::diff(m.A, p.A)) / (2 * hi), eig(KDL::diff(m.G, p.G)) / (2 * hi),
              (p.abs_twist - m.abs_twist) / (2 * hi), (p.rel_twist - m.rel_twist) / (2 * hi);
        }
        const Eigen::Matrix<double, 24, 1> d = (4 * fd[1] - fd[0]) / 3;
        worst_v(rel_err(want.head<12>(), d.head<12>()));
        worst_a(rel_err(want.tail<12>(), d.tail<12>()));
        ++cases;
      }
    }
  std::printf(
      "[kdl dual task] KDL-composed twists / accelerations vs differences of its poses / twists: %d cases, "
      "worst %.1e / %.1e (rel), aligned angle up to %.2f rad\n",
      cases, worst_v.v, worst_a.v, max_angle);
  EXPECT_GT(cases, 1000);
  EXPECT_LE(worst_v.v, kDualFdTolerance);
  EXPECT_LE(worst_a.v, kDualFdTolerance);
}

/// The symmetric formulation's forward map and Jacobian (dual_task_jacobian, dual_task_motion) against the KDL
/// composition, for every (master, slave) combination of the corpus through load_urdf (Eigen::Dynamic chains):
/// the absolute and relative poses, J [qdot_m; qdot_s] and the motion's twists, and its accelerations.
TEST(ReferenceKdl, DualTaskSpaceMatchesKdl) {
  DualSummary sum;
  for (const RobotInfo& mi : kRobots)
    for (const RobotInfo& si : kRobots) {
      if (si.dof < 6) continue;
      Robot& rm = robot(mi.name);
      Robot& rs = robot(si.name);
      const DualErrors e = compare_dual(rm.urdf, rm, rs.urdf, rs, seed_of(mi.name, std::string(si.name) + "dual"));
      expect_dual<double>(std::string(mi.name) + "+" + si.name, e);
      sum.add(e);
    }
  print_dual_summary("all load_urdf pairs (double)", sum);
}

TEST(ReferenceKdl, DualTaskSpaceFixedSizePairsMatchKdlDouble) {
  DualSummary sum;
  for_each_model_pair<double>([&](const char* mn, const auto& master, const char* sn, const auto& slave) {
    const DualErrors e = compare_dual(master, robot(mn), slave, robot(sn), seed_of(mn, std::string(sn) + "dual-fixed"));
    expect_dual<double>(std::string(mn) + "+" + sn + " (C++)", e);
    sum.add(e);
  });
  print_dual_summary("fixed-size pairs (double)", sum);
}

TEST(ReferenceKdl, DualTaskSpaceFixedSizePairsMatchKdlFloat) {
  DualSummary sum;
  for_each_model_pair<float>([&](const char* mn, const auto& master, const char* sn, const auto& slave) {
    const DualErrors e = compare_dual(master, robot(mn), slave, robot(sn), seed_of(mn, std::string(sn) + "dual-float"));
    expect_dual<float>(std::string(mn) + "+" + sn + " (C++, float)", e);
    sum.add(e);
  });
  print_dual_summary("fixed-size pairs (float)", sum);
}

}  // namespace
}  // namespace test
}  // namespace coopkin
