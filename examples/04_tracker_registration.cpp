// SPDX-License-Identifier: BSD-3-Clause
// 04: the optical feedback's two fits. (1) Registration: the master carries a marker 33, -34, -4 mm off its tool
// point (the paper's offset) to 6 joint configurations; the tracker sees it in its own frame, the model gives it in
// the master base O2, and register_tracker fits O2_T_tracker to the 6 point pairs (Kabsch). (2) Tool pose: a
// 4-marker body on the tool is seen by the tracker, mapped into O2 with that registration, and
// body_pose_from_markers fits O2_T_tool. Every tracker reading carries 0.1 mm of noise (fixed seed).
#include <cmath>
#include <cstdio>
#include <random>

#include "coopkin/coopkin.hpp"
#include "coopkin/models/powercube.hpp"

int main() {
  using namespace coopkin;
  const auto arm = models::powercube6<double>();
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 1e-4);  // [m] per coordinate
  const auto seen = [&](const Eigen::Vector3d& p) {   // a tracker reading of the point p (tracker coordinates)
    Eigen::Vector3d reading = p;
    for (int i = 0; i < 3; ++i) reading(i) += noise(rng);  // x, y, z in this order on every compiler
    return reading;
  };

  // Where the tracker really is (unknown to the controller): 1.5 m away, looking back at the cell.
  Pose<double> truth = Pose<double>::Identity();
  truth.linear() =
      (Eigen::AngleAxisd(2.6, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX())).matrix();
  truth.translation() = Eigen::Vector3d(1.2, 0.5, 0.8);  // O2_T_tracker

  // (1) Registration from 6 touched poses.
  const Eigen::Vector3d marker(0.033, -0.034, -0.004);  // in the tool frame [m]
  Eigen::Matrix<double, 6, 1> home;
  home << -0.61, 1.82, -1.13, 0.83, -0.89, -0.61;
  Eigen::Matrix<double, 3, 6> in_base, in_tracker;
  for (int k = 0; k < 6; ++k) {
    const Eigen::Matrix<double, 6, 1> q = home + (k % 2 ? -0.5 : 0.5) * Eigen::Matrix<double, 6, 1>::Unit(k);
    in_base.col(k) = marker_position(forward_kinematics(arm, q), marker);
    in_tracker.col(k) = seen(truth.inverse() * Eigen::Vector3d(in_base.col(k)));
  }
  const auto reg = register_tracker(in_tracker, in_base);
  // Its error where it is used, at the tool point (at the tracker origin, 1.5 m off, the angle error is magnified).
  const Eigen::Vector3d p_home = forward_kinematics(arm, home).translation();
  const double reg_dp = (reg.pose * (truth.inverse() * p_home) - p_home).norm();
  const double reg_dphi = Eigen::AngleAxisd(reg.pose.linear() * truth.linear().transpose()).angle();
  std::printf("register_tracker: %s, %d points, RMS fit %.3f mm; error at the tool %.3f mm, %.4f deg\n",
              to_string(reg.status), reg.points_used, reg.rms_error * 1e3, reg_dp * 1e3, reg_dphi * 180 / pi<double>);
  if (!reg.ok()) return 1;

  // (2) The tool pose at home from 4 markers on the tool body (tool frame coordinates [m]).
  Eigen::Matrix<double, 3, 4> body;
  body << 0.033, -0.020, 0.010, 0.000,  //
      -0.034, 0.030, 0.020, -0.030,     //
      -0.004, 0.010, 0.040, 0.020;
  const Pose<double> tool = forward_kinematics(arm, home);  // the truth: what the tracker looks at
  Eigen::Matrix<double, 3, 4> measured;                     // the markers, tracker readings mapped into O2
  for (int i = 0; i < 4; ++i)
    measured.col(i) = reg.pose * seen(truth.inverse() * (tool * Eigen::Vector3d(body.col(i))));
  const auto fit = body_pose_from_markers(body, measured);
  const double tool_dp = (fit.pose.translation() - tool.translation()).norm();
  const double tool_dphi = Eigen::AngleAxisd(fit.pose.linear() * tool.linear().transpose()).angle();
  std::printf("body_pose_from_markers: %s, %d markers, RMS fit %.3f mm; tool error %.3f mm, %.3f deg\n",
              to_string(fit.status), fit.points_used, fit.rms_error * 1e3, tool_dp * 1e3, tool_dphi * 180 / pi<double>);
  if (!fit.ok()) return 1;

  // Checks, against the 0.1 mm noise: the registration within 1 mm (at the tool) and 0.2 deg, the tool pose within
  // 1 mm and 1 deg (4 markers a few cm apart: the angle is the weak part), each RMS fit below 0.5 mm.
  const bool ok = reg_dp < 1e-3 && reg_dphi < 0.2 * pi<double> / 180 && tool_dp < 1e-3 &&
                  tool_dphi < pi<double> / 180 && reg.rms_error < 5e-4 && fit.rms_error < 5e-4;
  std::printf("%s\n", ok ? "within bounds" : "OUT OF BOUNDS");
  return ok ? 0 : 1;
}
