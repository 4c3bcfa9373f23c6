// SPDX-License-Identifier: BSD-3-Clause
// The example hardware adapters: PowerCube CAN frames byte-exact against the protocol table, decoders against
// truncated / oversized / foreign frames, the simulated module's answers, and the Optotrak BAD_FLOAT mapping and
// simulator (noise, dropouts, latency, misregistered camera).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "optotrak.hpp"
#include "powercube_can.hpp"
#include "sim_optotrak.hpp"
#include "sim_powercube.hpp"
#include "socketcan.hpp"

namespace pc = coopkin::adapters::powercube;
namespace ot = coopkin::adapters::optotrak;

namespace {

void expect_frame(const pc::Encoded& e, std::uint32_t id, std::vector<int> bytes) {
  ASSERT_TRUE(e.ok()) << pc::to_string(e.error);
  const pc::CanFrame& f = e.frame;
  EXPECT_EQ(f.id, id);
  ASSERT_EQ(f.dlc, bytes.size());
  for (std::size_t i = 0; i < bytes.size(); ++i) EXPECT_EQ(int(f.data[i]), bytes[i]) << "byte " << i;
}

TEST(PowerCubeProtocol, EncodersAreByteExact) {
  expect_frame(pc::encode_command(3, pc::Command::reset), 0x0E3, {0x00});
  expect_frame(pc::encode_command(3, pc::Command::home), 0x0E3, {0x01});
  expect_frame(pc::encode_command(31, pc::Command::halt), 0x0FF, {0x02});
  const pc::CanFrame b = pc::encode_broadcast(pc::Command::start_move);
  EXPECT_EQ(b.id, 0x100u);
  ASSERT_EQ(b.dlc, 1);
  EXPECT_EQ(b.data[0], 0x0F);
  expect_frame(pc::encode_set_float(5, pc::Param::max_vel, 1.0f), 0x0E5, {0x08, 0x48, 0x00, 0x00, 0x80, 0x3F});
  expect_frame(pc::encode_set_float(5, pc::Param::target_acc, -2.0f), 0x0E5, {0x08, 0x50, 0x00, 0x00, 0x00, 0xC0});
  expect_frame(pc::encode_get(2, pc::Param::act_pos), 0x0C2, {0x0A, 0x3C});
  expect_frame(pc::encode_get(2, pc::Param::cube_state), 0x0C2, {0x0A, 0x27});
  expect_frame(pc::encode_motion(1, pc::Motion::framp, 0.5f), 0x0E1, {0x0B, 0x04, 0x00, 0x00, 0x00, 0x3F});
  expect_frame(pc::encode_motion(6, pc::Motion::fvel_ack, 2.6f), 0x0E6, {0x0B, 0x11, 0x66, 0x66, 0x26, 0x40});
  expect_frame(pc::encode_fstep(4, -1.0f, 300), 0x0E4, {0x0B, 0x10, 0x00, 0x00, 0x80, 0xBF, 0x2C, 0x01});
  expect_frame(pc::encode_fstep(4, -1.0f, 300, false), 0x0E4, {0x0B, 0x06, 0x00, 0x00, 0x80, 0xBF, 0x2C, 0x01});
}

TEST(PowerCubeProtocol, DecodersRoundTripAndRejectBadFrames) {
  // get reply of module 2: ActPos = 0.25 rad
  pc::CanFrame r;
  r.id = 0x0A2;
  r.dlc = 6;
  const std::uint8_t b[6] = {0x0A, 0x3C, 0x00, 0x00, 0x80, 0x3E};
  std::copy(b, b + 6, r.data);
  float v = 0;
  EXPECT_EQ(pc::decode_get_float(r, 2, pc::Param::act_pos, v), pc::DecodeError::none);
  EXPECT_EQ(v, 0.25f);
  EXPECT_EQ(pc::decode_get_float(r, 3, pc::Param::act_pos, v), pc::DecodeError::wrong_id);
  EXPECT_EQ(pc::decode_get_float(r, 2, pc::Param::act_vel, v), pc::DecodeError::wrong_command);
  pc::CanFrame t = r;
  t.dlc = 5;  // truncated
  EXPECT_EQ(pc::decode_get_float(t, 2, pc::Param::act_pos, v), pc::DecodeError::bad_length);
  t.dlc = 9;  // oversized
  EXPECT_EQ(pc::decode_get_float(t, 2, pc::Param::act_pos, v), pc::DecodeError::bad_length);
  // set ack
  pc::CanFrame a;
  a.id = 0x0A5;
  a.dlc = 3;
  a.data[0] = 0x08;
  a.data[1] = 0x48;
  a.data[2] = 0x64;
  EXPECT_EQ(pc::decode_set_ack(a, 5, pc::Command::set_extended, 0x48), pc::DecodeError::none);
  a.data[2] = 0x00;
  EXPECT_EQ(pc::decode_set_ack(a, 5, pc::Command::set_extended, 0x48), pc::DecodeError::not_acknowledged);
  a.dlc = 2;
  EXPECT_EQ(pc::decode_set_ack(a, 5, pc::Command::set_extended, 0x48), pc::DecodeError::bad_length);
  // extended motion ack: needs exactly 8 bytes
  pc::CanFrame m;
  m.id = 0x0A1;
  m.dlc = 8;
  const std::uint8_t mb[8] = {0x0B, 0x0E, 0x00, 0x00, 0x00, 0x3F, 0x30, 0x05};
  std::copy(mb, mb + 8, m.data);
  pc::MotionAck ack;
  EXPECT_EQ(pc::decode_motion_ack(m, 1, pc::Motion::framp_ack, ack), pc::DecodeError::none);
  EXPECT_EQ(ack.position, 0.5f);
  EXPECT_EQ(ack.short_state, pc::short_motion | pc::short_ramp_end);
  EXPECT_EQ(ack.dio, 0x05);
  m.dlc = 7;
  EXPECT_EQ(pc::decode_motion_ack(m, 1, pc::Motion::framp_ack, ack), pc::DecodeError::bad_length);
  // a host frame is not a reply
  pc::AnyReply any;
  EXPECT_EQ(pc::decode_any_reply(pc::encode_get(2, pc::Param::act_pos).frame, any), pc::DecodeError::wrong_id);
  pc::CanFrame z;
  z.id = 0x0A7;
  z.dlc = 0;
  EXPECT_EQ(pc::decode_any_reply(z, any), pc::DecodeError::bad_length);
  // Found by fuzz_can (tests/fuzz/regressions_can/module_id_0_reply): 0x0A0 is no module's reply, and module ids
  // outside 1..31 never match, even when the frame is otherwise a well-formed motion ack.
  pc::CanFrame m0 = m;
  m0.id = pc::kAckBase;
  m0.dlc = 8;
  EXPECT_EQ(pc::decode_motion_ack(m0, 0, pc::Motion::framp_ack, ack), pc::DecodeError::wrong_id);
  EXPECT_EQ(pc::decode_any_reply(m0, any), pc::DecodeError::wrong_id);
  m0.id = pc::kAckBase + 32;
  EXPECT_EQ(pc::decode_motion_ack(m0, 32, pc::Motion::framp_ack, ack), pc::DecodeError::wrong_id);
}

TEST(PowerCubeProtocol, SimulatedModuleAnswersAsTheTableSays) {
  pc::SimulatedBus bus;
  bus.add(pc::SimulatedModule(1, -2.0f, 2.0f, 1.0f, 2.0f));
  bus.add(pc::SimulatedModule(2, -1.0f, 1.0f, 0.5f, 1.0f));
  pc::CanFrame f;
  // Not homed: a motion is refused (short state NOT_OK) but acknowledged.
  bus.send(pc::encode_motion(1, pc::Motion::framp_ack, 1.0f));
  ASSERT_TRUE(bus.receive(f));
  pc::MotionAck ack;
  ASSERT_EQ(pc::decode_motion_ack(f, 1, pc::Motion::framp_ack, ack), pc::DecodeError::none);
  EXPECT_TRUE(ack.short_state & pc::short_not_ok);
  // Home, then move: the ramp respects max_vel (1 rad/s) and max_acc (2 rad/s^2).
  bus.send(pc::encode_command(1, pc::Command::home));
  ASSERT_TRUE(bus.receive(f));
  EXPECT_EQ(pc::decode_command_ack(f, 1, pc::Command::home), pc::DecodeError::none);
  bus.send(pc::encode_set_float(1, pc::Param::target_vel, 1.0f));
  ASSERT_TRUE(bus.receive(f));
  EXPECT_EQ(pc::decode_set_ack(f, 1, pc::Command::set_extended, 0x4F), pc::DecodeError::none);
  bus.send(pc::encode_motion(1, pc::Motion::framp, 1.0f));
  ASSERT_TRUE(bus.receive(f));
  EXPECT_EQ(pc::decode_set_ack(f, 1, pc::Command::set_motion, 0x04), pc::DecodeError::none);
  float vmax = 0;
  for (int k = 0; k < 3000; ++k) {
    bus.step(0.001f);
    vmax = std::fmax(vmax, std::fabs(bus.module(1)->velocity()));
  }
  EXPECT_NEAR(bus.module(1)->position(), 1.0f, 1e-5f);
  EXPECT_LE(vmax, 1.0f + 1e-6f);
  // get ActPos and CubeState
  bus.send(pc::encode_get(1, pc::Param::act_pos));
  ASSERT_TRUE(bus.receive(f));
  float pos = 0;
  EXPECT_EQ(pc::decode_get_float(f, 1, pc::Param::act_pos, pos), pc::DecodeError::none);
  EXPECT_NEAR(pos, 1.0f, 1e-5f);
  bus.send(pc::encode_get(1, pc::Param::cube_state));
  ASSERT_TRUE(bus.receive(f));
  std::uint32_t st = 0;
  EXPECT_EQ(pc::decode_get_u32(f, 1, pc::Param::cube_state, st), pc::DecodeError::none);
  EXPECT_TRUE(st & pc::state_home_ok);
  EXPECT_TRUE(st & pc::state_ramp_end);
  EXPECT_FALSE(st & pc::state_motion);
  // Beyond the soft limit: refused with BEYOND_SOFT + ERROR; reset clears it.
  bus.send(pc::encode_motion(1, pc::Motion::framp, 3.0f));
  ASSERT_TRUE(bus.receive(f));
  EXPECT_TRUE(bus.module(1)->state() & pc::state_beyond_soft);
  EXPECT_TRUE(bus.module(1)->state() & pc::state_error);
  bus.send(pc::encode_command(1, pc::Command::reset));
  ASSERT_TRUE(bus.receive(f));
  EXPECT_FALSE(bus.module(1)->state() & pc::state_error);
  // Halt: motion refused until reset.
  bus.send(pc::encode_command(1, pc::Command::halt));
  ASSERT_TRUE(bus.receive(f));
  bus.send(pc::encode_motion(1, pc::Motion::fvel, 0.5f));
  ASSERT_TRUE(bus.receive(f));
  bus.step(0.1f);
  EXPECT_EQ(bus.module(1)->velocity(), 0.0f);
  EXPECT_TRUE(bus.module(1)->state() & pc::state_halted);
  // Velocity mode clamps to max_vel; module 2 ignores frames for module 1.
  bus.send(pc::encode_command(2, pc::Command::home));
  ASSERT_TRUE(bus.receive(f));
  bus.send(pc::encode_motion(2, pc::Motion::fvel, 5.0f));
  ASSERT_TRUE(bus.receive(f));
  for (int k = 0; k < 1000; ++k) bus.step(0.001f);
  EXPECT_NEAR(bus.module(2)->velocity(), 0.5f, 1e-6f);
  EXPECT_FALSE(bus.receive(f));  // nothing else queued
  // Malformed host frames are ignored, never read past dlc.
  pc::CanFrame bad = pc::encode_set_float(2, pc::Param::max_vel, 9.0f).frame;
  bad.dlc = 3;
  bus.send(bad);
  EXPECT_FALSE(bus.receive(f));
}

// Issue 11 section 3: encode_command(32, halt) built 0x0E0 + 32 = 0x100, the broadcast id, and halted every module.
TEST(PowerCubeProtocol, EncodeCommandToModule32IsRefusedNotTheBroadcastHalt) {
  const pc::Encoded e = pc::encode_command(32, pc::Command::halt);
  EXPECT_FALSE(e.ok());
  EXPECT_EQ(e.error, pc::EncodeError::bad_module_id);
  EXPECT_NE(e.frame.id, pc::kBroadcast);
  EXPECT_EQ(e.frame.dlc, 0);
  // On the bus: refused, not sent, and no module halts.
  pc::SimulatedBus bus;
  bus.add(pc::SimulatedModule(1, -1.0f, 1.0f, 1.0f, 1.0f));
  bus.add(pc::SimulatedModule(31, -1.0f, 1.0f, 1.0f, 1.0f));
  EXPECT_FALSE(bus.send(e));
  EXPECT_EQ(bus.refused(), 1);
  EXPECT_EQ(bus.frames_sent(), 0);
  EXPECT_FALSE(bus.module(1)->state() & pc::state_halted);
  EXPECT_FALSE(bus.module(31)->state() & pc::state_halted);
  pc::CanFrame r;
  EXPECT_FALSE(bus.receive(r));
  // Every per-module encoder refuses every id outside 1..31; 1 and 31 are built on their own identifiers.
  for (const int n : {std::numeric_limits<int>::min(), -1, 0, 32, 33, 255, 0x120, std::numeric_limits<int>::max()}) {
    SCOPED_TRACE(n);
    for (const pc::Encoded& x :
         {pc::encode_command(n, pc::Command::halt), pc::encode_command(n, pc::Command::reset),
          pc::encode_set_float(n, pc::Param::max_vel, 1.0f), pc::encode_get(n, pc::Param::act_pos),
          pc::encode_motion(n, pc::Motion::fvel, 0.5f), pc::encode_fstep(n, 0.1f, 10)}) {
      EXPECT_EQ(x.error, pc::EncodeError::bad_module_id);
      EXPECT_EQ(x.frame.id, 0u);
      EXPECT_EQ(x.frame.dlc, 0);
    }
  }
  EXPECT_EQ(pc::encode_command(1, pc::Command::halt).frame.id, 0x0E1u);
  EXPECT_EQ(pc::encode_command(31, pc::Command::halt).frame.id, 0x0FFu);
  EXPECT_EQ(pc::encode_get(31, pc::Param::act_pos).frame.id, 0x0DFu);
  pc::SocketCanBus closed;
  EXPECT_FALSE(closed.send(e));
  EXPECT_NE(closed.error().find("bad_module_id"), std::string::npos) << closed.error();
}

// The same rule for lengths: an encoder never builds a frame shorter than its command needs.
TEST(PowerCubeProtocol, EncodersNeverBuildATruncatedCommand) {
  EXPECT_EQ(pc::encode_motion(3, pc::Motion::fstep, 0.1f).error, pc::EncodeError::wrong_encoder);
  EXPECT_EQ(pc::encode_motion(3, pc::Motion::fstep_ack, 0.1f).error, pc::EncodeError::wrong_encoder);
  EXPECT_EQ(pc::encode_command(3, pc::Command::set_motion).error, pc::EncodeError::wrong_encoder);
  EXPECT_EQ(pc::encode_command(3, pc::Command::set_extended).error, pc::EncodeError::wrong_encoder);
  EXPECT_EQ(pc::encode_command(3, pc::Command::get_extended).error, pc::EncodeError::wrong_encoder);
  for (const pc::Encoded& x : {pc::encode_command(3, pc::Command::home), pc::encode_set_float(3, pc::Param::max_vel, 1),
                               pc::encode_get(3, pc::Param::act_pos), pc::encode_motion(3, pc::Motion::framp, 0.1f),
                               pc::encode_motion(3, pc::Motion::fvel_ack, 0.1f), pc::encode_fstep(3, 0.1f, 10)}) {
    ASSERT_TRUE(x.ok());
    EXPECT_EQ(int(x.frame.dlc), pc::required_dlc(x.frame));
  }
}

// Issue 11 section 3: reply_module computed int(id) - 0xA0, signed overflow (UB) for ids 0x80000000-0x8000009F
// (SocketCAN's extended-frame flag set). Found by UBSan; the answer must be 0 for every id with a flag bit.
TEST(PowerCubeProtocol, ReplyModuleOfExtendedFlagIdsIsZeroWithoutSignedOverflow) {
  pc::CanFrame f;
  f.dlc = 8;
  for (std::uint32_t id = 0x80000000u; id <= 0x800000A0u + 40; ++id) {
    f.id = id;
    EXPECT_EQ(pc::reply_module(f), 0) << std::hex << id;
  }
  for (const std::uint32_t id : {0x20000000u | 0x0A1u, 0x40000000u | 0x0A1u, 0xFFFFFFFFu, 0x7FFFFFFFu, 0x0A0u, 0x0C0u,
                                 0x09Fu, 0u}) {
    f.id = id;
    EXPECT_EQ(pc::reply_module(f), 0) << std::hex << id;
  }
  for (int n = 1; n <= 31; ++n) {
    f.id = pc::kAckBase + std::uint32_t(n);
    EXPECT_EQ(pc::reply_module(f), n);
  }
}

// Issue 11 section 3: a truncated FSTEP (dlc 6-7, no time) ran as a full-speed FRAMP. A frame shorter than its
// command needs is refused (no reply, no effect) and counted.
TEST(PowerCubeProtocol, SimulatedModuleRejectsTruncatedFstepInsteadOfRampingAtFullSpeed) {
  pc::SimulatedBus bus;
  bus.add(pc::SimulatedModule(4, -2.0f, 2.0f, 1.0f, 2.0f));
  pc::CanFrame r;
  bus.send(pc::encode_command(4, pc::Command::home));
  ASSERT_TRUE(bus.receive(r));
  for (const std::uint8_t dlc : {6, 7}) {
    for (const bool ack : {true, false}) {
      pc::CanFrame t = pc::encode_fstep(4, 1.5f, 2000, ack).frame;
      t.dlc = dlc;
      bus.send(t);
      EXPECT_FALSE(bus.receive(r)) << "no reply to a truncated FSTEP, dlc " << int(dlc);
      for (int k = 0; k < 500; ++k) bus.step(0.001f);
      EXPECT_EQ(bus.module(4)->position(), 0.0f) << "dlc " << int(dlc);
      EXPECT_EQ(bus.module(4)->velocity(), 0.0f);
    }
  }
  EXPECT_EQ(bus.module(4)->rejected_frames(), 4);
  // The complete FSTEP runs as a step over its time (2 s for 1.5 rad: 0.75 rad/s, below max_vel 1).
  bus.send(pc::encode_fstep(4, 1.5f, 2000));
  ASSERT_TRUE(bus.receive(r));
  float vmax = 0;
  for (int k = 0; k < 500; ++k) {
    bus.step(0.001f);
    vmax = std::fmax(vmax, bus.module(4)->velocity());
  }
  EXPECT_GT(bus.module(4)->position(), 0.0f);
  EXPECT_LT(vmax, 0.9f);  // a ramp would accelerate to max_vel = 1
  // Every command's required length is checked the same way: one byte short is refused, the full length acts.
  const pc::CanFrame full[] = {pc::encode_command(4, pc::Command::halt).frame,
                               pc::encode_set_float(4, pc::Param::max_vel, 0.5f).frame,
                               pc::encode_get(4, pc::Param::act_pos).frame,
                               pc::encode_motion(4, pc::Motion::framp_ack, 0.2f).frame,
                               pc::encode_motion(4, pc::Motion::fvel, 0.2f).frame,
                               pc::encode_fstep(4, 0.2f, 10).frame,
                               pc::encode_broadcast(pc::Command::reset)};
  for (const pc::CanFrame& g : full) {
    SCOPED_TRACE(int(g.data[0]));
    pc::CanFrame s = g;
    s.dlc = static_cast<std::uint8_t>(g.dlc - 1);
    const long before = bus.rejected_frames();
    bus.send(s);
    EXPECT_EQ(bus.rejected_frames(), before + 1);
    EXPECT_FALSE(bus.receive(r));
    bus.send(g);
    EXPECT_EQ(bus.rejected_frames(), before + 1);
    if (g.id != pc::kBroadcast) {
      EXPECT_TRUE(bus.receive(r));
    }
    while (bus.receive(r)) {
    }
  }
  pc::CanFrame over = pc::encode_get(4, pc::Param::act_pos).frame;
  over.dlc = 9;
  const long before = bus.rejected_frames();
  bus.send(over);
  EXPECT_EQ(bus.rejected_frames(), before + 1);
  EXPECT_FALSE(bus.receive(r));
}

TEST(PowerCubeProtocol, SocketCanReportsAMissingInterface) {
  pc::SocketCanBus bus;
  EXPECT_FALSE(bus.open("nosuchcan7"));
  EXPECT_FALSE(bus.error().empty());
  pc::CanFrame f;
  EXPECT_FALSE(bus.send(f));
}

TEST(Optotrak, BadFloatMapsToMissing) {
  const float raw[9] = {100.0f, 200.0f, 300.0f, ot::kBadFloat, ot::kBadFloat, ot::kBadFloat, 1.0f, -2.0f, 3.5f};
  const auto f = ot::from_ndi(raw, 3, 42, 1.5);
  EXPECT_EQ(f.count, 3);
  EXPECT_TRUE(f.has(0));
  EXPECT_FALSE(f.has(1));
  EXPECT_TRUE(f.has(2));
  EXPECT_TRUE(std::isnan(f.positions[1].x()));
  EXPECT_NEAR(f.positions[0].y(), 0.2, 1e-9);
  EXPECT_NEAR(f.positions[2].z(), 0.0035, 1e-9);
  EXPECT_FALSE(ot::ndi_coordinate_valid(-3.1e28f));
  EXPECT_TRUE(ot::ndi_coordinate_valid(-2.9e28f));
}

// Issue 11 section 3: latest(1.7e9) or latest(NaN) cast a float beyond uint32 (UB) to the frame number. Now: no
// frame (false, `out` untouched) for a time that is not finite or beyond the 32-bit frame counter.
TEST(Optotrak, LatestOfHugeOrNanTimeHasNoFrameInsteadOfUndefinedCast) {
  ot::SimulatorOptions o;  // 100 Hz, 10 ms latency
  auto scene = [](double, std::array<Eigen::Vector3d, ot::kMaxMarkers>& out) {
    out[0] = Eigen::Vector3d(0.1, 0.2, 0.3);
    return 1;
  };
  ot::SimulatedOptotrak sim(scene, o);
  ot::MarkerFrame f;
  f.frame_number = 12345;
  for (const double now : {1.7e9, std::nan(""), std::numeric_limits<double>::infinity(),
                           -std::numeric_limits<double>::infinity(), 1e300, 4294967296.0 / 100.0 + 0.011}) {
    EXPECT_FALSE(sim.latest(now, f)) << now;
    EXPECT_EQ(f.frame_number, 12345u) << "out untouched";
  }
  // The last frame the counter can number is still delivered.
  const double last = 4294967295.0 / 100.0 + o.latency + 1e-3;
  ASSERT_TRUE(sim.latest(last, f));
  EXPECT_EQ(f.frame_number, ot::SimulatedOptotrak::kMaxFrame);
  EXPECT_TRUE(f.has(0));
  ASSERT_TRUE(sim.latest(1.0, f));
  EXPECT_EQ(f.frame_number, 99u);
  // Options that would make the frame number undefined: no frame.
  for (const double rate : {0.0, -100.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    ot::SimulatorOptions b = o;
    b.frame_rate = rate;
    ot::SimulatedOptotrak bad(scene, b);
    EXPECT_FALSE(bad.latest(1.0, f)) << rate;
  }
  ot::SimulatorOptions nl = o;
  nl.latency = std::nan("");
  EXPECT_FALSE(ot::SimulatedOptotrak(scene, nl).latest(1.0, f));
}

TEST(Optotrak, SimulatorNoiseLatencyDropoutsAndCameraFrame) {
  ot::SimulatorOptions o;
  o.camera_T_world = Eigen::Translation3d(1.0, -0.5, 2.0) * Eigen::AngleAxisd(0.4, Eigen::Vector3d(0, 0, 1));
  o.latency = 0.02;
  auto scene = [](double t, std::array<Eigen::Vector3d, ot::kMaxMarkers>& out) {
    out[0] = Eigen::Vector3d(0.1 + 0.01 * t, 0.3, 0.45);
    out[1] = Eigen::Vector3d(-0.2, 0.6, 0.1);
    return 2;
  };
  ot::SimulatedOptotrak sim(scene, o);
  ot::MarkerFrame f;
  EXPECT_FALSE(sim.latest(0.01, f));  // nothing before the latency has passed
  double sq = 0;
  int n = 0;
  for (int k = 0; k < 2000; ++k) {
    ASSERT_TRUE(sim.latest(0.05 + 0.01 * k, f));
    std::array<Eigen::Vector3d, ot::kMaxMarkers> truth;
    scene(f.timestamp, truth);
    EXPECT_LE(f.timestamp, 0.05 + 0.01 * k - o.latency + 1e-12);
    const Eigen::Vector3d e = f.positions[1] - o.camera_T_world * truth[1];
    sq += e.squaredNorm();
    ++n;
  }
  const double rms = std::sqrt(sq / n);
  EXPECT_NEAR(rms, 1e-4, 1e-5);  // 0.1 mm RMS (3D)
  ot::SimulatorOptions d = o;
  d.dropout = 0.3;
  ot::SimulatedOptotrak drop(scene, d);
  int missing = 0;
  for (int k = 0; k < 1000; ++k) {
    drop.latest(0.05 + 0.01 * k, f);
    missing += f.has(0) ? 0 : 1;
  }
  EXPECT_NEAR(missing / 1000.0, 0.3, 0.05);
}

}  // namespace
