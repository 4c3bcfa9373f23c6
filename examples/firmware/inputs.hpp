// SPDX-License-Identifier: BSD-3-Clause
// Fixed inputs shared by the firmware (float, on the target) and its host-side check (double).
#pragma once

#include "coopkin/coopkin.hpp"

namespace fw {

template <typename S>
struct Inputs {
  Eigen::Matrix<S, 6, 1> qm, qs, qdm, qddm, qds, err;
  coopkin::Grasp<S> grasp;
  coopkin::Pose<S> ik_target;
  // The hard paths of the worst-case tick (docs/firmware.md): the slave 1 mrad from its wrist singularity (damped,
  // the SVD), a master 50 times faster with the limits held (the task scaled), and the symmetric solve's command.
  Eigen::Matrix<S, 6, 1> qs_wrist, qdm_fast, qddm_fast;
  coopkin::Grasp<S> grasp_wrist;
  coopkin::DualTaskMotion<S> dual_command, dual_command_wrist;
  coopkin::DualTaskOptions<S> dual_options, dual_options_wrist;
  Inputs() {
    qm << S(-0.613556), S(1.82229), S(-1.12872), S(0.833694), S(-0.890901), S(-0.605725);
    qs << S(0.329947), S(1.29054), S(-0.588701), S(-0.487702), S(-0.763439), S(0.365961);
    qdm << S(0.05), S(-0.02), S(0.03), S(0.0), S(0.01), S(0.0);
    qddm << S(0.1), S(0.05), S(-0.1), S(0.02), S(0.0), S(-0.05);
    qds << S(-0.08), S(0.03), S(0.01), S(0.2), S(-0.01), S(-3.2);
    err << S(0.004), S(-0.003), S(0.002), S(0.01), S(-0.02), S(0.015);
    grasp.r = Eigen::Matrix<S, 3, 1>(S(0), S(0), S(0.05));
    grasp.r_dot = Eigen::Matrix<S, 3, 1>(S(0), S(0), S(-0.001));
    grasp.theta = S(0.3);
    grasp.theta_dot = S(-3.14159265);
    ik_target = coopkin::forward_kinematics(coopkin::models::powercube6<S>(), qs);
    const auto cell = coopkin::models::powercube_cell<S>();
    qs_wrist = qs;
    qs_wrist(4) = S(0.001);
    qdm_fast = S(50) * qdm;
    qddm_fast = S(50) * qddm;
    grasp_wrist = coopkin::closing_grasp(cell, coopkin::ArmState(qm), coopkin::ArmState(qs_wrist));
    grasp_wrist.r_dot = grasp.r_dot;
    grasp_wrist.theta_dot = grasp.theta_dot;
    auto dual = [&](const Eigen::Matrix<S, 6, 1>& q_slave, coopkin::DualTaskMotion<S>& command,
                    coopkin::DualTaskOptions<S>& options) {
      const coopkin::Pose<S> T2 = coopkin::forward_kinematics(cell.master(), qm);
      const coopkin::Pose<S> T1 = cell.slave_base() * coopkin::forward_kinematics(cell.slave(), q_slave);
      options.alignment = (T2.linear().transpose() * T1.linear()).transpose();
      command = coopkin::dual_task_motion(cell, coopkin::ArmState(qm, qdm), coopkin::ArmState(q_slave, qds), options);
      command.absolute.twist << S(0.05), S(-0.02), S(0.03), S(0.1), S(0.0), S(-0.1);
    };
    dual(qs, dual_command, dual_options);
    dual(qs_wrist, dual_command_wrist, dual_options_wrist);
  }
};

/// The four solves the firmware runs, in one place so the host computes exactly the same thing.
template <typename S>
struct Results {
  Eigen::Matrix<S, 6, 1> qdot, qddot, q_ik, dq;
  int status[4];
};

template <typename S>
Results<S> solve(const coopkin::CooperativePair<S, 6, 6>& cell, const Inputs<S>& in) {
  Results<S> r;
  const auto v = coopkin::slave_velocity(cell, coopkin::ArmState(in.qm, in.qdm), coopkin::ArmState(in.qs), in.grasp);
  const auto a = coopkin::slave_acceleration(cell, coopkin::ArmState(in.qm, in.qdm, in.qddm),
                                             coopkin::ArmState(in.qs, in.qds), in.grasp);
  const auto k = coopkin::models::powercube_ik_nearest(cell.slave(), in.ik_target,
                                                       Eigen::Matrix<S, 6, 1>(in.qs.array() + S(0.05)));
  const auto s = coopkin::rmrc_step(cell.master(), in.qm, in.err);
  r.qdot = v.qdot;
  r.qddot = a.qddot;
  r.q_ik = k.q;
  r.dq = s.dq;
  r.status[0] = int(v.status);
  r.status[1] = int(a.status);
  r.status[2] = int(k.status);
  r.status[3] = int(s.status);
  return r;
}

}  // namespace fw
