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

  // Measure -> error -> step, as the paper's L3 loop (rmrc_loop): default step options (full Newton step, gain 1;
  // at most 0.05 rad per joint per step; joint limits clamped), stop at 1e-6 m and 1e-6 rad or after 10 steps.
  RmrcLoopOptions<double> options;
  options.position_tolerance = 1e-6;  // [m]
  options.rotation_tolerance = 1e-6;  // [rad]
  options.max_iterations = 10;
  const auto r = rmrc_loop(
      arm, q,
      [&](const Eigen::Matrix<double, 6, 1>& q_cmd) {
        return pose_error(measure(q_cmd), desired);  // [dp; dphi] in O2 after commanding q_cmd, eq 14
      },
      options);
  for (int k = 0; k < r.count; ++k)
    std::printf("measurement %d: |dp| = %.3e m, |dphi| = %.3e rad\n", k,
                r.history[static_cast<std::size_t>(k)].position_error,
                r.history[static_cast<std::size_t>(k)].rotation_error);
  std::printf("q [rad]:");
  for (int i = 0; i < 6; ++i) std::printf(" %+8.5f", r.q(i));
  std::printf("\nrmrc_loop: %s after %d steps (bound %d)\n", to_string(r.status), r.diagnostics.iterations,
              options.max_iterations);
  return r.status == Status::ok ? 0 : 1;
}
