// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file powercube_can.hpp
/// Frames of the PowerCube module protocol (Amtec/Schunk "M5", 11-bit CAN identifiers), encoders and decoders.
/// Facts and sources: the project's research/powercube.md section 2 (Schunk m5api ProtocolCommands.h, RobWork
/// PCubeProtocol.hpp, KTH powercube_defines.h).
///
/// Identifiers per module id n (1..31): 0x0E0+n host->module command/set/motion, 0x0C0+n host->module get,
/// 0x0A0+n module->host ack/reply, 0x060+n module->host state, 0x100 broadcast. Payload: byte0 command, byte1
/// parameter or motion id, then data; floats are IEEE-754 float32 little-endian (the drivers memcpy host order on
/// x86; these encoders write little-endian explicitly, so they are right on any host). Every decoder checks the
/// identifier, the data length (0..8, and long enough for what it reads) and the echoed command bytes; it never
/// reads past dlc. Every encoder for one module refuses module ids outside 1..31 (EncodeError::bad_module_id, no
/// frame): 0x0E0 + 32 is the broadcast 0x100.

#include <cstdint>
#include <cstring>

namespace coopkin {
namespace adapters {
namespace powercube {

struct CanFrame {
  std::uint32_t id{0};
  std::uint8_t dlc{0};
  std::uint8_t data[8]{};
};

constexpr std::uint32_t kCommandBase = 0x0E0, kGetBase = 0x0C0, kAckBase = 0x0A0, kStateBase = 0x060,
                        kBroadcast = 0x100;
constexpr int kMinModuleId = 1, kMaxModuleId = 31;

enum class Command : std::uint8_t {
  reset = 0x00,
  home = 0x01,
  halt = 0x02,
  toggle_home = 0x03,
  watchdog_refresh = 0x07,
  set_extended = 0x08,
  get_extended = 0x0A,
  set_motion = 0x0B,
  save_pos = 0x0E,
  start_move = 0x0F,
  save_params = 0x10,
};

enum class Motion : std::uint8_t {
  framp = 0x04,  ///< float target position
  fstep = 0x06,  ///< float target + uint16 time [ms]
  fvel = 0x07,   ///< float velocity [rad/s or m/s]
  fcur = 0x08,   ///< float current [A]
  framp_ack = 0x0E,
  fstep_ack = 0x10,
  fvel_ack = 0x11,
  fcur_ack = 0x12,
};

enum class Param : std::uint8_t {
  def_home_offset = 0x00,
  def_min_pos = 0x03,
  def_max_pos = 0x04,
  def_max_vel = 0x0A,
  def_max_acc = 0x0C,
  serial = 0x1A,
  version = 0x1D,
  cube_state = 0x27,
  config = 0x39,
  act_pos = 0x3C,
  delta_pos = 0x3F,
  act_vel = 0x41,
  min_pos = 0x45,
  max_pos = 0x46,
  max_vel = 0x48,
  max_acc = 0x4A,
  max_cur = 0x4C,
  cur = 0x4D,
  target_pos = 0x4E,
  target_vel = 0x4F,
  target_acc = 0x50,
  home_offset = 0x59,
};

/// CubeState bits (parameter 0x27).
enum StateBit : std::uint32_t {
  state_error = 1u << 0,
  state_home_ok = 1u << 1,
  state_halted = 1u << 2,
  state_powerfault = 1u << 3,
  state_tow_error = 1u << 4,
  state_comm_error = 1u << 5,
  state_brake_active = 1u << 9,
  state_cur_limit = 1u << 10,
  state_motion = 1u << 11,
  state_ramp_acc = 1u << 12,
  state_ramp_steady = 1u << 13,
  state_ramp_dec = 1u << 14,
  state_ramp_end = 1u << 15,
  state_in_progress = 1u << 16,
  state_full_buffer = 1u << 17,
  state_beyond_hard = 1u << 25,
  state_beyond_soft = 1u << 26,
};

/// Short state (byte 6 of an extended motion ack).
enum ShortStateBit : std::uint8_t {
  short_not_ok = 0x01,  ///< ERROR | !HOME_OK | HALTED
  short_swr = 0x02,
  short_sw1 = 0x04,
  short_sw2 = 0x08,
  short_motion = 0x10,
  short_ramp_end = 0x20,
  short_in_progress = 0x40,
  short_full_buffer = 0x80,
};

constexpr std::uint8_t kSetAck = 0x64;  ///< byte 2 of a "set" acknowledgement

enum class DecodeError : std::uint8_t {
  none = 0,
  wrong_id,       ///< not a reply of this module (or not a reply at all)
  bad_length,     ///< dlc > 8, or shorter than the fields read
  wrong_command,  ///< echoed command / parameter / motion id does not match
  not_acknowledged,
};

constexpr const char* to_string(DecodeError e) noexcept {
  switch (e) {
    case DecodeError::none:
      return "none";
    case DecodeError::wrong_id:
      return "wrong_id";
    case DecodeError::bad_length:
      return "bad_length";
    case DecodeError::wrong_command:
      return "wrong_command";
    case DecodeError::not_acknowledged:
      return "not_acknowledged";
  }
  return "unknown";
}

inline void put_f32(std::uint8_t* p, float v) noexcept {
  std::uint32_t u;
  std::memcpy(&u, &v, 4);
  p[0] = static_cast<std::uint8_t>(u);
  p[1] = static_cast<std::uint8_t>(u >> 8);
  p[2] = static_cast<std::uint8_t>(u >> 16);
  p[3] = static_cast<std::uint8_t>(u >> 24);
}
inline float get_f32(const std::uint8_t* p) noexcept {
  const std::uint32_t u =
      std::uint32_t(p[0]) | (std::uint32_t(p[1]) << 8) | (std::uint32_t(p[2]) << 16) | (std::uint32_t(p[3]) << 24);
  float v;
  std::memcpy(&v, &u, 4);
  return v;
}
inline void put_u32(std::uint8_t* p, std::uint32_t u) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(u >> (8 * i));
}
inline std::uint32_t get_u32(const std::uint8_t* p) noexcept {
  return std::uint32_t(p[0]) | (std::uint32_t(p[1]) << 8) | (std::uint32_t(p[2]) << 16) | (std::uint32_t(p[3]) << 24);
}
inline void put_u16(std::uint8_t* p, std::uint16_t u) noexcept {
  p[0] = static_cast<std::uint8_t>(u);
  p[1] = static_cast<std::uint8_t>(u >> 8);
}
inline std::uint16_t get_u16(const std::uint8_t* p) noexcept { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); }

// ---- encoders (host -> module) -----------------------------------------------------------------------------------

/// The data length a host -> module frame needs for what its first bytes say (the simulator and a careful driver
/// check it before acting): 2 for GetExtended, 6 for SetExtended and float motions, 8 for FSTEP / FSTEP_ACK
/// (target + time), 1 for every other command byte (the one-byte commands). With dlc 0 (no command byte) it is 1; a
/// SetMotion's length depends on byte 1, so with dlc 1 it is 2 (the motion id is missing).
inline int required_dlc(const CanFrame& f) noexcept {
  if (f.dlc < 1) return 1;
  switch (static_cast<Command>(f.data[0])) {
    case Command::get_extended:
      return 2;
    case Command::set_extended:
      return 6;
    case Command::set_motion: {
      if (f.dlc < 2) return 2;
      const auto m = static_cast<Motion>(f.data[1]);
      return (m == Motion::fstep || m == Motion::fstep_ack) ? 8 : 6;
    }
    default:
      return 1;
  }
}

/// Why an encoder refused to build a frame.
enum class EncodeError : std::uint8_t {
  none = 0,
  bad_module_id,  ///< module id outside kMinModuleId..kMaxModuleId (1..31)
  wrong_encoder,  ///< the command / motion needs more bytes than this encoder writes (a truncated frame)
};

constexpr const char* to_string(EncodeError e) noexcept {
  switch (e) {
    case EncodeError::none:
      return "none";
    case EncodeError::bad_module_id:
      return "bad_module_id (module ids are 1..31)";
    case EncodeError::wrong_encoder:
      return "wrong_encoder (the command needs a longer frame than this encoder's)";
  }
  return "unknown";
}

/// A frame an encoder built, or why it built none. Module ids outside 1..31 are refused: 0x0E0+n for n = 32 is the
/// broadcast id 0x100 (a halt to "module 32" would halt every module), n = 0 or n < 0 land on other modules' or
/// other services' identifiers. On error `frame` is all zero (id 0, dlc 0) and must not be sent; the buses'
/// send(const Encoded&) refuse it.
struct Encoded {
  EncodeError error{EncodeError::bad_module_id};
  CanFrame frame{};
  bool ok() const noexcept { return error == EncodeError::none; }
};

/// True for a module id the protocol can address individually (1..31).
constexpr bool valid_module_id(int n) noexcept { return n >= kMinModuleId && n <= kMaxModuleId; }

namespace detail {
inline Encoded module_frame(int n, std::uint32_t base, std::uint8_t dlc, std::uint8_t byte0) noexcept {
  Encoded e;
  if (!valid_module_id(n)) return e;
  e.error = EncodeError::none;
  e.frame.id = base + std::uint32_t(n);
  e.frame.dlc = dlc;
  e.frame.data[0] = byte0;
  return e;
}
}  // namespace detail

/// A one-byte command (reset, home, halt, ...) to module n (1..31) on 0x0E0+n; bad_module_id otherwise, and
/// wrong_encoder for the commands that need more bytes (get_extended, set_extended, set_motion).
[[nodiscard]] inline Encoded encode_command(int n, Command c) noexcept {
  Encoded e = detail::module_frame(n, kCommandBase, 1, static_cast<std::uint8_t>(c));
  if (e.ok() && required_dlc(e.frame) > 1) return Encoded{EncodeError::wrong_encoder, CanFrame{}};
  return e;
}
/// Broadcast command on 0x100 (e.g. start_move for a synchronous start, watchdog_refresh). The only way to address
/// every module.
[[nodiscard]] inline CanFrame encode_broadcast(Command c) noexcept {
  CanFrame f;
  f.id = kBroadcast;
  f.dlc = 1;
  f.data[0] = static_cast<std::uint8_t>(c);
  return f;
}
/// SetExtended: parameter = float value (DLC 6) to module n (1..31); bad_module_id otherwise.
[[nodiscard]] inline Encoded encode_set_float(int n, Param p, float v) noexcept {
  Encoded e = detail::module_frame(n, kCommandBase, 6, static_cast<std::uint8_t>(Command::set_extended));
  if (!e.ok()) return e;
  e.frame.data[1] = static_cast<std::uint8_t>(p);
  put_f32(e.frame.data + 2, v);
  return e;
}
/// GetExtended: request a parameter (0x0C0+n, DLC 2) of module n (1..31); bad_module_id otherwise.
[[nodiscard]] inline Encoded encode_get(int n, Param p) noexcept {
  Encoded e = detail::module_frame(n, kGetBase, 2, static_cast<std::uint8_t>(Command::get_extended));
  if (!e.ok()) return e;
  e.frame.data[1] = static_cast<std::uint8_t>(p);
  return e;
}
namespace detail {
inline Encoded motion_frame(int n, Motion m, float v, std::uint8_t dlc) noexcept {
  Encoded e = module_frame(n, kCommandBase, dlc, static_cast<std::uint8_t>(Command::set_motion));
  if (!e.ok()) return e;
  e.frame.data[1] = static_cast<std::uint8_t>(m);
  put_f32(e.frame.data + 2, v);
  return e;
}
}  // namespace detail

/// SetMotion with a float argument (FRAMP target, FVEL velocity, FCUR current; plain or _ack variants), DLC 6, to
/// module n (1..31); bad_module_id otherwise, and wrong_encoder for FSTEP / FSTEP_ACK (they need the time too: a
/// 6-byte FSTEP is a truncated frame; use encode_fstep).
[[nodiscard]] inline Encoded encode_motion(int n, Motion m, float v) noexcept {
  Encoded e = detail::motion_frame(n, m, v, 6);
  if (e.ok() && required_dlc(e.frame) > 6) return Encoded{EncodeError::wrong_encoder, CanFrame{}};
  return e;
}
/// SetMotion FSTEP / FSTEP_ACK: float target + uint16 time [ms], DLC 8, to module n (1..31); bad_module_id otherwise.
[[nodiscard]] inline Encoded encode_fstep(int n, float target, std::uint16_t time_ms,
                                          bool extended_ack = true) noexcept {
  Encoded e = detail::motion_frame(n, extended_ack ? Motion::fstep_ack : Motion::fstep, target, 8);
  if (!e.ok()) return e;
  put_u16(e.frame.data + 6, time_ms);
  return e;
}

// ---- decoders (module -> host) -----------------------------------------------------------------------------------

/// True for a reply of module n (0x0A0+n); false for module ids outside 1..31 (0x0A0 itself is no module's).
inline bool is_reply_of(const CanFrame& f, int n) noexcept {
  return n >= kMinModuleId && n <= kMaxModuleId && f.id == kAckBase + std::uint32_t(n);
}

/// Module id of a reply frame (0x0A0+n, n in 1..31), or 0 for any other identifier, including ids with SocketCAN's
/// flag bits (extended 0x80000000, RTR 0x40000000, error 0x20000000) set. Computed in unsigned arithmetic: no
/// identifier value can overflow it.
inline int reply_module(const CanFrame& f) noexcept {
  if (f.id < kAckBase + std::uint32_t(kMinModuleId) || f.id > kAckBase + std::uint32_t(kMaxModuleId)) return 0;
  return int(f.id - kAckBase);
}

/// The checks every decoder starts with: a reply of module n (0x0A0+n), dlc in [min_dlc, max_dlc] (max <= 8), and
/// byte 0 equal to the echoed command; byte 1 too when param >= 0.
inline DecodeError check_reply(const CanFrame& f, int n, int min_dlc, int max_dlc, std::uint8_t cmd,
                               int param = -1) noexcept {
  if (!is_reply_of(f, n)) return DecodeError::wrong_id;
  if (f.dlc > max_dlc || f.dlc < min_dlc || f.dlc > 8) return DecodeError::bad_length;
  if (f.data[0] != cmd || (param >= 0 && f.data[1] != std::uint8_t(param))) return DecodeError::wrong_command;
  return DecodeError::none;
}

/// "Set" acknowledgement [cmd][param][0x64] of module n for (cmd, param).
inline DecodeError decode_set_ack(const CanFrame& f, int n, Command cmd, std::uint8_t param) noexcept {
  if (const DecodeError e = check_reply(f, n, 3, 8, static_cast<std::uint8_t>(cmd), param); e != DecodeError::none)
    return e;
  if (f.data[2] != kSetAck) return DecodeError::not_acknowledged;
  return DecodeError::none;
}

/// Acknowledgement [cmd][0x64] of a one-byte command (reset, home, halt) of module n.
inline DecodeError decode_command_ack(const CanFrame& f, int n, Command cmd) noexcept {
  if (const DecodeError e = check_reply(f, n, 2, 8, static_cast<std::uint8_t>(cmd)); e != DecodeError::none) return e;
  if (f.data[1] != kSetAck) return DecodeError::not_acknowledged;
  return DecodeError::none;
}

/// Reply to GetExtended carrying a float [0x0A][param][f32] (DLC >= 6).
inline DecodeError decode_get_float(const CanFrame& f, int n, Param p, float& out) noexcept {
  const auto get = static_cast<std::uint8_t>(Command::get_extended);
  if (const DecodeError e = check_reply(f, n, 6, 8, get, static_cast<std::uint8_t>(p)); e != DecodeError::none)
    return e;
  out = get_f32(f.data + 2);
  return DecodeError::none;
}

/// Reply to GetExtended carrying a uint32 [0x0A][param][u32] (DLC >= 6), e.g. CubeState.
inline DecodeError decode_get_u32(const CanFrame& f, int n, Param p, std::uint32_t& out) noexcept {
  const auto get = static_cast<std::uint8_t>(Command::get_extended);
  if (const DecodeError e = check_reply(f, n, 6, 8, get, static_cast<std::uint8_t>(p)); e != DecodeError::none)
    return e;
  out = get_u32(f.data + 2);
  return DecodeError::none;
}

/// Extended motion ack [0x0B][motion][f32 actual position][short state][dio] (DLC 8).
struct MotionAck {
  float position{0};
  std::uint8_t short_state{0};
  std::uint8_t dio{0};
};
inline DecodeError decode_motion_ack(const CanFrame& f, int n, Motion m, MotionAck& out) noexcept {
  const auto set_motion = static_cast<std::uint8_t>(Command::set_motion);
  if (const DecodeError e = check_reply(f, n, 8, 8, set_motion, static_cast<std::uint8_t>(m)); e != DecodeError::none)
    return e;
  out.position = get_f32(f.data + 2);
  out.short_state = f.data[6];
  out.dio = f.data[7];
  return DecodeError::none;
}

/// Any reply frame, classified without knowing the request (for logging, fuzzing, a bus monitor).
struct AnyReply {
  int module{0};
  std::uint8_t command{0};
  std::uint8_t param{0};
  bool has_float{false};
  float value{0};
};
inline DecodeError decode_any_reply(const CanFrame& f, AnyReply& out) noexcept {
  out = AnyReply{};
  out.module = reply_module(f);
  if (out.module == 0) return DecodeError::wrong_id;
  if (f.dlc > 8 || f.dlc < 2) return DecodeError::bad_length;
  out.command = f.data[0];
  out.param = f.data[1];
  if ((out.command == static_cast<std::uint8_t>(Command::get_extended) ||
       out.command == static_cast<std::uint8_t>(Command::set_motion)) &&
      f.dlc >= 6) {
    out.has_float = true;
    out.value = get_f32(f.data + 2);
  }
  return DecodeError::none;
}

}  // namespace powercube
}  // namespace adapters
}  // namespace coopkin
