// SPDX-License-Identifier: BSD-3-Clause
// Built with -fno-exceptions -fno-rtti: the umbrella header and every solve compile and run without them.
// Plain main (GoogleTest itself needs exceptions); prints a closing "N passed, N failed" line.
#include <cstdio>

#include "coopkin/coopkin.hpp"
#include "coopkin/models/powercube.hpp"

namespace {
int passed = 0, failed = 0;
void check(bool c, const char* what) {
  if (c) {
    ++passed;
  } else {
    ++failed;
    std::printf("FAILED: %s\n", what);
  }
}

template <typename S>
void run() {
  using namespace coopkin;
  const auto pair = models::powercube_cell<S>();
  Eigen::Matrix<S, 6, 1> qm, qs, qd;
  qm << S(0.1), S(0.3), S(-0.8), S(0.2), S(0.9), S(0.1);
  qs << S(-0.2), S(0.4), S(-0.9), S(0.3), S(0.7), S(0.2);
  qd.setConstant(S(0.1));
  Grasp<S> g;
  g.r = Eigen::Matrix<S, 3, 1>(0, 0, S(0.05));
  check(forward_kinematics(pair.master(), qm).translation().allFinite(), "forward_kinematics");
  check(pose_and_jacobian(pair.master(), qm).jacobian.allFinite(), "pose_and_jacobian");
  check(jacobian_dot_times_qdot(pair.master(), qm, qd).allFinite(), "jacobian_dot_times_qdot");
  const auto ik = slave_position(pair, qm, g, qs);
  check(ik.status == Status::ok || ik.status == Status::unreachable, "slave_position status");
  const Pose<S> T = forward_kinematics(pair.slave(), qs);
  check(inverse_kinematics(pair.slave(), T, Eigen::Matrix<S, 6, 1>(qs + qd)).ok(), "inverse_kinematics");
  check(slave_velocity(pair, qm, qd, qs, g).ok(), "slave_velocity");
  check(slave_acceleration(pair, qm, qd, qd, qs, qd, g).ok(), "slave_acceleration");
  check(constraint_residual(pair, qm, qs, g).allFinite(), "constraint_residual");
  qs(0) = S(0) / S(0);
  check(slave_velocity(pair, qm, qd, qs, g).status == Status::non_finite_input, "non-finite input");
}
}  // namespace

int main() {
  run<double>();
  run<float>();
  std::printf("no_exceptions: %d passed, %d failed\n", passed, failed);
  return failed == 0 ? 0 : 1;
}
