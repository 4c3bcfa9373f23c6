// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file dual_arm_carry.hpp
/// The cell, plan and tick of example 07 (07_dual_arm_carry.cpp), shared with its test (tests/test_dual_arm_carry.cpp):
/// a UR5e-like 6R (the master, base O2) and an iiwa14-like 7R (the slave, base O1, facing the master 1.45 m away)
/// hold a 0.3 m box between their tools. The plan moves the absolute frame A midway between the tools (a lift too
/// fast for the arms, a carry 0.3 m sideways while the box turns 40 degrees about the vertical, a lowering); the
/// grasp (T1 in T2) stays rigid. One tick: dual_task_time_scaling says how fast the plan may run for both arms'
/// limits, the plan clock's scale s is steered toward it (as in 06), dual_task_rates gives both arms' joint rates for
/// the plan at that pace, and both arms and the clock are integrated over the period.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>

#include "coopkin/coopkin.hpp"
#include "coopkin/urdf.hpp"

namespace carry {

using namespace coopkin;
using V3 = Eigen::Vector3d;
using M3 = Eigen::Matrix3d;
using V6 = Eigen::Matrix<double, 6, 1>;
using V7 = Eigen::Matrix<double, 7, 1>;
using Pair = CooperativePair<double, 6, 7>;  // fixed sizes: no allocation in the control loop
using Motion = DualTaskMotion<double>;

// ---- the cell ----------------------------------------------------------------------------------------------------

// URDF has no acceleration limits (load_urdf leaves them unlimited), and the corpus files quote none from their data
// sheets (UR e-Series, KUKA LBR iiwa 14 R820: position, speed and torque limits only). This example assumes that
// every joint reaches its rated speed in kRampTime, a_i = v_i / kRampTime: UR5e 6.28 rad/s^2 on every joint, iiwa14
// 2.6 to 4.7 rad/s^2. An assumption of the example, not manufacturer data: use your robot's values.
constexpr double kRampTime = 0.5;  // [s]
/// The time scaling plans with this fraction of every speed and acceleration limit. It covers the feed-forward
/// solve only (dual_task_time_scaling), so the pose feedback and the iiwa's null-space motion, which do not scale
/// with s, need the rest (measured: the null-space motion takes up to 10 % of an acceleration limit on this plan).
constexpr double kPlanningFraction = 0.8;

/// The same chain with speed limits fraction * v_i and acceleration limits fraction * v_i / ramp_time [rad/s,
/// rad/s^2], v_i the chain's speed limits. A Chain is immutable: it is rebuilt joint by joint, with the same frames,
/// axes and position limits.
template <int N>
Chain<double, N> with_rate_limits(const Chain<double, N>& chain, double ramp_time, double fraction) {
  typename Chain<double, N>::Joints joints{};
  for (int i = 0; i < N; ++i) {
    const Joint<double>& j = chain.joint(i);
    JointLimits<double> l = j.limits();
    l.acceleration = fraction * l.velocity / ramp_time;
    l.velocity *= fraction;
    joints[static_cast<std::size_t>(i)] =
        Joint<double>(j.type(), j.origin_rotation(), j.origin_translation(), j.axis(), l);
  }
  return Chain<double, N>(joints, chain.tool());
}

// Geometry, all in O2 (the master base, z up). The iiwa's base O1 stands kBaseDistance along -x of O2, axes parallel
// to O2's, so its x axis points at the master. The box's centre starts 0.55 m in front of the UR5e (along -x),
// 0.25 m along -y and 0.3 m up: the UR5e's tool 0.47 m from its base, the iiwa's 0.79 m from its own (its links are
// longer; nearer, its elbow A4 would bend toward its limit, farther, the carry would stretch it straight).
constexpr double kBaseDistance = 1.45;          // [m]
constexpr double kBoxWidth = 0.3;               // [m] tool to tool, across the box
inline const V3 kBoxStart(-0.55, -0.25, 0.30);  // [m] the box centre (the absolute frame's origin) at the start

/// T2_T_T1, the rigid grasp: the iiwa's tool kBoxWidth along the master tool's z, its z axis opposite
/// (T2_R_T1 = diag(-1, 1, -1), Graspd's default rotation offset).
inline Graspd box_grasp() {
  Graspd g;
  g.r = V3(0, 0, kBoxWidth);
  return g;
}

/// O2_T_T2 at the start: the master tool on the master's side of the box, its z axis along -x (into the box, toward
/// the iiwa), its x axis up (O2_R_T2 = Ry(-pi/2)).
inline Pose<double> master_tool_start() {
  Pose<double> T = Pose<double>::Identity();
  T.linear() = Eigen::AngleAxisd(-pi<double> / 2, V3::UnitY()).toRotationMatrix();
  T.translation() = kBoxStart + V3(0.5 * kBoxWidth, 0, 0);
  return T;
}

/// Start joints of both arms: inverse_kinematics for the master tool's pose, and for the iiwa tool pose that closes
/// the grasp (O1_T_T1 = O1_T_O2 * O2_T_T2 * T2_T_T1), each from an elbow-up seed. False (with a message) when either
/// answer is not ok.
inline bool start_configuration(const Pair& pair, V6& q_master, V7& q_slave) {
  const Pose<double> T2 = master_tool_start();
  const Pose<double> T1 = T2 * box_grasp().pose();
  V6 seed_m;
  seed_m << 0.0, -1.5708, 1.5708, 0.0, 1.5708, 0.0;  // UR5e: tool ahead along -x, as in 05
  V7 seed_s;
  seed_s << 0.0, 0.6, 0.0, -1.5, 0.0, -0.6, 0.0;  // iiwa: elbow up, bent toward +x of O1
  const auto ik_m = inverse_kinematics(pair.master(), seed_m, T2);
  const auto ik_s = inverse_kinematics(pair.slave(), seed_s, Pose<double>(pair.slave_base().inverse() * T1));
  std::printf("start: master IK %s (residual %.1e), iiwa IK %s (residual %.1e)\n", to_string(ik_m.status),
              ik_m.diagnostics.residual_norm, to_string(ik_s.status), ik_s.diagnostics.residual_norm);
  if (!ik_m.ok() || !ik_s.ok()) return false;
  q_master = ik_m.q;
  q_slave = ik_s.q;
  return true;
}

/// The two arms with their limits (`pair`: every run is checked against it) and with kPlanningFraction of their
/// speed and acceleration limits (`planning`: for the time scaling only); the alignment C of the absolute frame
/// (`aligned`: default options with C, for the forward map); the start joints [rad].
struct Cell {
  Pair pair, planning;
  M3 alignment{M3::Identity()};
  DualTaskOptions<double> aligned{};
  V6 q_master0{V6::Zero()};
  V7 q_slave0{V7::Zero()};
};

/// The cell from the two URDF files (base and tip links as in 05): both chains fixed-size with the assumed
/// acceleration limits, the iiwa's base, the alignment and the start joints. False (with a message) when a file
/// does not load, a chain has another joint count, or an IK fails.
inline bool make_cell(const char* master_urdf, const char* slave_urdf, Cell& cell) {
  Chain<double, 6> master;
  Chain<double, 7> slave;
  try {  // load_urdf throws UrdfError naming the file, element and reason; to_fixed names both joint counts
    master = to_fixed<6>(load_urdf(master_urdf, "base_link", "flange"));
    slave = to_fixed<7>(load_urdf(slave_urdf, "link_0", "flange"));
  } catch (const UrdfError& e) {
    std::printf("load_urdf: %s\n", e.what());
    return false;
  }
  Pose<double> slave_base = Pose<double>::Identity();  // O2_T_O1
  slave_base.translation() = V3(-kBaseDistance, 0, 0);
  cell.pair = Pair(with_rate_limits(master, kRampTime, 1.0), with_rate_limits(slave, kRampTime, 1.0), slave_base);
  cell.planning = Pair(with_rate_limits(master, kRampTime, kPlanningFraction),
                       with_rate_limits(slave, kRampTime, kPlanningFraction), slave_base);
  if (!cell.pair.valid() || !cell.planning.valid()) {
    std::printf("the pair is not valid\n");
    return false;
  }
  const Chain<double, 7>& iiwa = cell.pair.slave();
  std::printf(
      "acceleration limits (assumed: rated speed in %.1f s): UR5e %.2f rad/s^2, iiwa %.2f to %.2f rad/s^2; "
      "time scaling plans with %.0f %% of each speed and acceleration limit\n",
      kRampTime, cell.pair.master().joint(0).limits().acceleration, iiwa.acceleration_limits().minCoeff(),
      iiwa.acceleration_limits().maxCoeff(), 100 * kPlanningFraction);
  // C = the transpose of the grasp's T2_R_T1: the aligned relative rotation is then the identity, far from pi where
  // the absolute frame is not defined, and A's rotation starts as T2's.
  cell.alignment = box_grasp().rotation_offset.transpose();
  cell.aligned.alignment = cell.alignment;
  return start_configuration(cell.pair, cell.q_master0, cell.q_slave0);
}

// ---- the plan ----------------------------------------------------------------------------------------------------

/// One leg of the plan: the box centre moves by `move` [m, O2] and the box turns by `turn` [rad] about the vertical
/// (z of O2) through its centre, along a quintic rest-to-rest blend of `duration` [s of plan time].
struct Leg {
  V3 move;
  double turn;
  double duration;
};

/// The nominal plan in plan time tau [s]: the absolute frame's pose O2_T_A(tau) = (Rz(psi(tau)) R_start,
/// p_start + offset(tau)) with its twist and acceleration with respect to tau (O2; m/s, rad/s, m/s^2, rad/s^2 per
/// plan second); the relative pose stays the start's (twist and acceleration zero). The lift is deliberately too
/// fast for the arms (time scaling must slow it), the carry and turn long enough that the iiwa's redundancy matters.
struct Plan {
  Pose<double> start{Pose<double>::Identity()};     // O2_T_A at tau = 0
  Pose<double> relative{Pose<double>::Identity()};  // T2_T_T1, constant
  std::array<Leg, 3> legs{{
      {V3(0, 0, 0.20), 0.0, 0.45},                       // lift 0.2 m
      {V3(0.05, 0.30, 0), -40 * pi<double> / 180, 1.6},  // carry 0.3 m sideways, turn 40 deg clockwise
      {V3(0, 0, -0.15), 0.0, 0.8},                       // lower 0.15 m
  }};

  double duration() const {
    double T = 0;
    for (const Leg& l : legs) T += l.duration;
    return T;
  }

  /// The nominal motion at plan time tau (clamped to [0, duration()]).
  Motion at(double tau) const {
    V3 p = start.translation(), v = V3::Zero(), a = V3::Zero();
    double psi = 0, w = 0, wd = 0, t0 = 0;
    for (const Leg& l : legs) {
      double b, bd, bdd;
      blend(tau - t0, l.duration, b, bd, bdd);
      p += b * l.move;
      psi += b * l.turn;
      if (tau >= t0 && tau < t0 + l.duration) {  // one leg moves at a time
        v = bd * l.move;
        a = bdd * l.move;
        w = bd * l.turn;
        wd = bdd * l.turn;
      }
      t0 += l.duration;
    }
    Motion m;
    m.absolute.pose.linear() = Eigen::AngleAxisd(psi, V3::UnitZ()).toRotationMatrix() * start.linear();
    m.absolute.pose.translation() = p;
    m.absolute.twist << v, V3(0, 0, w);
    m.absolute.acceleration << a, V3(0, 0, wd);
    m.relative.pose = relative;  // rigid grasp: its twist and acceleration stay zero
    return m;
  }

  /// b(u), db/dtau, d2b/dtau2 of the quintic 10u^3 - 15u^4 + 6u^5, u = t / T clamped to [0, 1].
  static void blend(double t, double T, double& b, double& bd, double& bdd) {
    const double u = std::clamp(t / T, 0.0, 1.0);
    b = u * u * u * (10 - 15 * u + 6 * u * u);
    bd = 30 * u * u * (1 - u) * (1 - u) / T;
    bdd = 60 * u * (1 - u) * (1 - 2 * u) / (T * T);
  }
};

/// The plan at scale s = dtau/dt and path acceleration sdot [1/s], in real time: twist s x', acceleration
/// s^2 x'' + sdot x' (the poses unchanged).
inline Motion in_real_time(const Motion& m, double s, double sdot) {
  Motion r = m;
  r.absolute.twist = s * m.absolute.twist;
  r.absolute.acceleration = s * s * m.absolute.acceleration + sdot * m.absolute.twist;
  r.relative.twist = s * m.relative.twist;
  r.relative.acceleration = s * s * m.relative.acceleration + sdot * m.relative.twist;
  return r;
}

// ---- the tick ---------------------------------------------------------------------------------------------------

constexpr double kDt = 1e-3;      // [s] control period
constexpr double kPoseGain = 20;  // [1/s] closed loop on the absolute and relative pose
/// [1/s] joint_limit_avoidance's k. Its null-space motion does not scale with s and is not in the time scaling: at
/// 0.1 it takes up to a tenth of an acceleration limit here (inside the planning reserve); at 0.5 it took 1.1 limits.
constexpr double kNullGain = 0.1;
constexpr double kScaleGain = 25;      // [1/s] how fast s follows its target (as 06)
constexpr double kLookahead = 0.3;     // [s of plan time] how far the law looks ahead for slower stretches (as 06)
constexpr int kSamples = 6;            // plan points sampled there
constexpr double kScaleMargin = 0.98;  // s aims at this fraction of the smallest max_scale ahead (as 06)
/// The worst relative-pose drift accepted [m and rad]. Measured on this plan: 5e-8 m, 6e-8 rad at kPoseGain (the
/// 1 ms Taylor step's error over the loop gain; 2e-7 m, 5e-7 rad open loop, pose_gain = 0). A wrong relative row of
/// the solve drifts by millimetres; 1e-6 is 20 times the measured value and above the open-loop drift.
constexpr double kDriftBound = 1e-6;
constexpr int kRecordEvery = 10;  // ticks between recorded frames
constexpr int kMaxTicks = 20000;  // 20 s: a run that has not finished by then has failed

/// How the scale law's sdot relates to this tick's admissible interval [sdot_min, sdot_max].
enum class ScaleStep { clamped, empty, trapped };

/// The sdot [1/s] of the scale law (as 06): s is steered toward kScaleMargin times the smallest max_scale over the
/// next kLookahead of plan time (both arms predicted to first order along their nominal rates V), at the rate
/// kScaleGain, and the result clamped into this tick's [sdot_min, sdot_max], which keeps every joint acceleration
/// within its planning limit (ScaleStep::clamped). Where that interval is empty the law is used unclamped
/// (ScaleStep::empty). Where s is above its target and the interval lies wholly above 0 (above the limit curve,
/// only a rising s would keep the accelerations within their limits, and it would rise further: the trap of
/// time-optimal path parameterisation), the law brakes unclamped too (ScaleStep::trapped): a limit is then broken
/// for a while, and the run reports it, instead of s running away.
inline ScaleStep scale_rate(const Pair& planning, const Plan& plan, const DualTaskOptions<double>& opts, double tau,
                            double s, const V6& qm, const V7& qs, const DualTaskScalingResult<double, 6, 7>& ts,
                            double& sdot) {
  double target = ts.max_scale;
  for (int j = 1; j <= kSamples; ++j) {
    const double tj = std::min(tau + kLookahead * j / kSamples, plan.duration());
    const V6 qmj = qm + (tj - tau) * ts.master.qdot_nominal;
    const V7 qsj = qs + (tj - tau) * ts.slave.qdot_nominal;
    const auto ahead = dual_task_time_scaling(planning, ArmState(qmj), ArmState(qsj), plan.at(tj), s, opts);
    if (usable(ahead.status)) target = std::min(target, ahead.max_scale);
  }
  sdot = kScaleGain * (kScaleMargin * target - s);
  if (!ts.feasible) return ScaleStep::empty;
  if (sdot < 0 && ts.sdot_min > 0) return ScaleStep::trapped;
  sdot = std::clamp(sdot, ts.sdot_min, ts.sdot_max);
  return ScaleStep::clamped;
}

/// The solve options of a run: pose feedback on both tasks, the given null-space objective for the iiwa's
/// redundancy, limit flags for this tick's rates only.
inline DualTaskOptions<double> carry_options(const Cell& cell, NullSpaceObjective objective) {
  DualTaskOptions<double> opts;
  opts.alignment = cell.alignment;
  opts.pose_gain = kPoseGain;
  opts.accel_damping = kPoseGain;  // the closed velocity loop's own rate: d/dt (b + K e) = bdot + K (b - J qdot)
  opts.limit_horizon = 0;          // the flags describe this tick's rates only
  opts.null_space.objective = objective;
  opts.null_space.gain = kNullGain;
  return opts;
}

/// Where a run is: both arms' states and the plan clock (plan time tau [s], scale s = dtau/dt).
struct CarryState {
  ArmState<double, 6> master;
  ArmState<double, 7> slave;
  double tau = 0, s = 1;
};

/// What one tick computed (the state it started from is the CarryState before the call).
struct CarryTick {
  Motion nominal;                               ///< the plan at tau
  DualTaskScalingResult<double, 6, 7> scaling;  ///< dual_task_time_scaling with the planning limits
  ScaleStep step = ScaleStep::clamped;          ///< how the scale law's sdot met this tick's interval
  double sdot = 0;                              ///< [1/s]
  DualTaskRatesResult<double, 6, 7> rates;      ///< dual_task_rates for the plan at this pace
  const char* failed = nullptr;                 ///< the solve that was not usable, nullptr when none
  Status failed_status = Status::ok;            ///< its status
};

inline bool fail(CarryTick& out, const char* solve, Status status) {
  out.failed = solve;
  out.failed_status = status;
  return false;
}

/// One tick of kDt: time scaling, the scale law, both arms' rates, and the integration of both arms (second-order
/// Taylor step of the commanded rates) and of the plan clock. False, with out.failed naming the solve, when a solve
/// was not usable (the state is then unchanged).
inline bool carry_tick(const Cell& cell, const Plan& plan, const DualTaskOptions<double>& opts, CarryState& x,
                       CarryTick& out) {
  out.nominal = plan.at(x.tau);
  out.scaling =
      dual_task_time_scaling(cell.planning, ArmState(x.master.q), ArmState(x.slave.q), out.nominal, x.s, opts);
  if (!usable(out.scaling.status)) return fail(out, "dual_task_time_scaling", out.scaling.status);
  out.step = scale_rate(cell.planning, plan, opts, x.tau, x.s, x.master.q, x.slave.q, out.scaling, out.sdot);
  out.rates = dual_task_rates(cell.pair, x.master, x.slave, in_real_time(out.nominal, x.s, out.sdot), opts);
  if (!usable(out.rates.status)) return fail(out, "dual_task_rates", out.rates.status);
  const auto& rm = out.rates.master;
  const auto& rs = out.rates.slave;
  x.master.q += rm.qdot * kDt + 0.5 * rm.qddot * kDt * kDt;
  x.master.qdot = rm.qdot + rm.qddot * kDt;
  x.slave.q += rs.qdot * kDt + 0.5 * rs.qddot * kDt * kDt;
  x.slave.qdot = rs.qdot + rs.qddot * kDt;
  x.tau += x.s * kDt + 0.5 * out.sdot * kDt * kDt;
  x.s = std::max(0.0, x.s + out.sdot * kDt);
  return true;
}

/// Margin of joint i at q: min(q_i - l_i, u_i - q_i) / rho_i, rho_i the half range (1 at mid-range, 0 at a limit,
/// negative beyond).
inline double joint_margin(const JointLimits<double>& l, double q) {
  return std::min(q - l.lower, l.upper - q) / (0.5 * (l.upper - l.lower));
}

/// The relative pose's drift from the plan's rigid grasp [m, rad] at state x.
inline void grasp_drift(const Cell& cell, const Plan& plan, const CarryState& x, double& dp, double& dr) {
  const Motion now = dual_task_motion(cell.pair, x.master, x.slave, cell.aligned);  // poses only are used
  const V6 e = pose_error(now.relative.pose, plan.relative);
  dp = e.head<3>().norm();
  dr = e.tail<3>().norm();
}

/// The plan from the start joints: A and T2_T_T1 measured there.
inline Plan plan_from_start(const Cell& cell) {
  const Motion start = dual_task_motion(cell.pair, ArmState<double, 6>(cell.q_master0, V6::Zero()),
                                        ArmState<double, 7>(cell.q_slave0, V7::Zero()), cell.aligned);
  Plan plan;
  plan.start = start.absolute.pose;
  plan.relative = start.relative.pose;
  return plan;
}

}  // namespace carry
