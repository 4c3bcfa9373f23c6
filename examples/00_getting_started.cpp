// SPDX-License-Identifier: BSD-3-Clause
// The first program of docs/getting_started.md (kept identical to it; built and run by the test suite).
#include <cstdio>
#include <string>

#include <coopkin/coopkin.hpp>
#include <coopkin/models/powercube.hpp>
#include <coopkin/models/powercube_ik.hpp>

namespace {
std::string fmt(const Eigen::Matrix<double, 6, 1>& v) {
  std::string s;
  char buf[32];
  for (int i = 0; i < 6; ++i) {
    std::snprintf(buf, sizeof buf, i ? ", %.4f" : "%.4f", v(i));
    s += buf;
  }
  return s;
}
}  // namespace

int main() {
  using namespace coopkin;
  const auto cell = models::powercube_cell<double>();  // master base O2 = reference, slave base O1
  Eigen::Matrix<double, 6, 1> q_master, qdot_master = Eigen::Matrix<double, 6, 1>::Constant(0.1);
  q_master << -0.61, 1.82, -1.13, 0.83, -0.89, -0.61;
  Graspd grasp;                           // slave tool T1 in master tool T2
  grasp.r = Eigen::Vector3d(0, 0, 0.05);  // 5 cm along the bolt axis z_T2
  grasp.theta_dot = 3.14;                 // nut spinning about z_T2 [rad/s]

  // Slave position closing the chain (eqs 5-7), closed form, nearest to a reference configuration.
  const ArmState master(q_master, qdot_master);  // every call on a pair takes one state per arm
  const auto ik = models::powercube_ik_nearest(cell.slave(), slave_target(cell, master, grasp),
                                               Eigen::Matrix<double, 6, 1>::Zero().eval());
  if (!ik.ok()) return 1;  // ik.status says why (to_string(ik.status))
  // Slave joint velocities that keep it closed (eq 11).
  const auto v = slave_velocity(cell, master, ArmState(ik.q), grasp);
  if (!v.ok()) return 1;  // singular, or a limit flagged: never NaN
  // v.qdot: slave joint rates [rad/s]; v.limits (joints over a limit), v.diagnostics.min_singular_value
  std::printf("slave qdot = [%s] rad/s, status %s\n", fmt(v.qdot).c_str(), to_string(v.status));
  return 0;
}
