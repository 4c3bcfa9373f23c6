// SPDX-License-Identifier: BSD-3-Clause
// The C++ side of tests/python/test_bitwise.py: reads a cell (URDF path, master base/tip, slave base/tip), the
// symmetric task's alignment C and N ticks of inputs as hexadecimal floats on stdin, answers with the C++ library's
// results (hexadecimal floats, exact) on stdout: forward_kinematics and jacobian of the master, SlaveSolver::rates and
// DualTaskSolver::rates (the allocation-free objects the Python module calls through), inverse_kinematics of the slave.
// The Python module must print the same bits.
#include <cstdio>
#include <string>

#include <coopkin/coopkin.hpp>
#include <coopkin/urdf.hpp>

using namespace coopkin;

namespace {
bool read(Eigen::VectorXd& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (std::scanf("%la", &v(i)) != 1) return false;
  return true;
}
void print(const char* tag, const Eigen::MatrixXd& m) {
  std::printf("%s", tag);
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) std::printf(" %a", m(r, c));
  std::printf("\n");
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 6) {
    std::fprintf(stderr, "usage: cpp_reference URDF MASTER_BASE MASTER_TIP SLAVE_BASE SLAVE_TIP < inputs\n");
    return 2;
  }
  const UrdfModel model = load_urdf_model(argv[1]);
  const auto pair = model.pair({argv[2], argv[3]}, {argv[4], argv[5]});
  const Eigen::Index nm = pair.master().size(), ns = pair.slave().size();
  SlaveSolver<double, Eigen::Dynamic, Eigen::Dynamic> slave_solver(pair);
  DualTaskSolver<double, Eigen::Dynamic, Eigen::Dynamic> dual_solver(pair);
  IkSolver<double, Eigen::Dynamic> ik(pair.slave());
  ArmState<double, Eigen::Dynamic> m(nm), s(ns);
  DualTaskOptions<double> dopt;
  // the alignment C of the symmetric task, row-major, first on stdin (the Python side computes it: a 3x3 product
  // in numpy and in Eigen may round differently, and the inputs must be the same bits)
  Eigen::VectorXd c(9);
  if (!read(c)) return 3;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) dopt.alignment(r, k) = c(3 * r + k);
  while (read(m.q) && read(m.qdot) && read(m.qddot) && read(s.q) && read(s.qdot)) {
    const Grasp<double> g = closing_grasp(pair, m, s);
    print("fk", forward_kinematics(pair.master(), m.q).matrix());
    print("jac", jacobian(pair.master(), m.q));
    const auto& r = slave_solver.rates(m, s, g);
    print("rates", (Eigen::MatrixXd(2, ns) << r.qdot.transpose(), r.qddot.transpose()).finished());
    std::printf("rates_status %d\n", static_cast<int>(r.status));
    const DualTaskMotion<double> cmd = dual_task_motion(pair, m, s, dopt);
    const auto& d = dual_solver.rates(m, s, cmd, dopt);
    print("dual", (Eigen::MatrixXd(1, nm + ns) << d.master.qdot.transpose(), d.slave.qdot.transpose()).finished());
    std::printf("dual_status %d\n", static_cast<int>(d.status));
    const Pose<double> T = forward_kinematics(pair.slave(), s.q);
    const Eigen::VectorXd seed = s.q + Eigen::VectorXd::Constant(ns, 0.05);
    const auto& k = ik.solve(seed, T);
    print("ik", k.q.transpose());
  }
  return 0;
}
