// SPDX-License-Identifier: BSD-3-Clause
// 02: the position-and-pose adjustment layer (eqs 14-15). The master PowerCube is commanded to the joints its plan
// gives for a desired tool pose, but the real arm is mounted slightly off its model (a few mm and half a degree),
// so the tracker measures the tool somewhere else. Each iteration measures the pose, forms the error dX
// (pose_error: position difference and rotation vector, eq 14) and lets rmrc_step turn it into a joint step
// (dq = J^-1 dX, eq 15), with the model's Jacobian: the mount error makes that Jacobian a little wrong, and the
// loop still converges because it measures again after every step.
#include <cstdio>

#include "coopkin/coopkin.hpp"
#include "coopkin/models/powercube.hpp"

int main() {
  using namespace coopkin;
  const auto arm = models::powercube6<double>();  // the model the controller knows (base frame O2)

  // The plan: joints whose model pose is the desired tool pose (tool at (0.10, 0.40, 0.45) m).
  Eigen::Matrix<double, 6, 1> q;
  q << -0.613556, 1.82229, -1.12872, 0.833694, -0.890901, -0.605725;
  const Pose<double> desired = forward_kinematics(arm, q);

  // The real arm, which only the simulated tracker sees: its base sits (2, -1.5, 3) mm and 0.5 deg off the model.
  Pose<double> mount_error = Pose<double>::Identity();
  mount_error.linear() = Eigen::AngleAxisd(0.5 * pi<double> / 180, Eigen::Vector3d(1, 1, 0).normalized()).matrix();
  mount_error.translation() = Eigen::Vector3d(0.002, -0.0015, 0.003);
  // (At the tool that is about 8 mm and 0.5 deg: the rotation about the base origin adds its lever arm.)
  const auto measure = [&](const Eigen::Matrix<double, 6, 1>& q_cmd) {
    return Pose<double>(mount_error * forward_kinematics(arm, q_cmd));  // tool pose in O2, as the tracker sees it
  };

  // Measure -> error -> step, as the paper's L3 loop; default options: full Newton step (gain 1), at most
  // 0.05 rad per joint per step, joint limits clamped.
  const double tolerance = 1e-6;  // [m] and [rad]
  const int max_iterations = 10;
  const RmrcOptions<double> options;
  double position_error = 0, rotation_error = 0;
  int it = 0;
  for (;; ++it) {
    const Vector6<double> e = pose_error(measure(q), desired);  // [dp; dphi] in O2, eq 14
    position_error = e.head<3>().norm();
    rotation_error = e.tail<3>().norm();
    std::printf("iteration %d: |dp| = %.3e m, |dphi| = %.3e rad\n", it, position_error, rotation_error);
    if ((position_error < tolerance && rotation_error < tolerance) || it == max_iterations) break;
    const auto step = rmrc_step(arm, q, e, options);  // eq 15, damped near singularities
    if (!step.ok()) {
      std::printf("rmrc_step: %s (step scale %.3g)\n", to_string(step.status), step.step_scale);
      return 1;
    }
    q = step.q_next;
  }

  std::printf("q [rad]:");
  for (int i = 0; i < 6; ++i) std::printf(" %+8.5f", q(i));
  std::printf("\n%s after %d steps (bound %d)\n", position_error < tolerance ? "converged" : "NOT converged", it,
              max_iterations);
  return position_error < tolerance && rotation_error < tolerance ? 0 : 1;
}
