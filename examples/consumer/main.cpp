// A user's program: solves one slave velocity for the PowerCube cell and checks it closes the chain; copies a
// run-time-sized chain into a fixed-size one with to_fixed<N> (coopkin/fixed.hpp: Eigen only, no urdfdom).
#include <cstdio>

#include <coopkin/coopkin.hpp>
#include <coopkin/models/powercube.hpp>

int main() {
  const auto cell = coopkin::models::powercube_cell<double>();
  Eigen::Matrix<double, 6, 1> qm, seed, qd;
  qm << -0.613556, 1.82229, -1.12872, 0.833694, -0.890901, -0.605725;
  seed << 0.2, 1.2, -1.5, 0.0, 0.3, 0.0;
  qd << 0.05, -0.02, 0.03, 0.0, 0.01, 0.0;
  coopkin::Graspd g;
  g.r = Eigen::Vector3d(0, 0, 0.05);
  const auto qs = coopkin::slave_position(cell, coopkin::ArmState(qm), coopkin::ArmState(seed), g);
  const auto v = coopkin::slave_velocity(cell, coopkin::ArmState(qm, qd), coopkin::ArmState(qs.q), g);
  std::printf("consumer: coopkin %d.%d.%d, slave IK %s, slave_velocity %s\n", COOPKIN_VERSION_MAJOR,
              COOPKIN_VERSION_MINOR, COOPKIN_VERSION_PATCH, coopkin::to_string(qs.status),
              coopkin::to_string(v.status));
  const auto& master = cell.master();
  const coopkin::ChainXd dynamic({master.joints().begin(), master.joints().end()}, master.tool());
  coopkin::Chaind<6> fixed;
  const bool copied = coopkin::to_fixed<6>(dynamic, fixed) &&
                      forward_kinematics(fixed, qm).isApprox(forward_kinematics(master, qm), 1e-15);
  std::printf("consumer: to_fixed<6> of a ChainXd %s\n", copied ? "ok" : "FAILED");
  return qs.ok() && v.ok() && copied ? 0 : 1;
}
