// SPDX-License-Identifier: BSD-3-Clause
// The probe of benchmarks/dynamic_vs_fixed/run: one per-tick solve per binary (-DWHICH=0..7), fixed-size or
// through a solver object on run-time-sized copies of the same chains.
#include <coopkin/coopkin.hpp>
#include <coopkin/models/powercube.hpp>
#include <cstdio>
#include <cstdlib>
using namespace coopkin;
__attribute__((noinline)) double run_fixed(const Chain<double, 6>& c, const Eigen::Matrix<double, 6, 1>* q,
                                           const Vector6<double>* e, int n) {
  double s = 0;
  for (int i = 0; i < n; ++i) {
    s += rmrc_step(c, q[i & 15], e[i & 15]).dq(0);
  }
  return s;
}
__attribute__((noinline)) double run_dyn(RmrcSolver<double, -1>& solver, const Eigen::VectorXd* q,
                                         const Vector6<double>* e, int n) {
  double s = 0;
  for (int i = 0; i < n; ++i) {
    s += solver.step(q[i & 15], e[i & 15]).dq(0);
  }
  return s;
}
__attribute__((noinline)) double run_sr_fixed(const CooperativePair<double, 6, 6>& p, const ArmState<double, 6>* m,
                                              const ArmState<double, 6>* s, const Grasp<double>* g, int n) {
  double t = 0;
  for (int i = 0; i < n; ++i) {
    t += slave_rates(p, m[i & 15], s[i & 15], g[i & 15]).qdot(0);
  }
  return t;
}
__attribute__((noinline)) double run_sr_dyn(SlaveSolver<double, -1, -1>& solver, const ArmState<double, -1>* m,
                                            const ArmState<double, -1>* s, const Grasp<double>* g, int n) {
  double t = 0;
  for (int i = 0; i < n; ++i) {
    t += solver.rates(m[i & 15], s[i & 15], g[i & 15]).qdot(0);
  }
  return t;
}
__attribute__((noinline)) double run_ik_fixed(const Chain<double, 6>& c, const Eigen::Matrix<double, 6, 1>* seed,
                                              const Pose<double>* T, int n) {
  double t = 0;
  IkOptions<double> o;
  o.max_restarts = 0;
  for (int i = 0; i < n; ++i) {
    t += inverse_kinematics(c, seed[i & 15], T[i & 15], o).q(0);
  }
  return t;
}
__attribute__((noinline)) double run_ik_dyn(IkSolver<double, -1>& solver, const Eigen::VectorXd* seed,
                                            const Pose<double>* T, int n) {
  double t = 0;
  IkOptions<double> o;
  o.max_restarts = 0;
  for (int i = 0; i < n; ++i) {
    t += solver.solve(seed[i & 15], T[i & 15], o).q(0);
  }
  return t;
}
__attribute__((noinline)) double run_dt_fixed(const CooperativePair<double, 6, 6>& p, const ArmState<double, 6>* m,
                                              const ArmState<double, 6>* s, const DualTaskMotion<double>* c, int n) {
  double t = 0;
  for (int i = 0; i < n; ++i) {
    t += dual_task_rates(p, m[i & 15], s[i & 15], c[i & 15]).slave.qdot(0);
  }
  return t;
}
__attribute__((noinline)) double run_dt_dyn(DualTaskSolver<double, -1, -1>& solver, const ArmState<double, -1>* m,
                                            const ArmState<double, -1>* s, const DualTaskMotion<double>* c, int n) {
  double t = 0;
  for (int i = 0; i < n; ++i) {
    t += solver.rates(m[i & 15], s[i & 15], c[i & 15]).slave.qdot(0);
  }
  return t;
}
int main(int argc, char** argv) {
  const int which = argc > 1 ? std::atoi(argv[1]) : 0, n = argc > 2 ? std::atoi(argv[2]) : 1000;
  const auto cell = models::powercube_cell<double>();
  auto dynamic = [](const Chain<double, 6>& c) {
    std::vector<Joint<double>> j(c.joints().begin(), c.joints().end());
    return Chain<double, Eigen::Dynamic>(j, c.tool());
  };
  const CooperativePair<double, -1, -1> dyn(dynamic(cell.master()), dynamic(cell.slave()), cell.slave_base());
  Eigen::Matrix<double, 6, 1> q0;
  q0 << -0.61, 1.82, -1.13, 0.83, -0.89, -0.61;
  Eigen::Matrix<double, 6, 1> qs0;
  qs0 << 0.33, 1.29, -0.59, -0.49, -0.76, 0.37;
  Eigen::Matrix<double, 6, 1> q[16];
  Eigen::VectorXd qd[16];
  Vector6<double> e[16];
  ArmState<double, 6> m6[16], s6[16];
  ArmState<double, -1> md[16], sd[16];
  Grasp<double> g[16];
  for (int k = 0; k < 16; ++k) {
    q[k] = q0 + Eigen::Matrix<double, 6, 1>::Constant(0.01 * k);
    qd[k] = q[k];
    e[k] << 0.001 * k, -0.002, 0.001, 0.01, 0.0, -0.005 * k;
    m6[k] = ArmState<double, 6>(q[k], Eigen::Matrix<double, 6, 1>::Constant(0.1),
                                Eigen::Matrix<double, 6, 1>::Constant(0.05));
    s6[k] = ArmState<double, 6>(Eigen::Matrix<double, 6, 1>(qs0 + Eigen::Matrix<double, 6, 1>::Constant(0.01 * k)),
                                Eigen::Matrix<double, 6, 1>::Constant(0.02));
    md[k] = ArmState<double, -1>(m6[k].q, m6[k].qdot, m6[k].qddot);
    sd[k] = ArmState<double, -1>(s6[k].q, s6[k].qdot, s6[k].qddot);
    g[k] = closing_grasp(cell, m6[k], s6[k]);
  }
  RmrcSolver<double, -1> rs(dyn.master());
  SlaveSolver<double, -1, -1> ss(dyn);
  double r = 0;
  (void)which;
#if WHICH == 0
  r = run_fixed(cell.master(), q, e, n);
#elif WHICH == 1
  r = run_dyn(rs, qd, e, n);
#elif WHICH == 2
  r = run_sr_fixed(cell, m6, s6, g, n);
#elif WHICH == 3
  r = run_sr_dyn(ss, md, sd, g, n);
#elif WHICH == 4
  Pose<double> T[16];
  Eigen::Matrix<double, 6, 1> sdf[16];
  for (int k = 0; k < 16; ++k) {
    T[k] = forward_kinematics(cell.slave(), s6[k].q);
    sdf[k] = s6[k].q + Eigen::Matrix<double, 6, 1>::Constant(0.05);
  }
  r = run_ik_fixed(cell.slave(), sdf, T, n);
#elif WHICH == 6 || WHICH == 7
  DualTaskMotion<double> c[16];
  for (int k = 0; k < 16; ++k) c[k] = dual_task_motion(cell, m6[k], s6[k]);
#if WHICH == 6
  r = run_dt_fixed(cell, m6, s6, c, n);
#else
  DualTaskSolver<double, -1, -1> ds(dyn);
  r = run_dt_dyn(ds, md, sd, c, n);
#endif
#else
  Pose<double> T[16];
  Eigen::VectorXd sdd[16];
  IkSolver<double, -1> is(dyn.slave());
  for (int k = 0; k < 16; ++k) {
    T[k] = forward_kinematics(cell.slave(), s6[k].q);
    sdd[k] = s6[k].q + Eigen::Matrix<double, 6, 1>::Constant(0.05);
  }
  r = run_ik_dyn(is, sdd, T, n);
#endif
  (void)rs;
  (void)ss;
  std::printf("%g\n", r);
}
