// SPDX-License-Identifier: BSD-3-Clause
// The compile-time probe (benchmarks/compile_time/run): the file a ROS 2 user writes first. One cell description
// with both arms, its pair loaded at run time (Eigen::Dynamic), one slave_rates and one dual_task_rates call.
#include <cstdio>

#include <coopkin/coopkin.hpp>
#include <coopkin/urdf.hpp>

int main(int argc, char** argv) {
  if (argc < 2) return 2;
  const coopkin::UrdfModel cell = coopkin::load_urdf_model(argv[1]);
  const auto pair = cell.pair({"left_base_link", "left_flange"}, {"right_link_0", "right_flange"});
  const Eigen::Index nm = pair.master().size(), ns = pair.slave().size();
  const coopkin::ArmState<double, Eigen::Dynamic> master(nm), slave(ns);
  const coopkin::Grasp<double> grasp = coopkin::closing_grasp(pair, master, slave);
  const auto rates = coopkin::slave_rates(pair, master, slave, grasp);
  coopkin::DualTaskOptions<double> options;
  const coopkin::DualTaskMotion<double> command = coopkin::dual_task_motion(pair, master, slave, options);
  const auto both = coopkin::dual_task_rates(pair, master, slave, command, options);
  std::printf("slave_rates %s, dual_task_rates %s\n", coopkin::to_string(rates.status),
              coopkin::to_string(both.status));
  return 0;
}
