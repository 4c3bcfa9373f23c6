// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file adjustment_layer.hpp
/// The position-and-pose adjustment layer (paper Section 3): the tracker's frames (read by the runner) registered to
/// the master base; tool poses measured from the marker bodies; the misalignment of eq 19 and the
/// error an RMRC step (eqs 14-15) removes; and, beyond the paper, the closed-loop feed: during Stage 4 every new
/// tracker frame with both tools visible moves the master by a rate-limited fraction of the measured misalignment.
/// Frames with a tool's markers missing are skipped, never averaged in as NaN.

#include <array>
#include <cstdint>

#include "../adapters/optotrak.hpp"
#include "scenario.hpp"

namespace bolt_nut {

namespace ot = coopkin::adapters::optotrak;

/// What one tracker frame (or an average of frames) says about the tools, in the registered base frame.
struct ToolPoses {
  bool ok = false;                 ///< both tools had 3 or more markers visible
  Pose3 bolt = Pose3::Identity();  ///< master tool
  Pose3 nut = Pose3::Identity();   ///< slave tool
  Vec3 master_marker = Vec3::Constant(std::nan("")), slave_marker = Vec3::Constant(std::nan(""));  ///< marker 0
  double misalignment = std::nan("");  ///< eq 19 [m], NaN when not measured
};

/// The misalignment as the error an RMRC step on the master removes, in the master base frame: [dp; dphi] with dphi
/// the rotation that turns the bolt axis onto the reversed nut axis and dp the move of the bolt tool point onto the
/// nut axis line (its offset from that line). One exact step of this error puts the nut centre on the bolt axis
/// (eq 19's misalignment 0); the along-axis gap and the spin about the axis are not errors here: the feed sets them.
/// With parallel axes |dp| is eq 19's offset; a tilt adds up to gap * tilt to the difference.
inline Vec6 misalignment_error(const Pose3& bolt, const Pose3& nut) {
  const Vec3 a = bolt.linear().col(2), n = nut.linear().col(2);
  const Vec3 d = nut.translation() - bolt.translation();
  Vec6 e;
  e.head<3>() = d - n * n.dot(d);
  e.tail<3>() = a.cross(-n);
  return e;
}

class AdjustmentLayer {
 public:
  AdjustmentLayer(const coopkin::Chain<double, 6>& master, const Scenario& s) : master_(master), s_(s) {}

  // ---- every tick -------------------------------------------------------------------------------------------------
  /// The tracker's newest frame `f` (`have` false when the tracker had none): the tool poses it shows (ok false when
  /// a tool is not visible or there is no frame); a frame not seen before is added to the running average when one
  /// is open.
  ToolPoses observe(bool have, const ot::MarkerFrame& f) {
    last_new_ = false;
    if (!have) return ToolPoses{};
    last_new_ = !have_frame_ || f.frame_number != last_frame_;
    have_frame_ = true;
    last_frame_ = f.frame_number;
    const ToolPoses m = measure(f);
    if (averaging_ && last_new_) {
      accumulate(f);
      if (m.ok) {  // the per-frame offset vectors, for the uncertainty of the average
        const Vec3 a = m.bolt.linear().col(2), d = m.nut.translation() - m.bolt.translation();
        const Vec3 off = d - a * a.dot(d);
        off_sum_ += off;
        off_sq_ += off.squaredNorm();
        ++off_n_;
      }
    }
    return m;
  }
  /// The last observe() read a frame the layer had not seen before.
  bool new_frame() const { return last_new_; }

  // ---- averaging (registration, Stage 3)
  // -------------------------------------------------------------------------------
  void begin_average() {
    averaging_ = true;
    off_sum_.setZero();
    off_sq_ = 0;
    off_n_ = 0;
    sum_ = ot::MarkerFrame{};
    count_.fill(0);
    frames_ = 0;
  }
  int averaged_frames() const { return frames_; }
  /// Standard error [m] of the averaged misalignment: the spread of eq 19's offset vector over the frames of the
  /// average (both tools visible) divided by the square root of their number; NaN with fewer than 2 such frames.
  double average_uncertainty() const {
    if (off_n_ < 2) return std::nan("");
    const double n = off_n_, var = (off_sq_ - off_sum_.squaredNorm() / n) / (n - 1);
    return std::sqrt(std::max(var, 0.0) / n);
  }
  /// The average of the frames since begin_average(): each marker over the frames in which it was visible; a marker
  /// counts as visible only when it was visible in at least half of them (rounded up).
  ot::MarkerFrame end_average() {
    averaging_ = false;
    ot::MarkerFrame a = sum_;
    a.valid = 0;
    const int need = std::max(1, (frames_ + 1) / 2);
    for (int i = 0; i < a.count; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (count_[k] >= need) {
        a.positions[k] /= count_[k];
        a.valid |= 1u << i;
      } else {
        a.positions[k].setConstant(std::nan(""));
      }
    }
    return a;
  }

  // ---- registration
  // ----------------------------------------------------------------------------------------------------
  /// One registration pose: the averaged frame while the master held q.
  void add_registration_pose(const ot::MarkerFrame& avg, const Q& q) {
    const int k = poses_++;
    if (k >= Scenario::kRegistrationPoses) return;
    reg_tracker_.col(k) = avg.positions[0];
    reg_base_.col(k) = coopkin::forward_kinematics(master_, q) * Vec3(marker_body().col(0));
    if (avg.has(0)) reg_seen_ |= 1u << k;
  }
  /// Fit base_T_tracker to the registration poses. The RMS fit error [m], or -1 when the marker was seen at fewer
  /// than 3 poses or they were collinear.
  double register_tracker() {
    const auto fit =
        coopkin::register_tracker<double, Scenario::kRegistrationPoses>(reg_tracker_, reg_base_, reg_seen_);
    base_T_tracker_ = fit.pose;
    registered_ = fit.ok();
    return fit.ok() ? fit.rms_error : -1.0;
  }

  /// Tool poses from a frame (or an average), in the registered base frame.
  ToolPoses measure(const ot::MarkerFrame& f) const {
    ToolPoses m;
    if (!registered_) return m;
    Eigen::Matrix<double, 3, 4> mb, ms;
    std::uint32_t vb = 0, vs = 0;
    for (int i = 0; i < 4; ++i) {
      mb.col(i) = base_T_tracker_ * f.positions[static_cast<std::size_t>(i)];
      ms.col(i) = base_T_tracker_ * f.positions[static_cast<std::size_t>(4 + i)];
      if (f.has(i)) vb |= 1u << i;
      if (f.has(4 + i)) vs |= 1u << i;
    }
    if (f.has(0)) m.master_marker = mb.col(0);
    if (f.has(4)) m.slave_marker = ms.col(0);
    const auto fb = coopkin::body_pose_from_markers<double, 4>(marker_body(), mb, vb);
    const auto fs = coopkin::body_pose_from_markers<double, 4>(marker_body(), ms, vs);
    if (!fb.ok() || !fs.ok()) return m;
    m.ok = true;
    m.bolt = fb.pose;
    m.nut = fs.pose;
    m.misalignment = coopkin::axis_misalignment(m.bolt, m.nut).offset;
    return m;
  }

  /// Stage 3's calibration update: the slave base for which the commanded (qm, qs) close the chain exactly with the
  /// grasp (the adjustment moved the master away from the nominal closed chain).
  static Pose3 calibrated_slave_base(const coopkin::CooperativePair<double, 6, 6>& pair, const Q& qm, const Q& qs,
                                     const coopkin::Grasp<double>& g) {
    return coopkin::forward_kinematics(pair.master(), qm) * g.pose() *
           coopkin::forward_kinematics(pair.slave(), qs).inverse();
  }

  // ---- the closed-loop feed (beyond the paper)
  // ------------------------------------------------------------------------
  void reset_correction() { correction_.setZero(); }
  /// The master's joint correction [rad], added to the plan's command.
  const Q& correction() const { return correction_; }
  /// A new frame with both tools measured: an RMRC step (eqs 14-15) of feed_gain times the measured misalignment
  /// error, its translation bounded by feed_max_step and its rotation by feed_max_step / 0.05 m per frame, at the
  /// master's commanded joints q. Returns false when the step was not usable (the correction is kept).
  bool correct(const ToolPoses& m, const Q& q) {
    if (!m.ok || !last_new_) return true;
    Vec6 e = s_.feed_gain * misalignment_error(m.bolt, m.nut);
    const double np = e.head<3>().norm(), nr = e.tail<3>().norm(), rot_max = s_.feed_max_step / 0.05;
    if (np > s_.feed_max_step) e.head<3>() *= s_.feed_max_step / np;
    if (nr > rot_max) e.tail<3>() *= rot_max / nr;
    coopkin::RmrcOptions<double> ro;
    ro.max_joint_step = s_.rmrc_max_joint_step;
    const auto step = coopkin::rmrc_step(master_, Q(q + correction_), e, ro);
    if (!step.ok()) return false;
    correction_ += step.q_next - (q + correction_);
    ++corrections_;
    return true;
  }
  long corrections() const { return corrections_; }

 private:
  void accumulate(const ot::MarkerFrame& f) {
    ++frames_;
    sum_.count = f.count;
    sum_.frame_number = f.frame_number;
    sum_.timestamp = f.timestamp;
    for (int i = 0; i < f.count; ++i) {
      if (!f.has(i)) continue;
      const auto k = static_cast<std::size_t>(i);
      if (count_[k] == 0) sum_.positions[k].setZero();
      sum_.positions[k] += f.positions[k];
      ++count_[k];
    }
  }

  coopkin::Chain<double, 6> master_;
  const Scenario& s_;
  bool have_frame_ = false, last_new_ = false, averaging_ = false, registered_ = false;
  std::uint32_t last_frame_ = 0;
  ot::MarkerFrame sum_{};
  std::array<int, ot::kMaxMarkers> count_{};
  int frames_ = 0, poses_ = 0;
  Vec3 off_sum_ = Vec3::Zero();
  double off_sq_ = 0;
  int off_n_ = 0;
  Eigen::Matrix<double, 3, Scenario::kRegistrationPoses> reg_tracker_ =
      Eigen::Matrix<double, 3, Scenario::kRegistrationPoses>::Zero();
  Eigen::Matrix<double, 3, Scenario::kRegistrationPoses> reg_base_ =
      Eigen::Matrix<double, 3, Scenario::kRegistrationPoses>::Zero();
  std::uint32_t reg_seen_ = 0;
  Pose3 base_T_tracker_ = Pose3::Identity();
  Q correction_ = Q::Zero();
  long corrections_ = 0;
};

}  // namespace bolt_nut
