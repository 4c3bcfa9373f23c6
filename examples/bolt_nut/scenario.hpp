// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file scenario.hpp
/// Every constant of the bolt-nut experiment in one place: the stage geometry and durations, the controller's
/// gains and tolerances, the simulated hardware. Values that follow from others are computed here, never repeated
/// (the Stage-2 gap travel is start_gap - engage_gap; the Stage-4 grasp starts at the engage gap).

#include <algorithm>
#include <cmath>
#include <limits>

#include "coopkin/coopkin.hpp"
#include "options.hpp"

namespace bolt_nut {

using Vec3 = Eigen::Vector3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Q = Eigen::Matrix<double, 6, 1>;
using Pose3 = coopkin::Pose<double>;
constexpr double kPi = 3.14159265358979323846;

struct Scenario {
  // ---- timing -------------------------------------------------------------------------------------------------------
  double dt;             ///< control period [s] (--period)
  int period_ms;         ///< the same, for the FSTEP commands [ms]
  int reply_timeout_ms;  ///< how long the servo layer waits for the modules' acknowledgements [ms]

  // ---- stage 1: start positions (paper Section 4)
  // --------------------------------------------------------------------
  Q home;             ///< both arms' joint home [rad]
  Vec3 bolt_start;    ///< master tool (bolt) position, base frame [m]; bolt axis (tool z) along +y
  double start_gap;   ///< nut in front of the bolt along its axis [m]
  double start_time;  ///< joint move to the start positions [s] (stretched to 80 % of the joint limits)

  // ---- stage 2: cooperative approach
  // ---------------------------------------------------------------------------------
  double approach_distance;  ///< the master moves this far along +y [m] ...
  double approach_time;      ///< ... in this time [s] (quintic), the gap closing at the same time
  double engage_gap;         ///< gap at the end of Stage 2, where Stage 3 measures and Stage 4 starts [m]
  double gap_travel() const { return start_gap - engage_gap; }  ///< how far the slave closes the gap [m]

  // ---- cooperation layer gains (slave_rates, eqs 11-13 with residual feedback)
  // ----------------------------------------
  coopkin::CooperationOptions<double> gains;

  // ---- stage 3: adjustment layer (Optotrak, eqs 14-15, 19)
  // -----------------------------------------------------------
  double settle_time;     ///< hold before the first measurement [s]
  int measure_frames;     ///< tracker frames averaged per Stage-3 measurement
  double rmrc_hold_time;  ///< hold after each RMRC step before measuring again [s]
  double target;          ///< misalignment target [m] (--target)
  /// With the closed-loop feed, Stage 3 stops only when the measured misalignment plus this many standard errors of
  /// the measurement is within the target (the true misalignment must be within it when the feed starts); the
  /// paper's procedure (--open-loop-feed) stops when the measurement alone is.
  double target_confidence;
  int max_rmrc;                ///< bound on the RMRC iterations
  double rmrc_max_joint_step;  ///< [rad] per RMRC step

  // ---- stage 4: screw-in (eqs 16-18) and the closed-loop feed
  // ---------------------------------------------------------
  double pitch, feed, feed_speed, ramp;  ///< [m], [m], [m/s], [s] (--pitch, --feed, --feed-speed, --ramp)
  double clearance;                      ///< eq 20 [m] (--clearance)
  bool closed_loop_feed;  ///< the adjustment layer corrects the master during the feed (--open-loop-feed: no)
  double feed_gain;       ///< fraction of the measured misalignment corrected per tracker frame
  double feed_max_step;   ///< rate limit of the correction [m per tracker frame] (and feed_max_step / 0.05 m rad)
  int jam_window;         ///< the jam check averages the measured misalignment over this many measured frames
  double jam_blind_time;  ///< [s] the feed fails when no frame had both tools measured for this long

  // ---- stage 5: release, retreat, put down, home
  // ---------------------------------------------------------------------
  double retreat;  ///< the slave backs off along its tool axis [m]
  Vec3 put_down;   ///< the master puts the assembly down here, tool axis vertical [m]
  double retreat_time, put_down_time, release_time, home_time;  ///< [s]

  // ---- registration of the tracker to the master base
  // -----------------------------------------------------------------
  static constexpr int kRegistrationPoses = 8;
  Q registration_offsets[kRegistrationPoses];  ///< joint offsets from home [rad]
  int registration_frames;                     ///< tracker frames averaged per pose

  // ---- the simulated hardware
  // ------------------------------------------------------------------------------------------
  unsigned seed;
  double error_scale;                               ///< scale of the real arms' kinematic errors (--error-scale)
  double link_error;                                ///< [m] standard deviation per perturbed link length
  double zero_error;                                ///< [rad] per joint zero
  double base_position_error, base_rotation_error;  ///< slave base [m], [rad]
  double noise_rms, dropout, tracker_rate, tracker_latency;  ///< Optotrak [m], [1], [Hz], [s]
  Pose3 camera_T_world;  ///< where the camera is (the program does not know it: it registers)
  double speed_margin;   ///< joint moves are stretched to stay within this fraction of the speed/acc limits
  int fail_module;       ///< a simulated module (CAN id) that stops answering (--fail-module), 0 = none ...
  double fail_at;        ///< ... from this simulated time on [s] (--fail-at)
};

/// The marker bodies on both tools (tool frame, metres; the same rigid body on the bolt and on the nut gripper):
/// marker 0 is the paper's (33, -34, -4) mm, the other three make the pose measurable.
inline Eigen::Matrix<double, 3, 4> marker_body() {
  Eigen::Matrix<double, 3, 4> m;
  m.col(0) = Vec3(0.033, -0.034, -0.004);
  m.col(1) = Vec3(-0.035, -0.030, -0.010);
  m.col(2) = Vec3(0.030, 0.036, -0.012);
  m.col(3) = Vec3(-0.028, 0.033, 0.020);
  return m;
}

/// The paper's cell, except that the slave's wrist roll (j6, which spins the nut) turns without limit: 5 turns
/// (the paper's 10 mm at 2 mm pitch) or even its quoted 3 exceed any PowerCube roll range (+-266 deg B21,
/// +-420 deg PW070 = 1.5 and 2.3 turns), so the paper's nut wrist must have been continuous or regripped.
inline coopkin::CooperativePair<double, 6, 6> cell_with_continuous_nut_wrist() {
  const auto c = coopkin::models::powercube_cell<double>();
  auto js = c.slave().joints();
  coopkin::JointLimits<double> l = js[5].limits();
  l.lower = -std::numeric_limits<double>::infinity();
  l.upper = std::numeric_limits<double>::infinity();
  js[5] = coopkin::Joint<double>::revolute(js[5].origin(), js[5].axis(), l);
  return coopkin::CooperativePair<double, 6, 6>(c.master(), coopkin::Chain<double, 6>(js, c.slave().tool()),
                                                c.slave_base());
}

/// The scenario of the paper's experiment, with the flags' values.
inline Scenario make_scenario(const Options& o) {
  Scenario s;
  s.dt = o.period_ms * 1e-3;
  s.period_ms = static_cast<int>(std::lround(o.period_ms));
  // The 24 frames of a period take 6.2 ms at 500 kbit/s; the replies may take all of the period but its last ms.
  s.reply_timeout_ms = std::max(1, s.period_ms - 1);

  s.home << 0.0, kPi / 2, -2.0, 0.0, 1.8, 0.0;
  s.bolt_start = Vec3(0.100, 0.300, 0.450);
  s.start_gap = 0.400;
  s.start_time = 4.0;

  s.approach_distance = 0.100;
  s.approach_time = 10.0;
  s.engage_gap = 0.050;

  s.gains.pose_gain = 20.0;
  s.gains.accel_stiffness = 100.0;
  s.gains.accel_damping = 20.0;

  s.settle_time = 0.2;
  s.measure_frames = 10;
  s.rmrc_hold_time = 0.3;
  s.target = o.target_mm * 1e-3;
  s.max_rmrc = 15;
  s.rmrc_max_joint_step = 0.05;

  s.pitch = o.pitch_mm * 1e-3;
  s.feed = o.feed_mm * 1e-3;
  s.feed_speed = o.feed_speed_mm * 1e-3;
  s.ramp = o.ramp_s;
  s.clearance = o.clearance_mm * 1e-3;
  s.closed_loop_feed = o.closed_loop_feed;
  s.feed_gain = 0.01;
  s.target_confidence = 2.0;
  s.feed_max_step = 0.01e-3;
  s.jam_window = 10;
  s.jam_blind_time = 0.2;

  s.retreat = 0.100;
  s.put_down = Vec3(-0.100, 0.300, -0.200);
  s.retreat_time = 3.0;
  s.put_down_time = 5.0;
  s.release_time = 0.5;
  s.home_time = 5.0;

  const double off[Scenario::kRegistrationPoses][6] = {
      {0.3, -0.2, 0.2, 0.3, -0.3, 0.5},   {-0.4, 0.1, -0.1, -0.5, 0.2, -0.4}, {0.1, 0.3, 0.2, 0.2, -0.5, 0.1},
      {-0.2, -0.3, 0.1, -0.3, 0.1, 0.6},  {0.5, 0.0, -0.2, 0.4, 0.3, -0.2},   {-0.5, 0.2, 0.2, 0.1, -0.2, 0.3},
      {0.2, -0.1, -0.2, -0.2, 0.4, -0.6}, {0.0, 0.25, 0.05, 0.6, -0.1, 0.2}};
  for (int k = 0; k < Scenario::kRegistrationPoses; ++k)
    for (int i = 0; i < 6; ++i) s.registration_offsets[k](i) = off[k][i];
  s.registration_frames = 20;

  s.seed = o.seed;
  s.error_scale = o.error_scale;
  s.link_error = 2.0e-3;
  s.zero_error = 0.3 * kPi / 180;
  s.base_position_error = 2.0e-3;
  s.base_rotation_error = 0.2 * kPi / 180;
  s.noise_rms = o.noise_mm * 1e-3;
  s.dropout = o.dropout;
  s.tracker_rate = 100.0;
  s.tracker_latency = 0.005;
  s.camera_T_world = Eigen::Translation3d(0.35, -2.1, 0.9) * Eigen::AngleAxisd(0.3, Vec3::UnitZ()) *
                     Eigen::AngleAxisd(-0.2, Vec3::UnitX());
  s.speed_margin = 0.8;
  s.fail_module = o.fail_module;
  s.fail_at = o.fail_at_s;
  return s;
}

/// Ticks of a stage of T seconds at period dt: ceil(T / dt - 1e-9), or -1 when T is not finite, negative, or longer
/// than kMaxStageSeconds (no float -> int conversion of an out-of-range value).
inline int checked_ticks(double T, double dt) {
  if (!(T >= 0) || !(T <= kMaxStageSeconds) || !(dt > 0)) return -1;
  const double n = std::ceil(T / dt - 1e-9);
  if (!(n >= 0) || !(n <= kMaxStageSeconds / dt + 1)) return -1;
  return static_cast<int>(n);
}

}  // namespace bolt_nut
