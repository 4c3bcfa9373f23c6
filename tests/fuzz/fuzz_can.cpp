// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target for the PowerCube CAN adapter (examples/adapters): every decoder, and the simulated module's
// frame handler, on arbitrary frames. Input layout: id (2 bytes, little-endian, 11 bits used), dlc (1 byte, taken
// as is: values > 8 are malformed frames a broken driver could hand over), then up to 8 data bytes; further bytes
// pick the module id and the expected command/parameter. Besides memory errors (ASan) and undefined behaviour
// (UBSan) it checks the decoders' contracts and aborts on a violation:
//  - a frame with dlc > 8, or a frame not from module n, never decodes;
//  - a decoded float is bit-identical to the payload bytes, and re-encoding what decoded gives the same payload;
//  - decode_any_reply agrees with the specific decoders on the module, command and value.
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
  f.id = std::uint32_t(data[0] | (data[1] << 8)) & 0x7FFu;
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
    const pc::CanFrame re = pc::encode_set_float(n, param, value);
    require(std::memcmp(re.data + 2, f.data + 2, 4) == 0);
  }
  if (e5 == pc::DecodeError::none) {
    require(f.dlc == 8 && ack.short_state == f.data[6] && ack.dio == f.data[7]);
    const pc::CanFrame re = pc::encode_motion(n, motion, ack.position);
    require(std::memcmp(re.data + 2, f.data + 2, 4) == 0);
  }

  // The same bytes as a host -> module frame: the simulated module must neither crash nor leave its limits.
  pc::SimulatedModule m(n_extra > 0 && n >= 1 && n <= 31 ? n : 1, -1.0f, 1.0f, 2.0f, 4.0f, 0.5f);
  std::vector<pc::CanFrame> replies;
  m.handle(pc::encode_command(m.id(), pc::Command::home), replies);
  m.handle(f, replies);
  for (int k = 0; k < 50; ++k) m.step(0.01f);
  require(replies.size() <= 8);
  for (const pc::CanFrame& r : replies) require(r.dlc <= 8 && r.id == pc::kAckBase + std::uint32_t(m.id()));
  require(m.position() >= -1.0f - 1e-5f && m.position() <= 1.0f + 1e-5f);
  require(std::abs(m.velocity()) <= 2.0f + 1e-4f);
  return 0;
}
