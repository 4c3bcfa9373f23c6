// SPDX-License-Identifier: BSD-3-Clause
// Bare-metal Cortex-M4F program: a plain copy of include/coopkin, the PowerCube pair in float, and the real-time
// solves (slave_velocity, slave_acceleration, slave_rates, the closed-form IK, rmrc_step) on fixed inputs, and the hard
// paths of the worst-case tick (slave_rates on the SVD and with the limits held, dual_task_rates on the SVD, relative
// first and with the limits held). Results are
// printed over ARM semihosting as IEEE-754 bit patterns (exact, no printf/float formatting code on the target), then
// the program exits with its status through SYS_EXIT_EXTENDED. Each solve also runs REPEAT times between two
// markers, so a QEMU instruction trace can count instructions per solve.
#include <cstdint>
#include <cstring>

#include "inputs.hpp"

#ifndef REPEAT
#define REPEAT 10
#endif

extern "C" int semihost(int op, const void* arg);

namespace {

void put(const char* s) { semihost(0x04, s); }  // SYS_WRITE0

void put_hex(std::uint32_t v) {
  char b[10];
  for (int i = 0; i < 8; ++i) {
    const unsigned d = (v >> (28 - 4 * i)) & 0xFu;
    b[i] = char(d < 10 ? '0' + d : 'a' + d - 10);
  }
  b[8] = ' ';
  b[9] = 0;
  put(b);
}

void put_vec(const char* name, const Eigen::Matrix<float, 6, 1>& v) {
  put(name);
  put(" ");
  for (int i = 0; i < 6; ++i) {
    std::uint32_t u;
    const float f = v(i);
    std::memcpy(&u, &f, 4);
    put_hex(u);
  }
  put("\n");
}

volatile float g_sink;

}  // namespace

extern "C" int fw_main() {
  const auto cell = coopkin::models::powercube_cell<float>();
  const fw::Inputs<float> in;
  const fw::Results<float> r = fw::solve(cell, in);
  put("coopkin firmware: PowerCube pair, float\n");
  put_vec("qdot", r.qdot);
  put_vec("qddot", r.qddot);
  put_vec("q_ik", r.q_ik);
  put_vec("dq", r.dq);
  put("status ");
  for (int s : r.status) put_hex(std::uint32_t(s));
  put("\n");
  // The hard paths of the worst-case tick (docs/firmware.md, "The worst-case tick"), each checked to take its path:
  // the SVD (damped or singular), the task scaled with the limits held.
  coopkin::CooperationOptions<float> hold;
  hold.hold_limits = true;
  coopkin::DualTaskOptions<float> first = in.dual_options_wrist, dual_hold = in.dual_options_wrist;
  first.priority = coopkin::DualTaskPriority::relative_first;
  dual_hold.hold_limits = true;
  coopkin::DualTaskMotion<float> dual_fast = in.dual_command_wrist;  // fast enough to break both arms' speed limits
  dual_fast.absolute.twist *= 40.0f;
  const coopkin::ArmState<float, 6> m0(in.qm, in.qdm, in.qddm), m_fast(in.qm, in.qdm_fast, in.qddm_fast),
      s0(in.qs, in.qds), s_wrist(in.qs_wrist, in.qds);
  const auto held = coopkin::slave_rates(cell, m_fast, s_wrist, in.grasp_wrist, hold);
  const auto dual_held = coopkin::dual_task_rates(cell, m0, s_wrist, dual_fast, dual_hold);
  const int hard[6] = {
      int(coopkin::slave_rates(cell, m0, s_wrist, in.grasp_wrist).status),
      int(held.status),
      int(coopkin::dual_task_rates(cell, m0, s0, in.dual_command, in.dual_options).status),
      int(coopkin::dual_task_rates(cell, m0, s_wrist, in.dual_command_wrist, in.dual_options_wrist).status),
      int(coopkin::dual_task_rates(cell, m0, s_wrist, in.dual_command_wrist, first).status),
      int(dual_held.status)};
  put("hard ");
  for (int s : hard) put_hex(std::uint32_t(s));
  put("\n");
  const auto svd = [](int s) { return s == int(coopkin::Status::damped) || s == int(coopkin::Status::singular); };
  const bool hard_ok = svd(hard[0]) && svd(hard[1]) && held.diagnostics.task_scale < 1.0f &&
                       hard[2] == int(coopkin::Status::ok) && svd(hard[3]) && svd(hard[4]) && svd(hard[5]) &&
                       dual_held.diagnostics.task_scale < 1.0f;
  // Instruction-count sections: REPEAT calls of each solve between markers.
  put("mark slave_velocity\n");
  for (int i = 0; i < REPEAT; ++i)
    g_sink =
        coopkin::slave_velocity(cell, coopkin::ArmState(in.qm, in.qdm), coopkin::ArmState(in.qs), in.grasp).qdot(0);
  put("mark slave_acceleration\n");
  for (int i = 0; i < REPEAT; ++i)
    g_sink = coopkin::slave_acceleration(cell, coopkin::ArmState(in.qm, in.qdm, in.qddm),
                                         coopkin::ArmState(in.qs, in.qds), in.grasp)
                 .qddot(0);
  put("mark slave_rates\n");
  {
    const coopkin::ArmState<float, 6> master(in.qm, in.qdm, in.qddm), slave(in.qs, in.qds);
    for (int i = 0; i < REPEAT; ++i) g_sink = coopkin::slave_rates(cell, master, slave, in.grasp).qddot(0);
  }
  put("mark powercube_ik\n");
  for (int i = 0; i < REPEAT; ++i)
    g_sink = coopkin::models::powercube_ik_nearest(cell.slave(), in.ik_target, in.qs).q(0);
  put("mark rmrc_step\n");
  for (int i = 0; i < REPEAT; ++i) g_sink = coopkin::rmrc_step(cell.master(), in.qm, in.err).dq(0);
  // The hard paths of the worst-case tick.
  put("mark slave_rates_svd\n");
  for (int i = 0; i < REPEAT; ++i) g_sink = coopkin::slave_rates(cell, m0, s_wrist, in.grasp_wrist).qddot(0);
  put("mark slave_rates_hold_scaled_svd\n");
  for (int i = 0; i < REPEAT; ++i) g_sink = coopkin::slave_rates(cell, m_fast, s_wrist, in.grasp_wrist, hold).qddot(0);
  put("mark dual_task_rates\n");
  for (int i = 0; i < REPEAT; ++i)
    g_sink = coopkin::dual_task_rates(cell, m0, s0, in.dual_command, in.dual_options).slave.qddot(0);
  put("mark dual_task_rates_svd\n");
  for (int i = 0; i < REPEAT; ++i)
    g_sink = coopkin::dual_task_rates(cell, m0, s_wrist, in.dual_command_wrist, in.dual_options_wrist).slave.qddot(0);
  put("mark dual_task_rates_relative_first_svd\n");
  for (int i = 0; i < REPEAT; ++i)
    g_sink = coopkin::dual_task_rates(cell, m0, s_wrist, in.dual_command_wrist, first).slave.qddot(0);
  put("mark dual_task_rates_hold_scaled_svd\n");
  for (int i = 0; i < REPEAT; ++i)
    g_sink = coopkin::dual_task_rates(cell, m0, s_wrist, dual_fast, dual_hold).slave.qddot(0);
  put("mark end\n");
  bool ok = true;
  for (int s : r.status) ok = ok && s <= int(coopkin::Status::damped);
  ok = ok && hard_ok;
  put(ok ? "firmware: done\n" : "firmware: a solve failed\n");
  return ok ? 0 : 1;
}
