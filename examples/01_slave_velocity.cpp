// SPDX-License-Identifier: BSD-3-Clause
// 01: the smallest cooperative solve. Two PowerCube 6R arms face each other (the paper's cell); the master holds
// a bolt, the slave a nut 50 mm in front of it. The master moves; the slave joint velocities that keep the closed
// chain closed come from eq 11 (slave_velocity), and the nut spins at theta_dot while it does.
#include <cstdio>

#include "coopkin/coopkin.hpp"
#include "coopkin/models/powercube.hpp"

int main() {
  using namespace coopkin;
  const auto cell = models::powercube_cell<double>();

  // Master joints (tool at (0.10, 0.40, 0.45) m, bolt axis = tool z along +y), and the grasp: the nut 50 mm along
  // the bolt axis, spinning at pi rad/s.
  Eigen::Matrix<double, 6, 1> q_master;
  q_master << -0.613556, 1.82229, -1.12872, 0.833694, -0.890901, -0.605725;
  Graspd grasp;
  grasp.r = Eigen::Vector3d(0, 0, 0.05);
  grasp.theta_dot = 3.14159265358979;

  // Slave joints that close the chain (eqs 5-6, generic IK from a rough seed).
  Eigen::Matrix<double, 6, 1> seed;
  seed << 0.2, 1.2, -1.5, 0.0, 0.3, 0.0;
  const auto slave = slave_position(cell, ArmState(q_master), ArmState(seed), grasp);
  std::printf("slave IK: %s after %d iterations, residual %.2e\n", to_string(slave.status),
              slave.diagnostics.iterations, slave.diagnostics.residual_norm);
  if (!slave.ok()) return 1;

  // The master moves; eq 11 gives the slave.
  Eigen::Matrix<double, 6, 1> qdot_master;
  qdot_master << 0.05, -0.02, 0.03, 0.0, 0.01, 0.0;
  const auto v = slave_velocity(cell, ArmState(q_master, qdot_master), ArmState(slave.q), grasp);
  std::printf("slave_velocity: %s (sigma_min >= %.3f, damping %.3g)\n", to_string(v.status),
              v.diagnostics.min_singular_value, v.diagnostics.damping);
  std::printf("q_slave    [rad]  :");
  for (int i = 0; i < 6; ++i) std::printf(" %+8.4f", slave.q(i));
  std::printf("\nqdot_slave [rad/s]:");
  for (int i = 0; i < 6; ++i) std::printf(" %+8.4f", v.qdot(i));
  std::printf("\nclosed-chain residual: %.2e\n",
              constraint_residual(cell, ArmState(q_master), ArmState(slave.q), grasp).norm());
  return v.ok() ? 0 : 1;
}
