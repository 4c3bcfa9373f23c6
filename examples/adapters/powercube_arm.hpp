// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file powercube_arm.hpp
/// A PowerCube arm driver over any CanBus (can_bus.hpp): N modules with consecutive ids, streamed with one
/// FSTEP_ACK per module per control period (how IPA's driver streams them); HOME, and GetExtended of the actual
/// positions and the state words to start from where the modules are. write(q) sends the commands; read()
/// reports what the modules answered, and nothing else: the joint positions are the ones decoded from the
/// acknowledgements (the position each module had when it received the command), every acknowledgement is checked
/// (identifier, length, echoed command and motion id), and a module that did not answer or answered NOT_OK (error,
/// halted, not homed, beyond a soft limit) is named.
///
/// Several arms share one bus: their replies arrive interleaved, so one call, receive_replies(bus, timeout, arms...),
/// takes frames off the bus and hands each to the arm whose module sent it.

#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "can_bus.hpp"
#include "powercube_can.hpp"

namespace coopkin {
namespace adapters {
namespace powercube {

/// What one arm's modules answered to the last write(), home(), request_positions() or request_state().
template <int N>
struct ArmReading {
  Eigen::Matrix<double, N, 1> q{Eigen::Matrix<double, N, 1>::Constant(std::nan(""))};  ///< [rad], NaN when missing
  std::array<std::uint32_t, N> state{};  ///< CubeState of each module (request_state()), 0 otherwise
  std::uint32_t answered{0};             ///< bit i: module i (0-based in the arm) sent a well-formed acknowledgement
  std::uint32_t not_ok{0};               ///< bit i: its short state said NOT_OK (error, halted or not homed)
  std::uint32_t malformed{0};  ///< bit i: a reply of module i failed decoding (wrong length, command or motion)
  std::uint32_t commanded{0};  ///< bit i: a command was sent to module i
  /// Every commanded module answered, well formed and OK.
  bool ok() const noexcept { return commanded != 0 && answered == commanded && not_ok == 0 && malformed == 0; }
  /// "", or what went wrong, naming the modules by CAN id (first_id + i).
  std::string message(int first_id) const {
    std::string m;
    auto list = [&](const char* what, std::uint32_t bits) {
      if (!bits) return;
      m += m.empty() ? "" : "; ";
      m += what;
      for (int i = 0; i < N; ++i)
        if (bits & (1u << i)) m += " " + std::to_string(first_id + i);
    };
    list("no reply from module", commanded & ~answered & ~malformed);
    list("malformed reply from module", malformed);
    list("module error (NOT_OK) on module", not_ok);
    return m;
  }
};

template <int N>
class PowerCubeArm {
  static_assert(N >= 1 && N <= 31, "a PowerCube bus addresses modules 1..31");

 public:
  using Joints = Eigen::Matrix<double, N, 1>;
  /// Modules first_id .. first_id + N - 1 on `bus`. valid() is false when they do not fit in 1..31.
  PowerCubeArm(CanBus& bus, int first_id) : bus_(&bus), first_(first_id) {}
  bool valid() const noexcept { return valid_module_id(first_) && valid_module_id(first_ + N - 1); }
  int first_id() const noexcept { return first_; }

  /// HOME to every module; the acknowledgements are checked by receive_replies / reading() as for write().
  /// False when a frame could not be sent (bus.error() says why).
  bool home() {
    begin(Expect::home);
    bool sent = valid();
    for (int i = 0; i < N && sent; ++i) sent = mark_sent(i, bus_->send(encode_command(first_ + i, Command::home)));
    return sent;
  }
  /// One FSTEP_ACK per module: move to q [rad] within period_ms. False when q is not finite, period_ms is not in
  /// 1..65535, or a frame could not be sent (bus.error() says why); then nothing more is sent this period.
  bool write(const Joints& q, int period_ms) {
    begin(Expect::fstep);
    if (!valid() || !q.allFinite() || period_ms < 1 || period_ms > 65535) return false;
    bool sent = true;
    for (int i = 0; i < N && sent; ++i)
      sent = mark_sent(i, bus_->send(encode_fstep(first_ + i, float(q(i)), std::uint16_t(period_ms))));
    return sent;
  }
  /// GetExtended ActPos to every module: read() then holds the positions they report [rad]. False when a frame could
  /// not be sent (bus.error() says why).
  bool request_positions() { return request(Expect::position, Param::act_pos); }
  /// GetExtended CubeState to every module: read().state holds their state words (state_home_ok, state_motion, ...).
  bool request_state() { return request(Expect::state, Param::cube_state); }
  /// Offer a received frame: true when it is a reply of one of this arm's modules (it is then decoded and checked).
  bool accept(const CanFrame& f) {
    const int id = reply_module(f);
    if (id < first_ || id >= first_ + N) return false;
    const int i = id - first_;
    const std::uint32_t bit = 1u << i;
    if (!(reading_.commanded & bit) || (reading_.answered & bit)) {  // unasked or a duplicate: not ours to use
      ++stray_;
      return true;
    }
    if (expect_ == Expect::position || expect_ == Expect::state) {
      float v = 0;
      std::uint32_t u = 0;
      const DecodeError e = expect_ == Expect::position ? decode_get_float(f, id, Param::act_pos, v)
                                                        : decode_get_u32(f, id, Param::cube_state, u);
      if (e != DecodeError::none || !std::isfinite(v)) {
        reading_.malformed |= bit;
        return true;
      }
      reading_.answered |= bit;
      if (expect_ == Expect::position) reading_.q(i) = double(v);
      reading_.state[static_cast<std::size_t>(i)] = u;
      if (u & (state_error | state_halted)) reading_.not_ok |= bit;
      return true;
    }
    if (expect_ == Expect::home) {
      if (decode_command_ack(f, id, Command::home) == DecodeError::none)
        reading_.answered |= bit;
      else
        reading_.malformed |= bit;
      return true;
    }
    MotionAck ack;
    if (decode_motion_ack(f, id, Motion::fstep_ack, ack) != DecodeError::none || !std::isfinite(ack.position)) {
      reading_.malformed |= bit;
      return true;
    }
    reading_.answered |= bit;
    reading_.malformed &= ~bit;
    reading_.q(i) = double(ack.position);
    if (ack.short_state & short_not_ok) reading_.not_ok |= bit;
    return true;
  }
  /// Every commanded module answered (well formed or not).
  bool complete() const noexcept { return (reading_.answered | reading_.malformed) == reading_.commanded; }
  /// The answers to the last write() or home().
  const ArmReading<N>& read() const noexcept { return reading_; }
  /// Replies that were not asked for, or came twice (counted, not used).
  long stray() const noexcept { return stray_; }

 private:
  enum class Expect { home, fstep, position, state };
  bool request(Expect e, Param p) {
    begin(e);
    bool sent = valid();
    for (int i = 0; i < N && sent; ++i) sent = mark_sent(i, bus_->send(encode_get(first_ + i, p)));
    return sent;
  }
  void begin(Expect e) {
    expect_ = e;
    reading_ = ArmReading<N>{};
  }
  bool mark_sent(int i, bool sent) {
    if (sent) reading_.commanded |= 1u << i;
    return sent;
  }
  CanBus* bus_;
  int first_;
  Expect expect_{Expect::fstep};
  ArmReading<N> reading_{};
  long stray_{0};
};

namespace detail {
inline bool all_complete() { return true; }
template <typename A, typename... R>
bool all_complete(const A& a, const R&... r) {
  return a.complete() && all_complete(r...);
}
inline bool offer(const CanFrame&) { return false; }
template <typename A, typename... R>
bool offer(const CanFrame& f, A& a, R&... r) {
  return a.accept(f) || offer(f, r...);
}
}  // namespace detail

/// Result of receive_replies.
struct ReceiveReport {
  bool complete{false};  ///< every arm's commanded modules answered before the timeout
  long foreign{0};       ///< frames that belonged to none of the arms (another node's traffic)
  std::string error;     ///< a transport failure (the bus's error()), empty on success or timeout
};

/// Take frames off `bus` and hand each to the arm whose module sent it, until every arm has all its answers or
/// timeout_ms has passed (a bounded wait: at most timeout_ms of wall-clock time, and at most max_frames frames
/// are taken, so a babbling node cannot keep the loop running).
template <typename... Arms>
ReceiveReport receive_replies(CanBus& bus, int timeout_ms, Arms&... arms) {
  ReceiveReport r;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms > 0 ? timeout_ms : 0);
  constexpr int max_frames = 31 * 4;
  for (int n = 0; n < max_frames && !detail::all_complete(arms...); ++n) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    CanFrame f;
    if (!bus.receive(f, left.count() > 0 ? int(left.count()) : 0)) {
      r.error = bus.error();
      break;
    }
    if (!detail::offer(f, arms...)) ++r.foreign;
  }
  r.complete = detail::all_complete(arms...);
  return r;
}

}  // namespace powercube
}  // namespace adapters
}  // namespace coopkin
