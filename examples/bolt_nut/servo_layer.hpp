// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file servo_layer.hpp
/// The servo layer (paper Section 3): both arms' twelve PowerCube modules on one CAN bus, streamed with one FSTEP_ACK
/// per module per control period. It knows the bus only through the CanBus interface, so the same code runs on the
/// simulated bus and on SocketCAN (--can). Joint positions come from the decoded acknowledgements; a module that does
/// not answer, answers malformed or reports NOT_OK stops the program with its CAN id named. Before the first move the
/// layer homes the modules, waits until they are homed and still, and reads where they are.

#include <bitset>
#include <chrono>
#include <string>
#include <thread>

#include "../adapters/powercube_arm.hpp"
#include "scenario.hpp"
#include "text.hpp"

namespace bolt_nut {

namespace pc = coopkin::adapters::powercube;

class ServoLayer {
 public:
  static constexpr int kMasterFirstId = 1, kSlaveFirstId = 7;

  ServoLayer(pc::CanBus& bus, const Scenario& s)
      : bus_(bus),
        master_(bus, kMasterFirstId),
        slave_(bus, kSlaveFirstId),
        period_ms_(s.period_ms),
        timeout_ms_(s.reply_timeout_ms) {}

  /// HOME every module and check every acknowledgement; then poll the state words (every 10 ms when `paced`, at
  /// most max_polls times) until every module is homed and still, and read the actual positions, where the first
  /// move starts.
  bool start(bool paced, int max_polls) {
    if (!master_.home() || !slave_.home()) return fail("sending HOME: " + bus_.error());
    if (!collect("HOME")) return false;
    for (int k = 0;; ++k) {
      if (!master_.request_state() || !slave_.request_state()) return fail("sending GET CubeState: " + bus_.error());
      if (!collect("GET CubeState")) return false;
      if (ready(master_.read()) && ready(slave_.read())) break;
      if (k + 1 >= max_polls) return fail(fmt("the modules were not homed and still after %.0f state polls", k + 1.0));
      if (paced) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (!master_.request_positions() || !slave_.request_positions()) return fail("sending GET ActPos: " + bus_.error());
    return collect("GET ActPos");
  }
  /// Command both arms for the end of this period [rad].
  bool write(const Q& qm, const Q& qs) {
    // A reply that came after the last read's timeout must not pass for an answer to this period's commands.
    pc::CanFrame late;
    for (int k = 0; k < 64 && bus_.receive(late, 0); ++k) ++late_;
    frames_ += 12;
    if (!master_.write(qm, period_ms_) || !slave_.write(qs, period_ms_))
      return fail(!qm.allFinite() || !qs.allFinite() ? std::string("a joint command is not finite")
                                                     : "sending FSTEP_ACK: " + bus_.error());
    return true;
  }
  /// Wait for the twelve acknowledgements of write() and decode the joint positions they carry.
  bool read() { return collect("FSTEP_ACK"); }

  /// Joint positions the modules reported in their last acknowledgements [rad].
  const Q& master_q() const { return qm_; }
  const Q& slave_q() const { return qs_; }
  /// Replies that arrived after their period's read had timed out (drained before the next write, not used).
  long late_replies() const { return late_; }
  /// Frames sent and received by the servo layer.
  long frames() const { return frames_; }
  const std::string& error() const { return error_; }

 private:
  static bool ready(const pc::ArmReading<6>& r) {
    for (std::uint32_t st : r.state)
      if (!(st & pc::state_home_ok) || (st & pc::state_motion)) return false;
    return true;
  }
  bool collect(const char* what) {
    const auto r = pc::receive_replies(bus_, timeout_ms_, master_, slave_);
    const auto& m = master_.read();
    const auto& s = slave_.read();
    frames_ +=
        long(std::bitset<32>(m.answered | m.malformed).count() + std::bitset<32>(s.answered | s.malformed).count());
    if (!r.error.empty()) return fail(std::string(what) + ": CAN bus: " + r.error);
    if (!m.ok() || !s.ok()) {
      std::string t = m.message(kMasterFirstId);
      const std::string ts = s.message(kSlaveFirstId);
      t += (t.empty() || ts.empty() ? "" : "; ") + ts;
      return fail(std::string(what) + ": " + t);
    }
    if (m.q.allFinite()) qm_ = m.q;  // HOME and CubeState replies carry no position
    if (s.q.allFinite()) qs_ = s.q;
    return true;
  }
  bool fail(const std::string& e) {
    if (error_.empty()) error_ = e;
    return false;
  }

  pc::CanBus& bus_;
  pc::PowerCubeArm<6> master_, slave_;
  int period_ms_, timeout_ms_;
  Q qm_ = Q::Constant(std::nan("")), qs_ = Q::Constant(std::nan(""));
  long frames_ = 0, late_ = 0;
  std::string error_;
};

}  // namespace bolt_nut
