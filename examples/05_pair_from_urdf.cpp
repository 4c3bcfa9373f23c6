// SPDX-License-Identifier: BSD-3-Clause
// 05: two arms from URDF files (coopkin/urdf.hpp, target coopkin::urdf). The master (default: a UR5e-like 6R)
// holds the bolt with its tool axis pointing along -x of its base; the slave (default: an iiwa14-like 7R) stands
// 1.2 m away and holds the nut 50 mm along that axis. load_urdf gives run-time-sized chains (ChainXd), so the pair
// is CooperativePair<double, Dynamic, Dynamic>; slave_position closes the chain (eqs 5-7) and slave_velocity keeps
// it closed while the master moves (eq 11; a 7-joint slave gets the minimum-norm solution).
// Usage: 05_pair_from_urdf MASTER.urdf SLAVE.urdf [master_base master_tip slave_base slave_tip]
#include <cstdio>
#include <string>

#include "coopkin/coopkin.hpp"
#include "coopkin/urdf.hpp"

int main(int argc, char** argv) {
  using namespace coopkin;
  if (argc != 3 && argc != 7) {
    std::printf("usage: %s MASTER.urdf SLAVE.urdf [master_base master_tip slave_base slave_tip]\n", argv[0]);
    return 1;
  }
  const auto arg = [&](int i, const char* fallback) { return std::string(argc == 7 ? argv[i] : fallback); };
  ChainXd master, slave;
  try {  // the loader throws UrdfError, naming the file, the element and the reason; the solves below never throw
    master = load_urdf(argv[1], arg(3, "base_link"), arg(4, "flange"));
    slave = load_urdf(argv[2], arg(5, "link_0"), arg(6, "flange"));
  } catch (const UrdfError& e) {
    std::printf("load_urdf: %s\n", e.what());
    return 1;
  }
  std::printf("master: %d joints (%s), slave: %d joints (%s)\n", master.size(), argv[1], slave.size(), argv[2]);

  // The cell: slave base O1 1.2 m along -x and 0.13 m along -y of the master base O2, axes parallel.
  Pose<double> slave_base = Pose<double>::Identity();
  slave_base.translation() = Eigen::Vector3d(-1.2, -0.1333, 0);
  const CooperativePair<double, Eigen::Dynamic, Eigen::Dynamic> pair(master, slave, slave_base);
  if (!pair.valid() || master.size() != 6 || slave.size() < 6) {
    std::printf("the pair is not valid (this example expects a 6-joint master and a slave with >= 6 joints)\n");
    return 1;
  }

  // Master joints, master joint rates and the slave seed are chosen for the default arms (other URDFs load, but
  // may answer with a status other than ok for them).
  Eigen::VectorXd q_master(6), qdot_master(6), seed = Eigen::VectorXd::Zero(slave.size());
  q_master << 0.0, -1.5708, 1.5708, 0.0, 1.5708, 0.0;  // UR5e: tool at (-0.49, -0.13, 0.49) m, z along -x
  qdot_master << 0.05, -0.02, 0.03, 0.0, 0.01, 0.0;
  Graspd grasp;
  grasp.r = Eigen::Vector3d(0, 0, 0.05);
  grasp.theta_dot = 3.14159265358979;                                  // the nut spins at pi rad/s about the bolt axis
  if (slave.size() == 7) seed << 0.0, 0.5, 0.0, -1.5, 0.0, -0.5, 0.0;  // iiwa: elbow up, bent towards the nut

  // Slave joints closing the chain (generic IK from the seed), then eq 11.
  const auto ik = slave_position(pair, ArmState(q_master), ArmState(seed), grasp);
  std::printf("slave_position: %s after %d iterations, residual %.2e\n", to_string(ik.status),
              ik.diagnostics.iterations, ik.diagnostics.residual_norm);
  if (!ik.ok()) return 1;
  const auto v = slave_velocity(pair, ArmState(q_master, qdot_master), ArmState(ik.q), grasp);
  std::printf("slave_velocity: %s (sigma_min >= %.3f, damping %.3g, limits %s)\n", to_string(v.status),
              v.diagnostics.min_singular_value, v.diagnostics.damping, to_string(v.limits.kinds()));
  std::printf("q_slave    [rad]  :");
  for (int i = 0; i < slave.size(); ++i) std::printf(" %+8.4f", ik.q(i));
  std::printf("\nqdot_slave [rad/s]:");
  for (int i = 0; i < slave.size(); ++i) std::printf(" %+8.4f", v.qdot(i));
  const double residual = constraint_residual(pair, ArmState(q_master), ArmState(ik.q), grasp).norm();
  std::printf("\nclosed-chain residual: %.2e\n", residual);
  return v.ok() && residual < 1e-6 ? 0 : 1;
}
