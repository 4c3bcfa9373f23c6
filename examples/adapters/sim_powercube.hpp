// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file sim_powercube.hpp
/// A simulated CAN bus with simulated PowerCube modules, for tests and the bolt-nut example. Each module answers
/// the frames of powercube_can.hpp as the protocol table says: set -> [cmd][param][0x64], get -> [0x0A][param][value],
/// extended motion -> [0x0B][motion][position][short state][dio]. Motion obeys the module's limits: FRAMP/FSTEP
/// targets outside [min_pos, max_pos] are refused (BEYOND_SOFT + ERROR), speeds are limited to max_vel and
/// accelerations to max_acc; a halted or un-homed module refuses motion until reset/home. FRAMP is point to point
/// (accelerate, cruise at target_vel, brake); FSTEP streams: it moves at (target - pos) / time, acceleration
/// limited, so a host that sends one FSTEP per control period gets a continuous motion (how IPA's driver uses it).

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "can_bus.hpp"
#include "powercube_can.hpp"

namespace coopkin {
namespace adapters {
namespace powercube {

class SimulatedModule {
 public:
  SimulatedModule(int id, float min_pos, float max_pos, float max_vel, float max_acc, float initial_pos = 0.0f)
      : id_(id), min_pos_(min_pos), max_pos_(max_pos), max_vel_(max_vel), max_acc_(max_acc), pos_(initial_pos) {}

  int id() const noexcept { return id_; }
  float position() const noexcept { return pos_; }
  float velocity() const noexcept { return vel_; }
  std::uint32_t state() const noexcept { return state_; }
  /// Frames addressed to this module that it refused as malformed (see handle()).
  long rejected_frames() const noexcept { return rejected_; }

  /// Handle one host frame addressed to this module (or broadcast); append replies. A frame for this module that is
  /// malformed is refused without a reply or any effect and counted in rejected_frames(): dlc > 8, dlc shorter than
  /// the command needs (required_dlc: a truncated FSTEP of dlc 6-7 lacks its time and is not run as a ramp), or a
  /// GetExtended identifier carrying another command. (The protocol sources do not say what a real module answers
  /// to a short frame; the simulator ignores it, as CAN modules do with frames they cannot parse.)
  void handle(const CanFrame& f, std::vector<CanFrame>& replies) {
    const bool broadcast = f.id == kBroadcast;
    const bool get = f.id == kGetBase + std::uint32_t(id_);
    const bool command = f.id == kCommandBase + std::uint32_t(id_);
    if (!broadcast && !get && !command) return;  // not for this module
    if (f.dlc > 8 || f.dlc < required_dlc(f)) {
      ++rejected_;
      return;
    }
    const auto cmd = static_cast<Command>(f.data[0]);
    if (broadcast) {
      if (cmd == Command::halt) halt();
      if (cmd == Command::reset) reset();
      return;
    }
    if (get) {
      if (cmd != Command::get_extended) {
        ++rejected_;
        return;
      }
      replies.push_back(get_reply(static_cast<Param>(f.data[1])));
      return;
    }
    switch (cmd) {
      case Command::reset:
        reset();
        replies.push_back(simple_ack(f.data[0]));
        return;
      case Command::home:  // the simulated encoder is absolute: homing keeps the position
        state_ |= state_home_ok;
        vel_ = 0.0f;
        mode_ = Mode::idle;
        replies.push_back(simple_ack(f.data[0]));
        return;
      case Command::halt:
        halt();
        replies.push_back(simple_ack(f.data[0]));
        return;
      case Command::set_extended:
        set_param(static_cast<Param>(f.data[1]), get_f32(f.data + 2));
        replies.push_back(set_ack(f.data[0], f.data[1]));
        return;
      case Command::set_motion:
        motion(f, replies);
        return;
      default:
        return;
    }
  }

  /// Advance the module's motion by dt seconds (trapezoidal ramps under max_vel / max_acc).
  void step(float dt) noexcept {
    if (mode_ == Mode::velocity) {
      const float dv = target_vel_ - vel_;
      const float lim = max_acc_ * dt;
      vel_ += dv > lim ? lim : (dv < -lim ? -lim : dv);
      pos_ += vel_ * dt;
      if (pos_ < min_pos_ || pos_ > max_pos_) {
        pos_ = pos_ < min_pos_ ? min_pos_ : max_pos_;
        vel_ = 0.0f;
        mode_ = Mode::idle;
        state_ |= state_beyond_soft | state_error;
      }
    } else if (mode_ == Mode::step) {
      const float remaining = step_time_ > dt ? step_time_ : dt;
      float vdes = (target_pos_ - pos_) / remaining;
      // never faster than the speed from which the module can still stop at the target
      const float vcap = std::fmin(max_vel_, std::sqrt(2.0f * max_acc_ * std::fabs(target_pos_ - pos_)));
      vdes = vdes > vcap ? vcap : (vdes < -vcap ? -vcap : vdes);
      const float dv = vdes - vel_;
      const float lim = max_acc_ * dt;
      vel_ += dv > lim ? lim : (dv < -lim ? -lim : dv);
      pos_ += vel_ * dt;
      step_time_ -= dt;
      if (step_time_ <= 0.0f) {
        step_time_ = 0.0f;
        if (std::fabs(target_pos_ - pos_) < 1e-7f) mode_ = Mode::idle;
      }
    } else if (mode_ == Mode::ramp) {
      const float d = target_pos_ - pos_;
      // Braking distance at the current speed: decelerate when it reaches the remaining distance.
      const float vmax = std::sqrt(2.0f * max_acc_ * std::fabs(d));
      float vdes = d > 0 ? std::fmin(ramp_vel_, vmax) : -std::fmin(ramp_vel_, vmax);
      const float dv = vdes - vel_;
      const float lim = max_acc_ * dt;
      vel_ += dv > lim ? lim : (dv < -lim ? -lim : dv);
      pos_ += vel_ * dt;
      if (std::fabs(target_pos_ - pos_) < 1e-6f || (d > 0) != (target_pos_ - pos_ > 0)) {
        pos_ = target_pos_;
        vel_ = 0.0f;
        mode_ = Mode::idle;
      }
    }
    if (mode_ == Mode::idle) {
      state_ &= ~std::uint32_t(state_motion);
      state_ |= state_ramp_end;
    } else {
      state_ |= state_motion;
      state_ &= ~std::uint32_t(state_ramp_end);
    }
  }

 private:
  enum class Mode { idle, ramp, step, velocity };

  void reset() noexcept {
    state_ &= ~std::uint32_t(state_error | state_halted | state_beyond_soft);
    vel_ = 0.0f;
    mode_ = Mode::idle;
  }
  void halt() noexcept {
    state_ |= state_halted;
    vel_ = 0.0f;
    mode_ = Mode::idle;
  }
  bool may_move() const noexcept { return (state_ & state_home_ok) && !(state_ & (state_halted | state_error)); }
  std::uint8_t short_state() const noexcept {
    std::uint8_t s = 0;
    if ((state_ & state_error) || !(state_ & state_home_ok) || (state_ & state_halted)) s |= short_not_ok;
    if (state_ & state_motion) s |= short_motion;
    if (state_ & state_ramp_end) s |= short_ramp_end;
    return s;
  }
  CanFrame simple_ack(std::uint8_t cmd) const noexcept {
    CanFrame r;
    r.id = kAckBase + std::uint32_t(id_);
    r.dlc = 2;
    r.data[0] = cmd;
    r.data[1] = kSetAck;
    return r;
  }
  CanFrame set_ack(std::uint8_t cmd, std::uint8_t param) const noexcept {
    CanFrame r;
    r.id = kAckBase + std::uint32_t(id_);
    r.dlc = 3;
    r.data[0] = cmd;
    r.data[1] = param;
    r.data[2] = kSetAck;
    return r;
  }
  CanFrame get_reply(Param p) const noexcept {
    CanFrame r;
    r.id = kAckBase + std::uint32_t(id_);
    r.dlc = 6;
    r.data[0] = static_cast<std::uint8_t>(Command::get_extended);
    r.data[1] = static_cast<std::uint8_t>(p);
    switch (p) {
      case Param::cube_state:
        put_u32(r.data + 2, state_);
        break;
      case Param::act_pos:
        put_f32(r.data + 2, pos_);
        break;
      case Param::act_vel:
        put_f32(r.data + 2, vel_);
        break;
      case Param::min_pos:
      case Param::def_min_pos:
        put_f32(r.data + 2, min_pos_);
        break;
      case Param::max_pos:
      case Param::def_max_pos:
        put_f32(r.data + 2, max_pos_);
        break;
      case Param::max_vel:
      case Param::def_max_vel:
        put_f32(r.data + 2, max_vel_);
        break;
      case Param::max_acc:
      case Param::def_max_acc:
        put_f32(r.data + 2, max_acc_);
        break;
      case Param::target_vel:
        put_f32(r.data + 2, ramp_vel_);
        break;
      default:
        put_u32(r.data + 2, 0);
        break;
    }
    return r;
  }
  void set_param(Param p, float v) noexcept {
    switch (p) {
      case Param::min_pos:
        min_pos_ = v;
        break;
      case Param::max_pos:
        max_pos_ = v;
        break;
      case Param::max_vel:
        max_vel_ = std::fabs(v);
        break;
      case Param::max_acc:
        max_acc_ = std::fabs(v);
        break;
      case Param::target_vel:
        ramp_vel_ = std::fmin(std::fabs(v), max_vel_);
        break;
      case Param::target_acc:
        break;
      default:
        break;
    }
  }
  void motion(const CanFrame& f, std::vector<CanFrame>& replies) {  // handle() checked dlc >= required_dlc(f)
    const auto m = static_cast<Motion>(f.data[1]);
    const float v = get_f32(f.data + 2);
    const bool ext = m == Motion::framp_ack || m == Motion::fstep_ack || m == Motion::fvel_ack;
    if (may_move()) {
      if (m == Motion::framp || m == Motion::framp_ack || m == Motion::fstep || m == Motion::fstep_ack) {
        if (v < min_pos_ || v > max_pos_ || !std::isfinite(v)) {
          state_ |= state_beyond_soft | state_error;
          mode_ = Mode::idle;
          vel_ = 0.0f;
        } else {
          target_pos_ = v;
          if (m == Motion::fstep || m == Motion::fstep_ack) {
            mode_ = Mode::step;
            step_time_ = float(get_u16(f.data + 6)) * 1e-3f;
          } else {
            mode_ = Mode::ramp;
            if (ramp_vel_ <= 0.0f) ramp_vel_ = max_vel_;
          }
        }
      } else if (m == Motion::fvel || m == Motion::fvel_ack) {
        target_vel_ = std::isfinite(v) ? (v > max_vel_ ? max_vel_ : (v < -max_vel_ ? -max_vel_ : v)) : 0.0f;
        mode_ = Mode::velocity;
      }
    }
    if (ext) {
      CanFrame r;
      r.id = kAckBase + std::uint32_t(id_);
      r.dlc = 8;
      r.data[0] = static_cast<std::uint8_t>(Command::set_motion);
      r.data[1] = f.data[1];
      put_f32(r.data + 2, pos_);
      r.data[6] = short_state();
      r.data[7] = 0;
      replies.push_back(r);
    } else {
      replies.push_back(set_ack(f.data[0], f.data[1]));
    }
  }

  int id_;
  float min_pos_, max_pos_, max_vel_, max_acc_;
  float pos_{0}, vel_{0}, target_pos_{0}, target_vel_{0}, ramp_vel_{0}, step_time_{0};
  std::uint32_t state_{0};
  Mode mode_{Mode::idle};
  long rejected_{0};
};

/// A bus with simulated modules: send() delivers a frame to every module (as CAN does) and queues their replies;
/// receive() pops the oldest reply (at once: the timeout is not waited for, a reply that is not queued never comes).
/// step() advances all modules. Counts frames for bus-load estimates. Once its buffers have grown to a control
/// period's traffic (the first period), sending and receiving allocate nothing: the queue is a vector emptied
/// whenever it has been read to its end, not a deque that allocates as it moves.
class SimulatedBus : public CanBus {
 public:
  using CanBus::send;
  void add(const SimulatedModule& m) { modules_.push_back(m); }
  SimulatedModule* module(int id) {
    for (auto& m : modules_)
      if (m.id() == id) return &m;
    return nullptr;
  }
  /// Deliver f to every module, as it is (a malformed frame too: the modules refuse it, see
  /// SimulatedModule::handle and rejected_frames()). Always true.
  bool send(const CanFrame& f) override {
    error_.clear();
    ++sent_;
    if (head_ == queue_.size()) queue_.clear(), head_ = 0;  // read to its end: start again at the front
    for (auto& m : modules_) m.handle(f, queue_);
    return true;
  }
  bool receive(CanFrame& f, int /*timeout_ms*/) override {
    error_.clear();
    if (head_ == queue_.size()) return false;
    f = queue_[head_++];
    ++received_;
    return true;
  }
  void step(float dt) {
    for (auto& m : modules_) m.step(dt);
  }
  long frames_sent() const noexcept { return sent_; }
  long frames_received() const noexcept { return received_; }
  /// Malformed frames the modules refused (sum of SimulatedModule::rejected_frames()).
  long rejected_frames() const noexcept {
    long n = 0;
    for (const auto& m : modules_) n += m.rejected_frames();
    return n;
  }

 private:
  std::vector<SimulatedModule> modules_;
  std::vector<CanFrame> queue_;  ///< replies; queue_[head_] is the oldest not yet received
  std::size_t head_{0};
  long sent_{0}, received_{0};
};

}  // namespace powercube
}  // namespace adapters
}  // namespace coopkin
