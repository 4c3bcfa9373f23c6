// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file options.hpp
/// The command line of bolt_nut: every flag, its valid range (a bad value names the flag and the range, exit 2).

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

namespace bolt_nut {

// ---- options -------------------------------------------------------------------------------------------------------
struct Options {
  unsigned seed = 1;
  double noise_mm = 0.1;         // Optotrak 3D RMS noise per marker
  double dropout = 0.0;          // probability that a marker is missing in a tracker frame
  double pitch_mm = 2.0;         // thread pitch
  double feed_speed_mm = 1.0;    // Stage-4 feed speed [mm/s]
  double feed_mm = 10.0;         // Stage-4 feed distance (bolt length 44 mm; 5 turns at 2 mm)
  double clearance_mm = 0.6;     // eq 20
  double target_mm = 0.1;        // Stage-3 adjustment target
  double period_ms = 10.0;       // control period
  double ramp_s = 0.5;           // Stage-4 speed ramps (0 = the paper's velocity steps)
  double error_scale = 1.0;      // scale of the real arms' kinematic errors
  bool adjust = true;            // run Stage 3
  bool closed_loop_feed = true;  // the adjustment layer keeps correcting during Stage 4
  int trials = 0;                // 0: one verbose run; N: seeds seed .. seed + N - 1, a table
  int fail_module = 0;           // simulation: this module (CAN id 1-12) stops answering ...
  double fail_at_s = 0.0;        // ... from this simulated time on
  double replay_hz = 100.0;      // frames per simulated second in --replay and --html
  std::string csv, svg, can, replay, html;
};

/// The longest stage the program simulates [s] (stage 4's feed time is bounded by it; every tick count is checked
/// against it), and so the most ticks any stage may have: kMaxStageSeconds / period (600,000 at 1 ms).
constexpr double kMaxStageSeconds = 600.0;
constexpr int kMaxTrials = 1000;

/// The valid range of a numeric flag: [lo, hi], or (lo, hi] when lo_open.
struct Range {
  double lo, hi;
  bool lo_open;
  const char* unit;
};
constexpr Range kNoise{0, 10, false, "mm"}, kDropout{0, 0.9, false, ""}, kPitch{0.1, 10, false, "mm"},
    kFeedSpeed{0.01, 100, false, "mm/s"}, kFeed{0.1, 40, false, "mm"}, kClearance{0, 10, true, "mm"},
    kTarget{0, 10, true, "mm"}, kPeriod{1, 30, false, "ms"}, kReplayRate{0, 1000, true, "Hz"},
    kFailAt{0, 600, false, "s"}, kRamp{0, 60, false, "s"}, kErrorScale{0, 10, false, ""};

std::string range_text(const Range& r) {
  char b[96];
  std::snprintf(b, sizeof b, "%s%g, %g]%s%s", r.lo_open ? "(" : "[", r.lo, r.hi, *r.unit ? " " : "", r.unit);
  return b;
}

void usage() {
  struct Row {
    const char* flag;
    const char* what;
    std::string range;
    const char* def;
  };
  const Row rows[] = {
      {"--seed N", "kinematic-error and noise seed", "integer [0, 4294967295]", "1"},
      {"--noise MM", "Optotrak noise, 3D RMS per marker", range_text(kNoise), "0.1"},
      {"--dropout P", "probability that a marker is missing in a frame", range_text(kDropout), "0"},
      {"--pitch MM", "thread pitch", range_text(kPitch), "2"},
      {"--feed-speed MM", "Stage-4 feed speed", range_text(kFeedSpeed), "1"},
      {"--feed MM", "Stage-4 feed distance", range_text(kFeed), "10"},
      {"--clearance MM", "bolt/nut clearance, eq 20", range_text(kClearance), "0.6"},
      {"--target MM", "Stage-3 misalignment target", range_text(kTarget), "0.1"},
      {"--period MS", "control period, whole milliseconds", range_text(kPeriod), "10"},
      {"--ramp S", "Stage-4 speed ramp time (see below)", range_text(kRamp), "0.5"},
      {"--error-scale X", "scale of the real arms' kinematic errors", range_text(kErrorScale), "1"},
  };
  std::printf("bolt_nut: the paper's bolt-nut assembly by two cooperating PowerCube arms, simulated.\n\n");
  for (const Row& r : rows) std::printf("  %-17s %-48s %-24s (default %s)\n", r.flag, r.what, r.range.c_str(), r.def);
  std::printf(
      "  --trials N        run seeds seed .. seed+N-1 (N in [1, %d]) and print a table instead of one report\n"
      "  --no-adjust       skip Stage 3 (the open-loop misalignment then jams the feed)\n"
      "  --open-loop-feed  the paper's procedure: adjust once in Stage 3, then screw open loop\n"
      "  --can IFACE       drive real PowerCube modules 1-12 over SocketCAN interface IFACE (e.g. can0), paced in\n"
      "                    real time; the tracker stays simulated, fed by the joint positions the modules report\n"
      "  --fail-module ID  simulation: module ID (CAN id 1-12) stops answering from --fail-at S [0, 600] s on\n"
      "  --csv FILE        write every tick (time, stage, joints, tool positions, misalignment, residual)\n"
      "  --svg DIR         write misalignment.svg, fig6_master.svg, fig7_slave.svg, rmrc.svg,\n"
      "                    joint_speeds_master.svg, joint_speeds_slave.svg\n"
      "                    into DIR (with --trials: trials.svg, the histogram of the misalignments)\n"
      "  --replay FILE     write the run as a recording for coopkin's viewer (JSON, docs/viewer.md)\n"
      "  --html FILE       write the viewer page with the recording in it (open it in a browser, no network)\n"
      "  --replay-rate HZ  frames per simulated second in --replay and --html, in (0, 1000] (default 100): a\n"
      "                    frame every round(1 / (HZ x period)) ticks, at least every tick, and the last tick\n"
      "  --help            this text\n\n"
      "The feed time, feed / feed-speed + 2 ramp, must not exceed %.0f s (the longest stage the program runs).\n"
      "Exit status: 0 assembled; 2 a usage error; 3 not assembled (a jam, too few valid marker frames, a failed\n"
      "stage 3-5); 1 any other failure (registration, stages 1-2, the CAN bus, an output file or stdout that cannot\n"
      "be written). With --trials: 0 when every trial assembled, else 1 when a trial exited 1, else 3.\n"
      "The feed's spin (eq 18) must stay within the slave wrist's speed limit and reach it within --ramp under its\n"
      "acceleration limit (at the defaults --ramp >= 0.19 s).\n",
      kMaxTrials, kMaxStageSeconds);
}

[[noreturn]] void usage_error(const std::string& message) {
  std::fprintf(stderr, "bolt_nut: %s (see --help)\n", message.c_str());
  std::exit(2);
}

bool parse(int argc, char** argv, Options& o) {
  bool fail_at_given = false, replay_rate_given = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&](const char* what) -> const char* {
      if (i + 1 >= argc) usage_error(std::string(what) + " needs a value");
      return argv[++i];
    };
    auto num = [&](const char* what, const Range& r) {
      const char* s = next(what);
      char* end = nullptr;
      const double v = std::strtod(s, &end);
      const bool number = end != s && *end == '\0' && !std::isnan(v);  // +-inf and overflow: out of range
      if (!number || !(r.lo_open ? v > r.lo : v >= r.lo) || !(v <= r.hi))
        usage_error(std::string(what) + ": '" + s + "' is " + (number ? "out of range" : "not a number") +
                    "; valid: " + range_text(r));
      return v;
    };
    if (a == "--help" || a == "-h") {
      usage();
      std::exit(0);
    } else if (a == "--seed") {
      const char* s = next("--seed");
      // Digits only (no sign, no fraction, no exponent), at most 4294967295.
      bool digits = *s != '\0' && std::strlen(s) <= 10;
      for (const char* c = s; *c && digits; ++c) digits = *c >= '0' && *c <= '9';
      const unsigned long long v = digits ? std::strtoull(s, nullptr, 10) : 0ull;
      if (!digits || v > 4294967295ull)
        usage_error(std::string("--seed: '") + s + "' is not an integer in [0, 4294967295]");
      o.seed = static_cast<unsigned>(v);
    } else if (a == "--noise")
      o.noise_mm = num("--noise", kNoise);
    else if (a == "--dropout")
      o.dropout = num("--dropout", kDropout);
    else if (a == "--pitch")
      o.pitch_mm = num("--pitch", kPitch);
    else if (a == "--feed-speed")
      o.feed_speed_mm = num("--feed-speed", kFeedSpeed);
    else if (a == "--feed")
      o.feed_mm = num("--feed", kFeed);
    else if (a == "--clearance")
      o.clearance_mm = num("--clearance", kClearance);
    else if (a == "--target")
      o.target_mm = num("--target", kTarget);
    else if (a == "--period") {
      o.period_ms = num("--period", kPeriod);
      if (o.period_ms != std::floor(o.period_ms))  // the modules take the FSTEP time in whole milliseconds
        usage_error(std::string("--period: '") + argv[i] +
                    "' is not a whole number of milliseconds; valid: " + range_text(kPeriod));
    } else if (a == "--fail-at") {
      o.fail_at_s = num("--fail-at", kFailAt);
      fail_at_given = true;
    } else if (a == "--fail-module") {
      const char* v = next("--fail-module");
      char* end = nullptr;
      const long id = std::strtol(v, &end, 10);
      if (end == v || *end != '\0' || id < 1 || id > 12)
        usage_error(std::string("--fail-module: '") + v + "' is not a module id in [1, 12]");
      o.fail_module = static_cast<int>(id);
    } else if (a == "--ramp")
      o.ramp_s = num("--ramp", kRamp);
    else if (a == "--error-scale")
      o.error_scale = num("--error-scale", kErrorScale);
    else if (a == "--no-adjust")
      o.adjust = false;
    else if (a == "--open-loop-feed")
      o.closed_loop_feed = false;
    else if (a == "--trials") {
      const char* s = next("--trials");
      char* end = nullptr;
      errno = 0;
      const long v = std::strtol(s, &end, 10);
      if (end == s || *end != '\0' || errno != 0 || v < 1 || v > kMaxTrials)
        usage_error(std::string("--trials: '") + s + "' is not an integer in [1, " + std::to_string(kMaxTrials) + "]");
      o.trials = static_cast<int>(v);
    } else if (a == "--can") {
      o.can = next("--can");
      if (o.can.empty() || o.can.size() >= 16)
        usage_error("--can: '" + o.can + "' is not a network interface name (1 to 15 characters)");
    } else if (a == "--csv")
      o.csv = next("--csv");
    else if (a == "--svg")
      o.svg = next("--svg");
    else if (a == "--replay" || a == "--html") {
      (a == "--replay" ? o.replay : o.html) = next(a.c_str());
      if ((a == "--replay" ? o.replay : o.html).empty()) usage_error(a + " needs a file name");
    } else if (a == "--replay-rate") {
      o.replay_hz = num("--replay-rate", kReplayRate);
      replay_rate_given = true;
    } else {
      std::fprintf(stderr, "bolt_nut: unknown option '%s' (see --help)\n", a.c_str());
      return false;
    }
  }
  if (!o.can.empty() && o.period_ms < 7)
    usage_error("--can needs --period 7 ms or more: 24 frames of about 130 bits take 6.2 ms at 500 kbit/s");
  if (!o.can.empty() && o.fail_module > 0) usage_error("--fail-module simulates a fault: it takes no --can");
  if (fail_at_given && o.fail_module == 0)
    usage_error("--fail-at needs --fail-module ID: the time from which that simulated module stops answering");
  if (replay_rate_given && o.replay.empty() && o.html.empty())
    usage_error("--replay-rate needs --replay FILE or --html FILE: it sets their frame rate");
  if (o.trials > 0 && (!o.csv.empty() || !o.can.empty() || !o.replay.empty() || !o.html.empty()))
    usage_error("--trials runs many simulated seeds: it takes neither --csv, --replay, --html nor --can");
  if (o.seed > 4294967295ull - unsigned(o.trials > 0 ? o.trials - 1 : 0))
    usage_error("--seed + --trials - 1 exceeds 4294967295");
  // Checked here, from the flags alone (not from ScrewFeedProfile): an upper bound of the feed time.
  const double feed_time = o.feed_mm / o.feed_speed_mm + 2 * o.ramp_s;
  if (!(feed_time <= kMaxStageSeconds)) {
    char b[200];
    std::snprintf(b, sizeof b, "--feed / --feed-speed + 2 --ramp = %g s exceeds the longest stage, %.0f s", feed_time,
                  kMaxStageSeconds);
    usage_error(b);
  }
  return true;
}

}  // namespace bolt_nut
