// SPDX-License-Identifier: BSD-3-Clause
// Built with -fno-exceptions -fno-rtti: the umbrella header and every solve compile and run without them.
// Plain main (GoogleTest itself needs exceptions); prints a closing "N passed, N failed" line.
#include <cstdio>

#include "coopkin/coopkin.hpp"
#include "coopkin/models/powercube.hpp"
#include "coopkin/models/powercube_ik.hpp"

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
  qm << S(-0.613556), S(1.82229), S(-1.12872), S(0.833694), S(-0.890901), S(-0.605725);  // a reachable grasp
  qs << S(0.329947), S(1.29054), S(-0.588701), S(-0.487702), S(-0.763439), S(0.365961);
  qd.setConstant(S(0.02));  // slow enough for the slave's 1.3 rad/s^2 acceleration limits here
  Grasp<S> g;
  g.r = Eigen::Matrix<S, 3, 1>(0, 0, S(0.05));
  const auto closed = models::powercube_ik_nearest(pair.slave(), slave_target(pair, ArmState(qm), g), qs);
  check(closed.status == Status::ok, "powercube_ik_nearest");
  qs = closed.q;
  check(forward_kinematics(pair.master(), qm).translation().allFinite(), "forward_kinematics");
  check(pose_and_jacobian(pair.master(), qm).jacobian.allFinite(), "pose_and_jacobian");
  check(jacobian_dot_times_qdot(pair.master(), qm, qd).allFinite(), "jacobian_dot_times_qdot");
  const auto ik = slave_position(pair, ArmState(qm), ArmState(Eigen::Matrix<S, 6, 1>(qs + qd)), g);
  check(ik.status == Status::ok, "slave_position from a nearby seed");
  const Pose<S> T = forward_kinematics(pair.slave(), qs);
  check(inverse_kinematics(pair.slave(), Eigen::Matrix<S, 6, 1>(qs + qd), T).ok(), "inverse_kinematics");
  check(slave_velocity(pair, ArmState(qm, qd), ArmState(qs), g).ok(), "slave_velocity");
  const auto v = slave_velocity(pair, ArmState(qm, qd), ArmState(qs), g);
  const Eigen::Matrix<S, 6, 1> qdd = Eigen::Matrix<S, 6, 1>::Constant(S(0.01));  // within the 1.3 rad/s^2 limits
  check(slave_acceleration(pair, ArmState(qm, qd, qdd), ArmState(qs, v.qdot), g).ok(), "slave_acceleration");
  check(constraint_residual(pair, ArmState(qm), ArmState(qs), g).allFinite(), "constraint_residual");
  const auto ts = slave_time_scaling(pair, ArmState<S, 6>(qm, qd, qdd), ArmState(qs), g, S(0.5));
  check(usable(ts.status) && ts.max_scale > S(0) && ts.feasible, "slave_time_scaling");
  qs(0) = S(0) / S(0);
  check(slave_velocity(pair, ArmState(qm, qd), ArmState(qs), g).status == Status::non_finite_input, "non-finite input");
}
}  // namespace

int main() {
  run<double>();
  run<float>();
  std::printf("no_exceptions: %d passed, %d failed\n", passed, failed);
  return failed == 0 ? 0 : 1;
}
