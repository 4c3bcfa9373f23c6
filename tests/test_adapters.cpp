// SPDX-License-Identifier: BSD-3-Clause
// The example hardware adapters: PowerCube CAN frames byte-exact against the protocol table, decoders against
// truncated / oversized / foreign frames, the simulated module's answers, and the Optotrak BAD_FLOAT mapping and
// simulator (noise, dropouts, latency, misregistered camera); the PowerCube arm driver over the CanBus interface
// (every acknowledgement checked: missing, malformed, NOT_OK, stray and foreign replies).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "can_bus.hpp"
#include "optotrak.hpp"
#include "powercube_arm.hpp"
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
  ASSERT_TRUE(bus.receive(f, 0));
  pc::MotionAck ack;
  ASSERT_EQ(pc::decode_motion_ack(f, 1, pc::Motion::framp_ack, ack), pc::DecodeError::none);
  EXPECT_TRUE(ack.short_state & pc::short_not_ok);
  // Home, then move: the ramp respects max_vel (1 rad/s) and max_acc (2 rad/s^2).
  bus.send(pc::encode_command(1, pc::Command::home));
  ASSERT_TRUE(bus.receive(f, 0));
  EXPECT_EQ(pc::decode_command_ack(f, 1, pc::Command::home), pc::DecodeError::none);
  bus.send(pc::encode_set_float(1, pc::Param::target_vel, 1.0f));
  ASSERT_TRUE(bus.receive(f, 0));
  EXPECT_EQ(pc::decode_set_ack(f, 1, pc::Command::set_extended, 0x4F), pc::DecodeError::none);
  bus.send(pc::encode_motion(1, pc::Motion::framp, 1.0f));
  ASSERT_TRUE(bus.receive(f, 0));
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
  ASSERT_TRUE(bus.receive(f, 0));
  float pos = 0;
  EXPECT_EQ(pc::decode_get_float(f, 1, pc::Param::act_pos, pos), pc::DecodeError::none);
  EXPECT_NEAR(pos, 1.0f, 1e-5f);
  bus.send(pc::encode_get(1, pc::Param::cube_state));
  ASSERT_TRUE(bus.receive(f, 0));
  std::uint32_t st = 0;
  EXPECT_EQ(pc::decode_get_u32(f, 1, pc::Param::cube_state, st), pc::DecodeError::none);
  EXPECT_TRUE(st & pc::state_home_ok);
  EXPECT_TRUE(st & pc::state_ramp_end);
  EXPECT_FALSE(st & pc::state_motion);
  // Beyond the soft limit: refused with BEYOND_SOFT + ERROR; reset clears it.
  bus.send(pc::encode_motion(1, pc::Motion::framp, 3.0f));
  ASSERT_TRUE(bus.receive(f, 0));
  EXPECT_TRUE(bus.module(1)->state() & pc::state_beyond_soft);
  EXPECT_TRUE(bus.module(1)->state() & pc::state_error);
  bus.send(pc::encode_command(1, pc::Command::reset));
  ASSERT_TRUE(bus.receive(f, 0));
  EXPECT_FALSE(bus.module(1)->state() & pc::state_error);
  // Halt: motion refused until reset.
  bus.send(pc::encode_command(1, pc::Command::halt));
  ASSERT_TRUE(bus.receive(f, 0));
  bus.send(pc::encode_motion(1, pc::Motion::fvel, 0.5f));
  ASSERT_TRUE(bus.receive(f, 0));
  bus.step(0.1f);
  EXPECT_EQ(bus.module(1)->velocity(), 0.0f);
  EXPECT_TRUE(bus.module(1)->state() & pc::state_halted);
  // Velocity mode clamps to max_vel; module 2 ignores frames for module 1.
  bus.send(pc::encode_command(2, pc::Command::home));
  ASSERT_TRUE(bus.receive(f, 0));
  bus.send(pc::encode_motion(2, pc::Motion::fvel, 5.0f));
  ASSERT_TRUE(bus.receive(f, 0));
  for (int k = 0; k < 1000; ++k) bus.step(0.001f);
  EXPECT_NEAR(bus.module(2)->velocity(), 0.5f, 1e-6f);
  EXPECT_FALSE(bus.receive(f, 0));  // nothing else queued
  // Malformed host frames are ignored, never read past dlc.
  pc::CanFrame bad = pc::encode_set_float(2, pc::Param::max_vel, 9.0f).frame;
  bad.dlc = 3;
  bus.send(bad);
  EXPECT_FALSE(bus.receive(f, 0));
}

// Regression: encode_command(32, halt) built 0x0E0 + 32 = 0x100, the broadcast id, and halted every module.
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
  EXPECT_FALSE(bus.receive(r, 0));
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

// Regression: reply_module computed int(id) - 0xA0, signed overflow (UB) for ids 0x80000000-0x8000009F
// (SocketCAN's extended-frame flag set). Found by UBSan; the answer must be 0 for every id with a flag bit.
TEST(PowerCubeProtocol, ReplyModuleOfExtendedFlagIdsIsZeroWithoutSignedOverflow) {
  pc::CanFrame f;
  f.dlc = 8;
  for (std::uint32_t id = 0x80000000u; id <= 0x800000A0u + 40; ++id) {
    f.id = id;
    EXPECT_EQ(pc::reply_module(f), 0) << std::hex << id;
  }
  for (const std::uint32_t id :
       {0x20000000u | 0x0A1u, 0x40000000u | 0x0A1u, 0xFFFFFFFFu, 0x7FFFFFFFu, 0x0A0u, 0x0C0u, 0x09Fu, 0u}) {
    f.id = id;
    EXPECT_EQ(pc::reply_module(f), 0) << std::hex << id;
  }
  for (int n = 1; n <= 31; ++n) {
    f.id = pc::kAckBase + std::uint32_t(n);
    EXPECT_EQ(pc::reply_module(f), n);
  }
}

// Regression: a truncated FSTEP (dlc 6-7, no time) ran as a full-speed FRAMP. A frame shorter than its
// command needs is refused (no reply, no effect) and counted.
TEST(PowerCubeProtocol, SimulatedModuleRejectsTruncatedFstepInsteadOfRampingAtFullSpeed) {
  pc::SimulatedBus bus;
  bus.add(pc::SimulatedModule(4, -2.0f, 2.0f, 1.0f, 2.0f));
  pc::CanFrame r;
  bus.send(pc::encode_command(4, pc::Command::home));
  ASSERT_TRUE(bus.receive(r, 0));
  for (const std::uint8_t dlc : {6, 7}) {
    for (const bool ack : {true, false}) {
      pc::CanFrame t = pc::encode_fstep(4, 1.5f, 2000, ack).frame;
      t.dlc = dlc;
      bus.send(t);
      EXPECT_FALSE(bus.receive(r, 0)) << "no reply to a truncated FSTEP, dlc " << int(dlc);
      for (int k = 0; k < 500; ++k) bus.step(0.001f);
      EXPECT_EQ(bus.module(4)->position(), 0.0f) << "dlc " << int(dlc);
      EXPECT_EQ(bus.module(4)->velocity(), 0.0f);
    }
  }
  EXPECT_EQ(bus.module(4)->rejected_frames(), 4);
  // The complete FSTEP runs as a step over its time (2 s for 1.5 rad: 0.75 rad/s, below max_vel 1).
  bus.send(pc::encode_fstep(4, 1.5f, 2000));
  ASSERT_TRUE(bus.receive(r, 0));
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
    EXPECT_FALSE(bus.receive(r, 0));
    bus.send(g);
    EXPECT_EQ(bus.rejected_frames(), before + 1);
    if (g.id != pc::kBroadcast) {
      EXPECT_TRUE(bus.receive(r, 0));
    }
    while (bus.receive(r, 0)) {
    }
  }
  pc::CanFrame over = pc::encode_get(4, pc::Param::act_pos).frame;
  over.dlc = 9;
  const long before = bus.rejected_frames();
  bus.send(over);
  EXPECT_EQ(bus.rejected_frames(), before + 1);
  EXPECT_FALSE(bus.receive(r, 0));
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

// Regression: latest(1.7e9) or latest(NaN) cast a float beyond uint32 (UB) to the frame number. Now: no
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

// ---- the PowerCube arm driver over CanBus
// ----------------------------------------------------------------------------

pc::SimulatedBus bus_with_modules(int first, int n, float pos = 0.1f) {
  pc::SimulatedBus bus;
  for (int i = 0; i < n; ++i) bus.add(pc::SimulatedModule(first + i, -2.0f, 2.0f, 1.0f, 5.0f, pos + 0.01f * float(i)));
  return bus;
}

/// A bus that forwards to a SimulatedBus and lets a test tamper with the replies.
class TamperingBus : public pc::CanBus {
 public:
  explicit TamperingBus(pc::SimulatedBus& inner) : inner_(inner) {}
  using pc::CanBus::send;
  bool send(const pc::CanFrame& f) override { return inner_.send(f); }
  bool receive(pc::CanFrame& f, int timeout_ms) override {
    if (!extra_.empty()) {
      f = extra_.back();
      extra_.pop_back();
      return true;
    }
    if (!inner_.receive(f, timeout_ms)) return false;
    if (drop_id_ && pc::reply_module(f) == drop_id_) return receive(f, timeout_ms);
    if (corrupt_id_ && pc::reply_module(f) == corrupt_id_) f.dlc = 6;
    return true;
  }
  pc::SimulatedBus& inner_;
  int drop_id_ = 0, corrupt_id_ = 0;
  std::vector<pc::CanFrame> extra_;
};

TEST(PowerCubeArmDriver, PositionsComeFromTheDecodedAcknowledgements) {
  pc::SimulatedBus bus = bus_with_modules(7, 6);
  pc::PowerCubeArm<6> arm(bus, 7);
  ASSERT_TRUE(arm.valid());
  ASSERT_TRUE(arm.home());
  EXPECT_TRUE(pc::receive_replies(bus, 5, arm).complete);
  EXPECT_TRUE(arm.read().ok()) << arm.read().message(7);
  Eigen::Matrix<double, 6, 1> q = Eigen::Matrix<double, 6, 1>::Constant(0.2);
  ASSERT_TRUE(arm.write(q, 10));
  const auto rr = pc::receive_replies(bus, 5, arm);
  EXPECT_TRUE(rr.complete);
  EXPECT_EQ(rr.foreign, 0);
  const auto& r = arm.read();
  ASSERT_TRUE(r.ok()) << r.message(7);
  // The ack carries the position the module had when it received the command (it has not moved yet).
  for (int i = 0; i < 6; ++i) EXPECT_FLOAT_EQ(float(r.q(i)), 0.1f + 0.01f * float(i));
  bus.step(0.01f);
  ASSERT_TRUE(arm.write(q, 10));
  pc::receive_replies(bus, 5, arm);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(r.q(i), double(bus.module(7 + i)->position()), 1e-6);
}

TEST(PowerCubeArmDriver, TwoArmsOnOneBusEachGetTheirOwnReplies) {
  pc::SimulatedBus bus;
  for (int id = 1; id <= 12; ++id) bus.add(pc::SimulatedModule(id, -2.0f, 2.0f, 1.0f, 5.0f, 0.05f * float(id)));
  pc::PowerCubeArm<6> a(bus, 1), b(bus, 7);
  ASSERT_TRUE(a.home() && b.home());
  ASSERT_TRUE(pc::receive_replies(bus, 5, a, b).complete);
  const Eigen::Matrix<double, 6, 1> q = Eigen::Matrix<double, 6, 1>::Zero();
  ASSERT_TRUE(a.write(q, 10) && b.write(q, 10));
  ASSERT_TRUE(pc::receive_replies(bus, 5, a, b).complete);
  for (int i = 0; i < 6; ++i) {
    EXPECT_FLOAT_EQ(float(a.read().q(i)), 0.05f * float(1 + i));
    EXPECT_FLOAT_EQ(float(b.read().q(i)), 0.05f * float(7 + i));
  }
}

TEST(PowerCubeArmDriver, MissingMalformedAndNotOkRepliesAreNamed) {
  pc::SimulatedBus inner = bus_with_modules(1, 5);  // module 6 is not on the bus
  TamperingBus bus(inner);
  pc::PowerCubeArm<6> arm(bus, 1);
  ASSERT_TRUE(arm.home());
  const auto h = pc::receive_replies(bus, 5, arm);
  EXPECT_FALSE(h.complete);
  EXPECT_FALSE(arm.read().ok());
  EXPECT_EQ(arm.read().message(1), "no reply from module 6");
  // A corrupted (short) ack of module 2, a dropped ack of module 3.
  bus.corrupt_id_ = 2;
  bus.drop_id_ = 3;
  ASSERT_TRUE(arm.write(Eigen::Matrix<double, 6, 1>::Zero(), 10));
  pc::receive_replies(bus, 5, arm);
  EXPECT_FALSE(arm.read().ok());
  EXPECT_EQ(arm.read().message(1), "no reply from module 3 6; malformed reply from module 2");
  EXPECT_TRUE(std::isnan(arm.read().q(2)));
  // A target beyond the soft limit: module 4 answers NOT_OK (error state); the others are fine.
  bus.corrupt_id_ = bus.drop_id_ = 0;
  inner.add(pc::SimulatedModule(6, -2.0f, 2.0f, 1.0f, 5.0f));
  inner.send(pc::encode_command(6, pc::Command::home));
  pc::CanFrame f;
  while (inner.receive(f, 0)) {
  }
  Eigen::Matrix<double, 6, 1> q = Eigen::Matrix<double, 6, 1>::Zero();
  q(3) = 3.0;
  ASSERT_TRUE(arm.write(q, 10));
  pc::receive_replies(bus, 5, arm);
  ASSERT_TRUE(arm.write(Eigen::Matrix<double, 6, 1>::Zero(), 10));  // the next period shows the error state
  pc::receive_replies(bus, 5, arm);
  EXPECT_FALSE(arm.read().ok());
  EXPECT_EQ(arm.read().message(1), "module error (NOT_OK) on module 4");
}

TEST(PowerCubeArmDriver, StrayForeignAndRefusedFramesAndBadCommands) {
  pc::SimulatedBus inner = bus_with_modules(1, 6);
  TamperingBus bus(inner);
  pc::PowerCubeArm<6> arm(bus, 1);
  ASSERT_TRUE(arm.home());
  // Another node's frame and a reply of module 20 are foreign; neither completes the arm.
  pc::CanFrame other;
  other.id = 0x321;
  other.dlc = 1;
  pc::CanFrame m20;
  m20.id = pc::kAckBase + 20;
  m20.dlc = 2;
  bus.extra_ = {other, m20};
  const auto r = pc::receive_replies(bus, 5, arm);
  EXPECT_TRUE(r.complete);
  EXPECT_EQ(r.foreign, 2);
  // A duplicate reply is stray: counted, not used.
  ASSERT_TRUE(arm.write(Eigen::Matrix<double, 6, 1>::Zero(), 10));
  pc::receive_replies(bus, 5, arm);
  pc::CanFrame dup;
  ASSERT_TRUE(arm.write(Eigen::Matrix<double, 6, 1>::Zero(), 10));
  ASSERT_TRUE(inner.receive(dup, 0));
  EXPECT_TRUE(arm.accept(dup));
  EXPECT_TRUE(arm.accept(dup));
  EXPECT_EQ(arm.stray(), 1);
  pc::receive_replies(bus, 5, arm);
  // Not finite, or a period outside 1..65535 ms: nothing is sent.
  const long sent = inner.frames_sent();
  Eigen::Matrix<double, 6, 1> q = Eigen::Matrix<double, 6, 1>::Zero();
  q(2) = std::nan("");
  EXPECT_FALSE(arm.write(q, 10));
  EXPECT_FALSE(arm.write(Eigen::Matrix<double, 6, 1>::Zero(), 0));
  EXPECT_FALSE(arm.write(Eigen::Matrix<double, 6, 1>::Zero(), 70000));
  EXPECT_EQ(inner.frames_sent(), sent);
  // An encoder's refusal (module 32 would be the broadcast id) is never put on the bus: counted, named.
  EXPECT_FALSE(bus.send(pc::encode_command(32, pc::Command::halt)));
  EXPECT_EQ(bus.refused(), 1);
  EXPECT_NE(bus.error().find("bad_module_id"), std::string::npos) << bus.error();
  EXPECT_EQ(inner.frames_sent(), sent);
  // Module ids beyond 31 cannot be addressed: the arm is not valid and sends nothing.
  pc::PowerCubeArm<6> beyond(bus, 27);
  EXPECT_FALSE(beyond.valid());
  EXPECT_FALSE(beyond.home());
  EXPECT_EQ(inner.frames_sent(), sent);
}

TEST(PowerCubeArmDriver, ReceiveIsBoundedOnABabblingBus) {
  // A bus that always has a foreign frame: receive_replies returns after at most its frame bound, incomplete.
  class Babbler : public pc::CanBus {
   public:
    using pc::CanBus::send;
    bool send(const pc::CanFrame&) override { return true; }
    bool receive(pc::CanFrame& f, int) override {
      f = pc::CanFrame{};
      f.id = 0x7FF;
      ++n;
      return true;
    }
    long n = 0;
  } bus;
  pc::PowerCubeArm<6> arm(bus, 1);
  ASSERT_TRUE(arm.write(Eigen::Matrix<double, 6, 1>::Zero(), 10));
  const auto r = pc::receive_replies(bus, 1000, arm);
  EXPECT_FALSE(r.complete);
  EXPECT_LE(bus.n, 31 * 4);
  EXPECT_EQ(r.foreign, bus.n);
  EXPECT_EQ(arm.read().message(1), "no reply from module 1 2 3 4 5 6");
}

TEST(PowerCubeArmDriver, StartsFromTheStateAndPositionsTheModulesReport) {
  pc::SimulatedBus bus = bus_with_modules(1, 6, 0.3f);
  pc::PowerCubeArm<6> arm(bus, 1);
  ASSERT_TRUE(arm.request_state());
  ASSERT_TRUE(pc::receive_replies(bus, 5, arm).complete);
  for (std::uint32_t st : arm.read().state) EXPECT_FALSE(st & pc::state_home_ok);  // not homed yet
  ASSERT_TRUE(arm.home());
  ASSERT_TRUE(pc::receive_replies(bus, 5, arm).complete);
  ASSERT_TRUE(arm.request_state());
  ASSERT_TRUE(pc::receive_replies(bus, 5, arm).complete);
  for (std::uint32_t st : arm.read().state) EXPECT_TRUE(st & pc::state_home_ok);
  ASSERT_TRUE(arm.request_positions());
  ASSERT_TRUE(pc::receive_replies(bus, 5, arm).complete);
  ASSERT_TRUE(arm.read().ok()) << arm.read().message(1);
  for (int i = 0; i < 6; ++i) EXPECT_FLOAT_EQ(float(arm.read().q(i)), 0.3f + 0.01f * float(i));
}

TEST(PowerCubeArmDriver, SocketCanImplementsTheSameInterface) {
  pc::SocketCanBus sock;
  pc::CanBus& bus = sock;  // the program holds either bus through this interface
  EXPECT_FALSE(sock.open("nosuchcan7"));
  EXPECT_NE(bus.error().find("nosuchcan7"), std::string::npos) << bus.error();
  pc::CanFrame f;
  EXPECT_FALSE(bus.receive(f, 1));
  EXPECT_EQ(bus.error(), "not open");
  pc::PowerCubeArm<6> arm(bus, 1);
  EXPECT_FALSE(arm.home());  // nothing can be sent on a closed bus
  EXPECT_EQ(bus.error(), "not open");
}

}  // namespace
