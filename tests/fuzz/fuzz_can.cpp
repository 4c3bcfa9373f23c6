// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target for the PowerCube CAN adapter (examples/adapters): every decoder, and the simulated module's
// frame handler, on arbitrary frames, and every encoder on arbitrary module ids. Input layout: id (2 bytes,
// little-endian: bits 0-12 are identifier bits, bits 13-15 set SocketCAN's error/RTR/extended flags 0x20000000,
// 0x40000000, 0x80000000, so ids such as 0x80000000-0x8000009F reach the decoders), dlc (1 byte, taken as is: values
// > 8 are malformed frames a broken driver could hand over), then up to 8 data bytes; further bytes pick the module
// id (and, as a signed byte, the id given to the encoders) and the expected command/parameter. Besides memory errors
// (ASan) and undefined behaviour (UBSan) it checks the decoders' contracts and aborts on a violation:
//  - a frame with dlc > 8, or a frame not from module n, never decodes;
//  - a decoded float is bit-identical to the payload bytes, and re-encoding what decoded gives the same payload;
//  - decode_any_reply agrees with the specific decoders on the module, command and value;
//  - an encoder builds a frame exactly for module ids 1..31 (its id is that module's, never the broadcast 0x100)
//    and refuses every other id;
//  - the simulated module acts only on frames at least required_dlc long (it counts the others, never replies).
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "powercube_can.hpp"
#include "sim_powercube.hpp"

namespace pc = coopkin::adapters::powercube;

namespace {
void require(bool c) {
  if (!c) std::abort();
}

std::uint32_t bits(float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 3) return 0;
  pc::CanFrame f;
  const std::uint32_t raw_id = std::uint32_t(data[0] | (data[1] << 8));
  f.id = (raw_id & 0x1FFFu) | ((raw_id & 0xE000u) << 16);
  f.dlc = data[2];
  const std::size_t payload = size - 3 < 8 ? size - 3 : 8;
  std::memcpy(f.data, data + 3, payload);
  const std::uint8_t* extra = data + 3 + payload;
  const std::size_t n_extra = size - 3 - payload;
  const int n = n_extra > 0 ? int(extra[0] % 33) : pc::reply_module(f);  // 0 and 32 are invalid module ids
  const auto cmd = static_cast<pc::Command>(n_extra > 1 ? extra[1] : f.data[0]);
  const auto param = static_cast<pc::Param>(n_extra > 2 ? extra[2] : f.data[1]);
  const auto motion = static_cast<pc::Motion>(n_extra > 2 ? extra[2] : f.data[1]);
  const bool from_n = f.id == pc::kAckBase + std::uint32_t(n) && n >= pc::kMinModuleId && n <= pc::kMaxModuleId;
  const bool well_formed = f.dlc <= 8;

  const pc::DecodeError e1 = pc::decode_set_ack(f, n, cmd, static_cast<std::uint8_t>(param));
  const pc::DecodeError e2 = pc::decode_command_ack(f, n, cmd);
  float value = 0;
  const pc::DecodeError e3 = pc::decode_get_float(f, n, param, value);
  std::uint32_t u = 0;
  const pc::DecodeError e4 = pc::decode_get_u32(f, n, param, u);
  pc::MotionAck ack;
  const pc::DecodeError e5 = pc::decode_motion_ack(f, n, motion, ack);
  pc::AnyReply any;
  const pc::DecodeError e6 = pc::decode_any_reply(f, any);
  for (const pc::DecodeError e : {e1, e2, e3, e4, e5}) {
    if (e == pc::DecodeError::none) require(from_n && well_formed);
    require(pc::to_string(e)[0] != 'u');  // a named error, never "unknown"
  }
  if (e6 == pc::DecodeError::none) require(well_formed && any.module == pc::reply_module(f) && any.module != 0);
  if (e3 == pc::DecodeError::none) {
    std::uint32_t payload_bits;
    std::memcpy(&payload_bits, f.data + 2, 4);  // little-endian host (x86, Cortex-M)
    require(bits(value) == payload_bits && bits(value) == u && e4 == pc::DecodeError::none);
    require(e6 == pc::DecodeError::none && any.has_float && bits(any.value) == bits(value));
    const pc::CanFrame re = pc::encode_set_float(n, param, value).frame;
    require(std::memcmp(re.data + 2, f.data + 2, 4) == 0);
  }
  if (e5 == pc::DecodeError::none) {
    require(f.dlc == 8 && ack.short_state == f.data[6] && ack.dio == f.data[7]);
    const bool fstep = motion == pc::Motion::fstep || motion == pc::Motion::fstep_ack;
    const pc::CanFrame re = fstep ? pc::encode_fstep(n, ack.position, 0, motion == pc::Motion::fstep_ack).frame
                                  : pc::encode_motion(n, motion, ack.position).frame;
    require(std::memcmp(re.data + 2, f.data + 2, 4) == 0);
  }

  // Encoders: a frame exactly for module ids 1..31, on that module's identifier.
  const int n_enc = n_extra > 0 ? int(static_cast<std::int8_t>(extra[0])) : int(f.data[0]) - 100;
  const bool valid_id = n_enc >= 1 && n_enc <= 31;
  const bool long_command =
      cmd == pc::Command::get_extended || cmd == pc::Command::set_extended || cmd == pc::Command::set_motion;
  const bool fstep_motion = motion == pc::Motion::fstep || motion == pc::Motion::fstep_ack;
  const pc::Encoded encoded[5] = {pc::encode_command(n_enc, cmd), pc::encode_set_float(n_enc, param, value),
                                  pc::encode_get(n_enc, param), pc::encode_motion(n_enc, motion, value),
                                  pc::encode_fstep(n_enc, value, std::uint16_t(u), f.dlc & 1)};
  const bool wrong_encoder[5] = {long_command, false, false, fstep_motion, false};
  for (int i = 0; i < 5; ++i) {
    const pc::Encoded& e = encoded[i];
    require(pc::to_string(e.error)[0] != 'u');
    if (!valid_id)
      require(e.error == pc::EncodeError::bad_module_id);
    else
      require(e.error == (wrong_encoder[i] ? pc::EncodeError::wrong_encoder : pc::EncodeError::none));
    if (e.ok()) {
      const std::uint32_t base = i == 2 ? pc::kGetBase : pc::kCommandBase;
      require(e.frame.id == base + std::uint32_t(n_enc) && e.frame.id != pc::kBroadcast && e.frame.dlc >= 1 &&
              e.frame.dlc <= 8 && e.frame.dlc >= pc::required_dlc(e.frame));
    } else {
      require(e.frame.id == 0 && e.frame.dlc == 0);
    }
  }

  // The same bytes as a host -> module frame: the simulated module must neither crash nor leave its limits.
  pc::SimulatedModule m(n_extra > 0 && n >= 1 && n <= 31 ? n : 1, -1.0f, 1.0f, 2.0f, 4.0f, 0.5f);
  std::vector<pc::CanFrame> replies;
  m.handle(pc::encode_command(m.id(), pc::Command::home).frame, replies);
  const std::size_t before = replies.size();
  const long rejected_before = m.rejected_frames();
  m.handle(f, replies);
  const bool for_m = f.id == pc::kBroadcast || f.id == pc::kCommandBase + std::uint32_t(m.id()) ||
                     f.id == pc::kGetBase + std::uint32_t(m.id());
  if (for_m && (f.dlc > 8 || f.dlc < pc::required_dlc(f)))
    require(replies.size() == before && m.rejected_frames() == rejected_before + 1);
  if (!for_m) require(replies.size() == before && m.rejected_frames() == rejected_before);
  for (int k = 0; k < 50; ++k) m.step(0.01f);
  require(replies.size() <= 8);
  for (const pc::CanFrame& r : replies) require(r.dlc <= 8 && r.id == pc::kAckBase + std::uint32_t(m.id()));
  require(m.position() >= -1.0f - 1e-5f && m.position() <= 1.0f + 1e-5f);
  require(std::abs(m.velocity()) <= 2.0f + 1e-4f);
  return 0;
}
