// coopkin from a ROS 2 package (no node): the slave joint velocity that keeps the PowerCube cell's closed chain
// while the master moves (eq 11), printed with its status. Exit status 0 only for an ok solve.
#include <cstdio>

#include <coopkin/coopkin.hpp>
#include <coopkin/models/powercube.hpp>

int main() {
  const auto cell = coopkin::models::powercube_cell<double>();
  Eigen::Matrix<double, 6, 1> qm, seed, qdot_m;
  qm << -0.613556, 1.82229, -1.12872, 0.833694, -0.890901, -0.605725;
  seed << 0.2, 1.2, -1.5, 0.0, 0.3, 0.0;
  qdot_m << 0.05, -0.02, 0.03, 0.0, 0.01, 0.0;
  coopkin::Graspd grasp;
  grasp.r = Eigen::Vector3d(0, 0, 0.05);
  const auto qs = coopkin::slave_position(cell, coopkin::ArmState(qm), coopkin::ArmState(seed), grasp);
  if (!qs.ok()) {
    std::printf("coopkin_ros2_consumer: slave_position %s\n", coopkin::to_string(qs.status));
    return 1;
  }
  const auto v = coopkin::slave_velocity(cell, coopkin::ArmState(qm, qdot_m), coopkin::ArmState(qs.q), grasp);
  std::printf("coopkin_ros2_consumer: coopkin %d.%d.%d, slave_velocity %s, qdot_s [rad/s] =", COOPKIN_VERSION_MAJOR,
              COOPKIN_VERSION_MINOR, COOPKIN_VERSION_PATCH, coopkin::to_string(v.status));
  for (int i = 0; i < 6; ++i) std::printf(" %.6f", v.qdot[i]);
  std::printf("\n");
  return v.ok() ? 0 : 1;
}
