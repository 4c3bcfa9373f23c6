// SPDX-License-Identifier: BSD-3-Clause
// 07: two arms carry a box together in the symmetric formulation (dual_task.hpp). A UR5e-like 6R (the master, base
// O2) and an iiwa14-like 7R (the slave, base O1, facing the master 1.45 m away) hold a 0.3 m box between their
// tools, which face each other. The plan moves the box, i.e. the absolute frame A midway between the tools: a lift
// too fast for the arms, a carry 0.3 m sideways while the box turns 40 degrees about the vertical, and a lowering;
// the grasp (the relative pose T1 in T2) stays rigid. Every 1 ms tick, dual_task_time_scaling says how fast the plan
// may run here for both arms' speed and acceleration limits, the plan clock's scale s is steered toward it (as in
// 06), and dual_task_rates gives both arms' joint rates for the plan at that pace, closed-loop on the absolute and
// relative pose, with the iiwa's one redundant degree of freedom used for joint-limit avoidance. The same plan then
// runs with the minimum-norm solution (no null-space objective) for comparison.
// Prints, for each run and arm, the worst position-limit margin, speed and acceleration ratios, which arm's limits
// slowed the plan, the slowest scale, the duration against the nominal, the worst relative-pose drift (the closed
// chain) and the worst absolute-path tracking error, and writes an SVG plot of s(t) and of the iiwa's worst
// joint-limit margin. Exits non-zero if a URDF does not load, a start configuration is not found, a solve fails,
// the avoidance run breaks a position, speed or acceleration limit, the grasp drifts by more than kDriftBound in
// either run, or the plot cannot be written.
// With --replay FILE and --html FILE it writes the avoidance run for coopkin's viewer (docs/viewer.md): the
// recording, and the viewer page with the recording in it.
// Usage: 07_dual_arm_carry MASTER.urdf SLAVE.urdf [plot.svg] [--replay FILE] [--html FILE]
//        (default plot: dual_arm_carry.svg)
#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "coopkin/coopkin.hpp"
#include "coopkin/replay.hpp"
#include "coopkin/urdf.hpp"
#include "svg_plot.hpp"
#include "viewer_page.hpp"

namespace {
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
constexpr double kBaseDistance = 1.45;   // [m]
constexpr double kBoxWidth = 0.3;        // [m] tool to tool, across the box
const V3 kBoxStart(-0.55, -0.25, 0.30);  // [m] the box centre (the absolute frame's origin) at the start

/// T2_T_T1, the rigid grasp: the iiwa's tool kBoxWidth along the master tool's z, its z axis opposite
/// (T2_R_T1 = diag(-1, 1, -1), Graspd's default rotation offset).
Graspd box_grasp() {
  Graspd g;
  g.r = V3(0, 0, kBoxWidth);
  return g;
}

/// O2_T_T2 at the start: the master tool on the master's side of the box, its z axis along -x (into the box, toward
/// the iiwa), its x axis up (O2_R_T2 = Ry(-pi/2)).
Pose<double> master_tool_start() {
  Pose<double> T = Pose<double>::Identity();
  T.linear() = Eigen::AngleAxisd(-pi<double> / 2, V3::UnitY()).toRotationMatrix();
  T.translation() = kBoxStart + V3(0.5 * kBoxWidth, 0, 0);
  return T;
}

/// Start joints of both arms: inverse_kinematics for the master tool's pose, and for the iiwa tool pose that closes
/// the grasp (O1_T_T1 = O1_T_O2 * O2_T_T2 * T2_T_T1), each from an elbow-up seed. False (with a message) when either
/// answer is not ok.
bool start_configuration(const Pair& pair, V6& q_master, V7& q_slave) {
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
bool make_cell(const char* master_urdf, const char* slave_urdf, Cell& cell) {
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
Motion in_real_time(const Motion& m, double s, double sdot) {
  Motion r = m;
  r.absolute.twist = s * m.absolute.twist;
  r.absolute.acceleration = s * s * m.absolute.acceleration + sdot * m.absolute.twist;
  r.relative.twist = s * m.relative.twist;
  r.relative.acceleration = s * s * m.relative.acceleration + sdot * m.relative.twist;
  return r;
}

// ---- one run -----------------------------------------------------------------------------------------------------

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
constexpr int kRecordEvery = 10;  // ticks between plotted samples
constexpr int kMaxTicks = 20000;  // 20 s: a run that has not finished by then has failed

/// Margin of joint i at q: min(q_i - l_i, u_i - q_i) / rho_i, rho_i the half range (1 at mid-range, 0 at a limit,
/// negative beyond).
double joint_margin(const JointLimits<double>& l, double q) {
  return std::min(q - l.lower, l.upper - q) / (0.5 * (l.upper - l.lower));
}

/// One arm's worst values over a run: per joint the smallest margin, and the largest ratios |qdot_i| / v_i and
/// |qddot_i| / a_i (1 = at the limit) with their joints.
template <int N>
struct ArmStats {
  std::array<double, N> margin;
  double speed = 0, accel = 0;
  int speed_joint = -1, accel_joint = -1;
  ArmStats() { margin.fill(1); }

  /// The smallest margin over all joints; its joint (0-based) in *joint when given.
  double worst_margin(int* joint = nullptr) const {
    const auto it = std::min_element(margin.begin(), margin.end());
    if (joint) *joint = static_cast<int>(it - margin.begin());
    return *it;
  }
  /// No position limit broken, no ratio above 1 + tol.
  bool within_limits(double tol) const { return worst_margin() >= 0 && speed <= 1 + tol && accel <= 1 + tol; }

  /// Fold positions in (NaN counts as a broken limit).
  void add_positions(const Chain<double, N>& chain, const JointVector<double, N>& q) {
    for (int i = 0; i < N; ++i) {
      auto& m = margin[static_cast<std::size_t>(i)];
      const double x = joint_margin(chain.joint(i).limits(), q(i));
      m = std::isnan(x) ? -HUGE_VAL : std::min(m, x);
    }
  }
  /// Fold one tick in: q [rad] before the step, the commanded rates [rad/s, rad/s^2].
  void add(const Chain<double, N>& chain, const JointVector<double, N>& q, const ArmRates<double, N>& r) {
    add_positions(chain, q);
    for (int i = 0; i < N; ++i) {
      const JointLimits<double>& l = chain.joint(i).limits();
      const double sv = std::abs(r.qdot(i)) / l.velocity, sa = std::abs(r.qddot(i)) / l.acceleration;
      if (sv > speed) speed = sv, speed_joint = i;
      if (sa > accel) accel = sa, accel_joint = i;
    }
  }
};

/// What one run did.
struct Run {
  const char* name = "";
  bool failed = false;      // a solve was not usable, or the plan did not finish
  double duration = 0;      // real time the plan took [s]
  double slowest = 1;       // smallest scale s used
  int empty_intervals = 0;  // ticks where no sdot kept both arms' accelerations within their planning limits
  int trapped = 0;          // ticks where only a rising s would have (ScaleStep::trapped)
  int bound_master = 0, bound_slave = 0;  // ticks where that arm's limits set max_scale < 1
  int flagged = 0;           // ticks whose DualTaskRatesResult is not ok(): a limit flagged, or the grasp not held
  double sigma_min = 1e300;  // smallest sigma_min of the weighted task Jacobian
  ArmStats<6> master;
  ArmStats<7> slave;
  double drift_p = 0, drift_r = 0;         // worst relative pose T2_T_T1 against the start's [m, rad]
  double track_p = 0, track_r = 0;         // worst absolute pose O2_T_A against the plan's [m, rad]
  std::vector<double> t, s, slave_margin;  // plotted every kRecordEvery ticks: time [s], s, iiwa's worst margin
};

/// Position [m] and rotation [rad] of the difference between two poses of one frame.
void pose_gap(const Pose<double>& a, const Pose<double>& b, double& dp, double& dr) {
  const V6 e = pose_error(a, b);
  dp = e.head<3>().norm();
  dr = e.tail<3>().norm();
}

/// worst = max(worst, x), with NaN as +infinity (std::max would drop it and the bound check would pass).
void fold_max(double& worst, double x) { worst = std::isnan(x) ? HUGE_VAL : std::max(worst, x); }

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
ScaleStep scale_rate(const Pair& planning, const Plan& plan, const DualTaskOptions<double>& opts, double tau, double s,
                     const V6& qm, const V7& qs, const DualTaskScalingResult<double, 6, 7>& ts, double& sdot) {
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

/// Fold this tick's state (before the step) into the run: the grasp against the start's, the absolute frame against
/// the plan, both arms' limits, the plotted samples.
void record(const Cell& cell, const Plan& plan, const Motion& nominal, const ArmState<double, 6>& m,
            const ArmState<double, 7>& sl, const DualTaskRatesResult<double, 6, 7>& rates, int tick, double s,
            double tau, Run& out, replay::Recorder* recording) {
  const Motion now = dual_task_motion(cell.pair, m, sl, cell.aligned);  // poses only are used
  double dp, dr;
  pose_gap(now.relative.pose, plan.relative, dp, dr);
  fold_max(out.drift_p, dp);
  fold_max(out.drift_r, dr);
  pose_gap(now.absolute.pose, nominal.absolute.pose, dp, dr);
  fold_max(out.track_p, dp);
  fold_max(out.track_r, dr);
  out.master.add(cell.pair.master(), m.q, rates.master);
  out.slave.add(cell.pair.slave(), sl.q, rates.slave);
  out.slowest = std::min(out.slowest, s);
  out.sigma_min = std::min(out.sigma_min, rates.diagnostics.min_singular_value);
  if (!rates.ok()) ++out.flagged;
  if (tick % kRecordEvery != 0) return;
  double worst = 1;
  for (int i = 0; i < 7; ++i) worst = std::min(worst, joint_margin(cell.pair.slave().joint(i).limits(), sl.q(i)));
  out.t.push_back(tick * kDt);  // within the capacity reserved in run(): no allocation
  out.s.push_back(s);
  out.slave_margin.push_back(worst);
  if (recording) {  // preallocated frames: no allocation either
    replay::Extras x;
    x.stage = tau < plan.legs[0].duration ? 0 : tau < plan.legs[0].duration + plan.legs[1].duration ? 1 : 2;
    x.has_grasp = true;
    x.grasp = plan.relative;
    recording->record(tick * kDt, m.q, m.qdot, sl.q, sl.qdot, x);
  }
}

/// One run of the plan at kDt ticks from the start joints, with the given null-space objective for the redundant
/// pair. Both arms are integrated with a second-order Taylor step of the commanded rates, the plan clock with s.
Run run(const char* name, const Cell& cell, const Plan& plan, NullSpaceObjective objective,
        replay::Recorder* recording = nullptr) {
  DualTaskOptions<double> opts;
  opts.alignment = cell.alignment;
  opts.pose_gain = kPoseGain;
  opts.accel_damping = kPoseGain;  // the closed velocity loop's own rate: d/dt (b + K e) = bdot + K (b - J qdot)
  opts.limit_horizon = 0;          // the flags describe this tick's rates only
  opts.null_space.objective = objective;
  opts.null_space.gain = kNullGain;
  Run out;
  out.name = name;
  for (auto* v : {&out.t, &out.s, &out.slave_margin}) v->reserve(kMaxTicks / kRecordEvery + 1);
  ArmState<double, 6> m(cell.q_master0, V6::Zero());
  ArmState<double, 7> sl(cell.q_slave0, V7::Zero());
  double tau = 0, s = 1;
  int tick = 0;
  for (; tau < plan.duration() && tick < kMaxTicks; ++tick) {
    // Time scaling at this state and plan time, with the planning limits; then the scale law.
    const Motion nominal = plan.at(tau);
    const auto ts = dual_task_time_scaling(cell.planning, ArmState(m.q), ArmState(sl.q), nominal, s, opts);
    if (!usable(ts.status)) {
      std::printf("  %s, tick %d: dual_task_time_scaling %s\n", name, tick, to_string(ts.status));
      out.failed = true;
      break;
    }
    if (ts.max_scale < 1) ++(ts.limited_by_master ? out.bound_master : out.bound_slave);
    double sdot = 0;
    const ScaleStep step = scale_rate(cell.planning, plan, opts, tau, s, m.q, sl.q, ts, sdot);
    if (step == ScaleStep::empty) ++out.empty_intervals;
    if (step == ScaleStep::trapped) ++out.trapped;
    // Both arms' rates for the plan at this pace.
    const auto rates = dual_task_rates(cell.pair, m, sl, in_real_time(nominal, s, sdot), opts);
    if (!usable(rates.status)) {
      std::printf("  %s, tick %d: dual_task_rates %s\n", name, tick, to_string(rates.status));
      out.failed = true;
      break;
    }
    record(cell, plan, nominal, m, sl, rates, tick, s, tau, out, recording);
    // Integrate: both arms (q and qdot), the plan clock with s and sdot.
    m.q += rates.master.qdot * kDt + 0.5 * rates.master.qddot * kDt * kDt;
    m.qdot = rates.master.qdot + rates.master.qddot * kDt;
    sl.q += rates.slave.qdot * kDt + 0.5 * rates.slave.qddot * kDt * kDt;
    sl.qdot = rates.slave.qdot + rates.slave.qddot * kDt;
    tau += s * kDt + 0.5 * sdot * kDt * kDt;
    s = std::max(0.0, s + sdot * kDt);
  }
  out.duration = tick * kDt;
  if (tau < plan.duration()) out.failed = true;
  // The state the last step reached (record() sees each tick's state before its step): grasp and joint positions.
  const Motion end = dual_task_motion(cell.pair, m, sl, cell.aligned);
  double dp, dr;
  pose_gap(end.relative.pose, plan.relative, dp, dr);
  fold_max(out.drift_p, dp);
  fold_max(out.drift_r, dr);
  out.master.add_positions(cell.pair.master(), m.q);
  out.slave.add_positions(cell.pair.slave(), sl.q);
  return out;
}

// ---- report ------------------------------------------------------------------------------------------------------

template <int N>
void print_arm(const char* arm, const ArmStats<N>& a) {
  int mj = -1;
  const double margin = a.worst_margin(&mj);
  std::printf("  %-6s worst margin %.3f (joint %d), |qdot|/v %.3f (joint %d), |qddot|/a %.3f (joint %d)\n", arm, margin,
              mj + 1, a.speed, a.speed_joint + 1, a.accel, a.accel_joint + 1);
}

void print_run(const Run& r, double nominal) {
  std::printf("%s: %.3f s (%.2fx the nominal %.2f s), slowest scale %.3f%s\n", r.name, r.duration, r.duration / nominal,
              nominal, r.slowest, r.failed ? ", FAILED" : "");
  std::printf(
      "  max_scale < 1 on %d ticks (master's limits %d, iiwa's %d); ticks without an admissible sdot %d, "
      "trapped %d; ticks with a limit flag %d; sigma_min >= %.4f\n",
      r.bound_master + r.bound_slave, r.bound_master, r.bound_slave, r.empty_intervals, r.trapped, r.flagged,
      r.sigma_min);
  print_arm("master", r.master);
  print_arm("iiwa", r.slave);
  std::printf("  iiwa margins A1-A7:");
  for (double x : r.slave.margin) std::printf(" %.3f", x);
  std::printf("\n  grasp drift %.1e m, %.1e rad; absolute path error %.1e m, %.1e rad\n", r.drift_p, r.drift_r,
              r.track_p, r.track_r);
}

/// s(t) and the iiwa's worst joint margin of both runs, against real time.
bool write_plot(const std::string& path, const Run& avoid, const Run& plain) {
  using examples::Series;
  const std::vector<Series> series = {
      {"s, avoidance", "#1f77b4", avoid.t, avoid.s, false},
      {"s, min-norm", "#ff7f0e", plain.t, plain.s, false},
      {"margin, avoidance", "#2ca02c", avoid.t, avoid.slave_margin, false},
      {"margin, min-norm", "#d62728", plain.t, plain.slave_margin, false},
  };
  return examples::write_svg_plot(path, "Dual-arm carry: plan scale s and the iiwa's worst joint-limit margin",
                                  "time [s]", "s; margin (fraction of the half range)", series, {},
                                  {{0.0, "position limit", "red"}});
}
}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> files;
  std::string replay_path, html_path;
  bool bad_flag = false;  // an unknown flag, or one without its value
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc && argv[i + 1][0] != '\0' && std::string(argv[i + 1]).rfind("--", 0) != 0;
    if ((a == "--replay" || a == "--html") && has_value)
      (a == "--replay" ? replay_path : html_path) = argv[++i];
    else if (a.rfind("--", 0) == 0)
      bad_flag = true;  // unknown, or without its file name
    else
      files.push_back(a);
  }
  if (bad_flag || (files.size() != 2 && files.size() != 3)) {
    std::fprintf(stderr, "usage: %s MASTER.urdf SLAVE.urdf [plot.svg] [--replay FILE] [--html FILE]\n", argv[0]);
    return bad_flag ? 2 : 1;
  }
  const std::string plot_path = files.size() == 3 ? files[2] : "dual_arm_carry.svg";
  const std::string page = examples::viewer_template();
  if (!html_path.empty() && page.empty()) {
    std::fprintf(stderr,
                 "--html: this build has no viewer page (configure with -DCOOPKIN_BUILD_VIEWER=ON, or set "
                 "COOPKIN_VIEWER_TEMPLATE)\n");
    return 2;
  }
  Cell cell;
  if (!make_cell(files[0].c_str(), files[1].c_str(), cell)) return 1;
  // The plan starts where the arms are: A and T2_T_T1 measured at the start joints.
  const Motion start = dual_task_motion(cell.pair, ArmState<double, 6>(cell.q_master0, V6::Zero()),
                                        ArmState<double, 7>(cell.q_slave0, V7::Zero()), cell.aligned);
  Plan plan;
  plan.start = start.absolute.pose;
  plan.relative = start.relative.pose;
  const Leg &lift = plan.legs[0], &carry = plan.legs[1], &lower = plan.legs[2];
  std::printf(
      "plan: %.2f s nominal: lift %.2f m in %.2f s; carry %.2f m and turn %.0f deg in %.2f s; lower %.2f m "
      "in %.2f s\n",
      plan.duration(), lift.move.norm(), lift.duration, carry.move.norm(), carry.turn * 180 / pi<double>,
      carry.duration, lower.move.norm(), lower.duration);

  replay::Recorder recording(cell.pair, kMaxTicks / kRecordEvery + 1);
  recording.set_title("07 dual-arm carry: joint-limit avoidance");
  recording.set_stages({"lift", "carry and turn", "lower"});
  replay::Part box;  // between the tools, which face each other along the master tool's z axis
  box.name = "box";
  box.shape = "box";
  box.in_tool.translation() = plan.relative.translation() / 2;
  box.size = V3(0.2, 0.2, std::max(0.02, plan.relative.translation().norm() - 0.02));
  box.color = "#a0783c";
  recording.add_part(box);
  const bool recorded = !replay_path.empty() || !html_path.empty();
  const Run avoid = run("joint-limit avoidance", cell, plan, NullSpaceObjective::joint_limit_avoidance,
                        recorded ? &recording : nullptr);
  const Run plain = run("minimum norm", cell, plan, NullSpaceObjective::none);
  print_run(avoid, plan.duration());
  print_run(plain, plan.duration());

  const double tol = 1e-9;  // rounding of the limit arithmetic
  const bool broke = !avoid.master.within_limits(tol) || !avoid.slave.within_limits(tol);
  const bool drifted = std::max({avoid.drift_p, avoid.drift_r, plain.drift_p, plain.drift_r}) > kDriftBound;
  std::printf(
      "avoidance run %s; iiwa worst margin %.3f with avoidance, %.3f minimum norm; grasp drift %s %.0e m, "
      "rad\n",
      broke ? "BREAKS a limit" : "within every limit", avoid.slave.worst_margin(), plain.slave.worst_margin(),
      drifted ? "ABOVE" : "within", kDriftBound);
  if (!write_plot(plot_path, avoid, plain)) {
    std::printf("cannot write %s: %s\n", plot_path.c_str(), std::strerror(errno));
    return 1;
  }
  std::printf("plot: %s\n", plot_path.c_str());
  for (const std::string& path : {replay_path, html_path}) {
    if (path.empty()) continue;
    const replay::WriteResult w = path == replay_path ? recording.write_json(path) : recording.write_html(path, page);
    if (!w.ok) {
      std::fprintf(stderr, "cannot write %s\n", w.error.c_str());
      return 1;
    }
    std::printf("%s: %s (%zu frames, %.2f MB)\n", path == replay_path ? "recording" : "viewer page", path.c_str(),
                recording.size(), w.bytes / 1e6);
  }
  return avoid.failed || plain.failed || broke || drifted ? 1 : 0;
}
