// SPDX-License-Identifier: BSD-3-Clause
// End-to-end runs of examples/bolt_nut: three seeds complete within the clearance (adjusted misalignment <= the
// target, closed-chain residual <= 1e-6 during cooperation, turns = feed / pitch); without adjustment the feed
// jams and the program exits non-zero; the SVG plots parse as XML and hold the expected series; the CSV has
// every tick. The issue-11 regressions: marker dropout never hides a jam, every flag is range-checked (exit 2, a
// message naming the flag and its range), and a failed output file or stdout fails the program.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <sys/wait.h>

#include <tinyxml.h>

#ifndef BOLT_NUT_EXE
#error "BOLT_NUT_EXE must name the bolt_nut executable"
#endif

namespace {

struct Outcome {
  int status;
  std::string out;
};

Outcome run_shell(const std::string& cmd) {
  FILE* p = popen(cmd.c_str(), "r");
  Outcome r{-1, {}};
  if (!p) return r;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

Outcome run(const std::string& args) { return run_shell(std::string(BOLT_NUT_EXE) + " " + args + " 2>&1"); }

double last_number_after(const std::string& text, const std::string& label) {
  const std::regex re(label + R"(\s+([0-9.eE+-]+))");
  double v = -1;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator(); ++it)
    v = std::stod((*it)[1]);
  return v;
}

class BoltNut : public ::testing::TestWithParam<int> {};

TEST_P(BoltNut, CompletesWithinTheClearance) {
  const Outcome r = run("--seed " + std::to_string(GetParam()));
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("ASSEMBLED"), std::string::npos);
  EXPECT_EQ(r.out.find("NOT ASSEMBLED"), std::string::npos) << r.out;
  const double adjusted = last_number_after(r.out, R"(after RMRC iteration [0-9]+)");
  EXPECT_GT(adjusted, 0.0) << r.out;
  EXPECT_LE(adjusted, 0.1) << r.out;  // mm, the default target
  const std::regex res(R"(max closed-chain residual, stage [^\n]*?\s([0-9.]+e[+-][0-9]+))");
  int stages = 0;
  for (auto it = std::sregex_iterator(r.out.begin(), r.out.end(), res); it != std::sregex_iterator(); ++it) {
    EXPECT_LE(std::stod((*it)[1]), 1e-6) << (*it)[0];
    ++stages;
  }
  EXPECT_EQ(stages, 2) << "stages 2 and 4 cooperate";
  EXPECT_NEAR(last_number_after(r.out, "turns made"), 10.0 / 2.0, 1e-3);
  const double feed_mis = last_number_after(r.out, "max misalignment during the feed");
  EXPECT_GE(feed_mis, 0.0) << r.out;  // found
  EXPECT_LT(feed_mis, 0.6);
}
INSTANTIATE_TEST_SUITE_P(Seeds, BoltNut, ::testing::Values(1, 2, 3));

TEST(BoltNutJam, WithoutAdjustmentTheFeedJams) {
  const Outcome r = run("--no-adjust");
  EXPECT_NE(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("JAM"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("NOT ASSEMBLED"), std::string::npos);
}

TEST(BoltNutOptions, OtherPitchAndBadFlags) {
  const Outcome r = run("--pitch 1.5 --feed 6");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NEAR(last_number_after(r.out, "turns made"), 4.0, 1e-3);
  EXPECT_EQ(run("--pitch -1").status, 2);
  EXPECT_EQ(run("--bogus").status, 2);
  const Outcome h = run("--help");
  EXPECT_EQ(h.status, 0);
  EXPECT_NE(h.out.find("--seed"), std::string::npos);
  EXPECT_NE(h.out.find("(default 0.1)"), std::string::npos);
}

TEST(BoltNutOutputs, SvgParsesAndCsvHasEveryTick) {
  const std::string dir = ::testing::TempDir() + "/bolt_nut_svg";
  ASSERT_EQ(std::system(("mkdir -p " + dir).c_str()), 0);
  const std::string csv = dir + "/ticks.csv";
  const Outcome r = run("--svg " + dir + " --csv " + csv);
  ASSERT_EQ(r.status, 0) << r.out;
  for (const char* name : {"fig6_master.svg", "fig7_slave.svg", "rmrc.svg", "misalignment.svg",
                           "joint_speeds_master.svg", "joint_speeds_slave.svg"}) {
    TiXmlDocument doc((dir + "/" + name).c_str());
    ASSERT_TRUE(doc.LoadFile()) << name << ": " << doc.ErrorDesc();
    const TiXmlElement* root = doc.RootElement();
    ASSERT_NE(root, nullptr);
    EXPECT_STREQ(root->Value(), "svg");
    std::vector<std::string> ids;
    int bands = 0, hlines = 0;
    for (const TiXmlElement* g = root->FirstChildElement("g"); g; g = g->NextSiblingElement("g")) {
      const char* cls = g->Attribute("class");
      if (!cls) continue;
      if (std::string(cls) == "series") {
        ids.push_back(g->Attribute("id"));
        const TiXmlElement* pl = g->FirstChildElement("polyline");
        ASSERT_NE(pl, nullptr);
        EXPECT_GT(std::string(pl->Attribute("points")).size(), 10u);
      }
      if (std::string(cls) == "band") ++bands;
      if (std::string(cls) == "hline") ++hlines;
    }
    const std::string n = name;
    if (n == "rmrc.svg") {
      EXPECT_EQ(ids, std::vector<std::string>({"misalignment"}));
      EXPECT_EQ(hlines, 2);  // clearance and target
    } else if (n == "misalignment.svg") {
      EXPECT_EQ(ids, std::vector<std::string>({"measured (per frame)", "true"}));
      EXPECT_EQ(hlines, 2);  // clearance and target
      EXPECT_EQ(bands, 3);   // stages 2, 3 and 4
    } else if (n.rfind("joint_speeds", 0) == 0) {
      EXPECT_EQ(ids.size(), 6u);
      EXPECT_EQ(hlines, 1);  // the limit
      EXPECT_EQ(bands, 5);
    } else {
      EXPECT_EQ(ids, std::vector<std::string>({"X", "Y", "Z"}));
      EXPECT_EQ(bands, 5);  // the five stages
    }
  }
  std::ifstream in(csv);
  std::string header, line;
  ASSERT_TRUE(std::getline(in, header));
  EXPECT_EQ(header.rfind("t,stage,qm1", 0), 0u);
  int rows = 0;
  while (std::getline(in, line)) ++rows;
  EXPECT_GT(rows, 3000);
}

// Regression: a tick whose markers were not visible had a NaN misalignment; one NaN made the 10-tick
// average NaN and "NaN > clearance" is false, so with 30 % dropout and --clearance 0.08 the run printed ASSEMBLED
// where the same run without dropout jams. Unmeasured ticks are now skipped; too few measured ones fail the stage.
TEST(BoltNutDropout, NanMarkerFramesAreSkippedSoDropoutNeverHidesAJam) {
  const Outcome clean = run("--clearance 0.08");
  EXPECT_EQ(clean.status, 3) << clean.out;
  EXPECT_NE(clean.out.find("JAM"), std::string::npos) << clean.out;
  const Outcome drop = run("--dropout 0.3 --clearance 0.08");
  EXPECT_EQ(drop.status, 3) << drop.out;
  EXPECT_NE(drop.out.find("NOT ASSEMBLED"), std::string::npos) << drop.out;
  EXPECT_TRUE(drop.out.find("JAM") != std::string::npos ||
              drop.out.find("too few valid marker frames") != std::string::npos)
      << drop.out;
  EXPECT_EQ(drop.out.find("nan"), std::string::npos) << "no NaN reaches the report: " << drop.out;
}

TEST(BoltNutDropout, TooFewValidMarkerFramesSaySoAndFailTheStage) {
  // 40 % dropout: both tools need 3 of 4 markers, a frame is measured with probability (0.6^4 + 4 0.4 0.6^3)^2 =
  // 0.23; on seed 3 stage 3 still measures (averages), and in the feed 0.21 s pass without a measured frame.
  const Outcome r = run("--seed 3 --dropout 0.4");
  EXPECT_EQ(r.status, 3) << r.out;
  EXPECT_NE(r.out.find("stage 4: too few valid marker frames"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("no tracker frame had both tools measured for 0.21 s (at most 0.20 s)"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("NOT ASSEMBLED"), std::string::npos) << r.out;
}

// Regression: the feed is robust to dropouts (unmeasured frames are skipped, the jam check averages measured ones):
// with 20 % dropout every one of seeds 1-20 assembles.
TEST(BoltNutDropout, TwentyPercentDropoutAssemblesOnSeeds1To20) {
#ifdef BOLT_NUT_SANITIZED  // seeds 1-5 there: the memory is the question, the 20 seeds run in the plain builds
  const Outcome r = run("--trials 5 --dropout 0.2");
  const char* all = "5 / 5 (100.0 %)";
#else
  const Outcome r = run("--trials 20 --dropout 0.2");
  const char* all = "20 / 20 (100.0 %)";
#endif
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find(all), std::string::npos) << r.out;
}

// Regression: --ramp -1 "assembled" with 0 mm fed.
TEST(BoltNutFlags, NegativeRampIsRefusedNotAssembledWithZeroFeed) {
  const Outcome r = run("--ramp -1");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--ramp: '-1' is out of range; valid: [0, 60] s"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("ASSEMBLED"), std::string::npos) << r.out;
}

// Regression: --feed 1e9, --feed-speed 1e-300, --ramp 1e9 overflowed the stage-4 tick count (UB) and
// skipped stage 4 with exit 0.
TEST(BoltNutFlags, HugeFeedTinySpeedOrHugeRampIsRefusedNotATickCountOverflow) {
  for (const char* a : {"--feed 1e9", "--feed-speed 1e-300", "--ramp 1e9"}) {
    const Outcome r = run(a);
    EXPECT_EQ(r.status, 2) << a << "\n" << r.out;
    const std::string flag = std::string(a).substr(0, std::string(a).find(' '));
    EXPECT_NE(r.out.find("bolt_nut: " + flag + ": "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("out of range; valid: "), std::string::npos) << r.out;
  }
  // In range one by one, but the feed would last longer than the longest stage the program runs (600 s).
  const Outcome r = run("--feed 40 --feed-speed 0.01");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("exceeds the longest stage, 600 s"), std::string::npos) << r.out;
}

// Regression: --seed -1 / 1e20 / 1.5 were accepted (cast to unsigned).
TEST(BoltNutFlags, SeedMustBeAnUnsigned32BitInteger) {
  for (const char* v : {"-1", "1e20", "1.5", "4294967296", "", "0x10", "+3", " 7"}) {
    const Outcome r = run(std::string("--seed '") + v + "'");
    EXPECT_EQ(r.status, 2) << v << "\n" << r.out;
    EXPECT_NE(r.out.find("--seed: '" + std::string(v) + "' is not an integer in [0, 4294967295]"), std::string::npos)
        << r.out;
  }
}

// Regression: --error-scale -1 was accepted.
TEST(BoltNutFlags, NegativeErrorScaleIsRefused) {
  const Outcome r = run("--error-scale -1");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--error-scale: '-1' is out of range; valid: [0, 10]"), std::string::npos) << r.out;
}

// Every numeric flag: below, above and not a number are usage errors naming the flag and its valid range.
TEST(BoltNutFlags, EveryNumericFlagIsRangeCheckedWithItsRangeInTheMessage) {
  struct Case {
    const char* flag;
    const char* below;
    const char* above;
    const char* range;
  };
  for (const Case& c :
       {Case{"--noise", "-0.01", "10.5", "[0, 10] mm"}, Case{"--dropout", "-0.1", "0.95", "[0, 0.9]"},
        Case{"--pitch", "0.05", "11", "[0.1, 10] mm"}, Case{"--feed-speed", "0.001", "101", "[0.01, 100] mm/s"},
        Case{"--feed", "0.05", "41", "[0.1, 40] mm"}, Case{"--clearance", "0", "11", "(0, 10] mm"},
        Case{"--target", "-1", "11", "(0, 10] mm"}, Case{"--period", "0.5", "31", "[1, 30] ms"},
        Case{"--ramp", "-0.1", "61", "[0, 60] s"}, Case{"--error-scale", "-1", "11", "[0, 10]"}}) {
    for (const char* v : {c.below, c.above, "nan", "inf", "x1", "1e999"}) {
      const Outcome r = run(std::string(c.flag) + " " + v);
      EXPECT_EQ(r.status, 2) << c.flag << " " << v << "\n" << r.out;
      EXPECT_NE(r.out.find(std::string("bolt_nut: ") + c.flag + ": '" + v + "' is "), std::string::npos) << r.out;
      EXPECT_NE(r.out.find(std::string("valid: ") + c.range), std::string::npos) << r.out;
    }
    EXPECT_EQ(run(c.flag).status, 2) << c.flag << " without a value";
  }
}

// Regression: --csv /dev/full printed "wrote" and exited 0. Writes and close are checked.
TEST(BoltNutOutputs, CsvToAFullDeviceFailsInsteadOfSayingWrote) {
  const Outcome r = run("--csv /dev/full");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("bolt_nut: writing /dev/full failed: No space left on device"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("wrote /dev/full"), std::string::npos) << r.out;
}

TEST(BoltNutOutputs, SvgIntoAMissingDirectoryOrStdoutToAFullDeviceFails) {
  const Outcome svg = run("--svg " + ::testing::TempDir() + "/bolt_nut_no_such_dir/x");
  EXPECT_EQ(svg.status, 1) << svg.out;
  EXPECT_NE(svg.out.find("fig6_master.svg failed: No such file or directory"), std::string::npos) << svg.out;
  EXPECT_EQ(svg.out.find("wrote "), std::string::npos) << svg.out;
  // stderr into the pipe, stdout (the report) into /dev/full.
  const Outcome out = run_shell(std::string(BOLT_NUT_EXE) + " 2>&1 >/dev/full");
  EXPECT_EQ(out.status, 1) << out.out;
  EXPECT_NE(out.out.find("writing the report to stdout failed"), std::string::npos) << out.out;
}

// Regression: the closed-loop feed keeps the true misalignment within 0.1 mm throughout the feed on seeds 1-20
// (0.1 mm RMS tracker noise); the paper's open-loop procedure does not (its drift is what the closed loop removes).
double true_feed_max(const std::string& out) {
  const std::regex re(R"(max misalignment during the feed\s+[0-9.]+ mm \(true ([0-9.]+) mm\))");
  std::smatch m;
  return std::regex_search(out, m, re) ? std::stod(m[1]) : -1;
}
TEST(BoltNutClosedLoopFeed, TrueMisalignmentWithinATenthOfAMillimetreOnSeeds1To20) {
#ifdef BOLT_NUT_SANITIZED  // seeds 1-5 there (seed 1's open loop drifts to 0.134 mm): the plain builds run all 20
  const int kSeeds = 5;
#else
  const int kSeeds = 20;
#endif
  double worst = 0, worst_open = 0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const Outcome r = run("--seed " + std::to_string(seed));
    ASSERT_EQ(r.status, 0) << r.out;
    EXPECT_NE(r.out.find("closed-loop feed"), std::string::npos);
    const double t = true_feed_max(r.out);
    ASSERT_GE(t, 0.0) << r.out;
    EXPECT_LT(t, 0.1) << "seed " << seed << "\n" << r.out;  // printed to 0.1 um
    worst = std::max(worst, t);
    const Outcome o = run("--open-loop-feed --seed " + std::to_string(seed));
    ASSERT_EQ(o.status, 0) << o.out;
    EXPECT_NE(o.out.find("open-loop feed"), std::string::npos);
    worst_open = std::max(worst_open, true_feed_max(o.out));
  }
  EXPECT_GT(worst_open, 0.1) << "the open-loop feed drifts beyond 0.1 mm on some seed (else the test shows nothing)";
  std::printf("worst true misalignment during the feed, seeds 1-%d: closed loop %.3f mm, open loop %.3f mm\n", kSeeds,
              worst, worst_open);
}

// --trials N: a table over N seeds and an SVG histogram; the flag's range and its exclusions are checked.
TEST(BoltNutTrials, TableAndHistogram) {
  const std::string dir = ::testing::TempDir() + "/bolt_nut_trials";
  ASSERT_EQ(std::system(("mkdir -p " + dir).c_str()), 0);
  const Outcome r = run("--trials 5 --seed 3 --svg " + dir);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("5 trials, seeds 3 .. 7, closed-loop feed"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("assembled                                      5 / 5 (100.0 %)"), std::string::npos) << r.out;
  for (const char* row : {"open-loop misalignment, measured", "after adjustment, true", "max during the feed, true",
                          "RMRC iterations", "solve time per tick"})
    EXPECT_NE(r.out.find(row), std::string::npos) << row << "\n" << r.out;
  TiXmlDocument doc((dir + "/trials.svg").c_str());
  ASSERT_TRUE(doc.LoadFile()) << doc.ErrorDesc();
  int groups = 0, bars = 0, marks = 0;
  for (const TiXmlElement* g = doc.RootElement()->FirstChildElement("g"); g; g = g->NextSiblingElement("g")) {
    const std::string cls = g->Attribute("class") ? g->Attribute("class") : "";
    if (cls == "mark") ++marks;
    if (cls != "group") continue;
    ++groups;
    int height = 0;  // the bars of a group count every trial once (each value falls in one bin)
    for (const TiXmlElement* b = g->FirstChildElement("rect"); b; b = b->NextSiblingElement("rect")) ++bars, ++height;
    EXPECT_GE(height, 1);
  }
  EXPECT_EQ(groups, 3);
  EXPECT_GE(bars, 3);
  EXPECT_EQ(marks, 2);  // target and clearance
  // A trial that does not assemble is named and fails the run (exit 3).
  const Outcome j = run("--trials 2 --no-adjust");
  EXPECT_EQ(j.status, 3) << j.out;
  EXPECT_NE(j.out.find("seed 1: NOT ASSEMBLED (exit 3): stage 4: JAM"), std::string::npos) << j.out;
  EXPECT_NE(j.out.find("0 / 2"), std::string::npos) << j.out;
  // A hardware failure in any trial makes the trials exit 1, as the single run does; aborted feeds are no feeds.
  const Outcome h = run("--trials 2 --fail-module 9 --fail-at 40");
  EXPECT_EQ(h.status, 1) << h.out;
  EXPECT_NE(h.out.find("seed 1: NOT ASSEMBLED (exit 1): stage 4: FSTEP_ACK: no reply from module 9"), std::string::npos)
      << h.out;
  EXPECT_TRUE(std::regex_search(h.out, std::regex(R"(max during the feed, true +none)"))) << h.out;
  // Trials that never fed or never measured leave those rows, not zeros.
  const Outcome d = run("--trials 2 --dropout 0.5");
  EXPECT_EQ(d.status, 3) << d.out;
  EXPECT_TRUE(std::regex_search(d.out, std::regex(R"(max during the feed, true +none)"))) << d.out;
  EXPECT_NE(d.out.find("0 / 2"), std::string::npos) << d.out;
  for (const char* v : {"0", "-1", "1001", "x", "2.5", ""}) {
    const Outcome b = run(std::string("--trials '") + v + "'");
    EXPECT_EQ(b.status, 2) << v << "\n" << b.out;
    EXPECT_NE(b.out.find("--trials: '" + std::string(v) + "' is not an integer in [1, 1000]"), std::string::npos)
        << b.out;
  }
  EXPECT_EQ(run("--trials 2 --csv /tmp/x.csv").status, 2);
  EXPECT_EQ(run("--trials 2 --seed 4294967295").status, 2);
}

// --can IFACE runs the same program over SocketCAN. Without modules it cannot be tested here; everything up to the
// socket is: a missing interface is named and fails the program (exit 1), a bad interface name is a usage error.
TEST(BoltNutCan, AMissingInterfaceIsNamedAndFails) {
  const Outcome r = run("--can nosuchcan7");
  EXPECT_EQ(r.status, 1) << r.out;
  // Named whichever way it fails: no such interface, or (here) a kernel without CAN sockets at all.
  EXPECT_NE(r.out.find("--can nosuchcan7: CAN interface 'nosuchcan7'"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("ASSEMBLED"), std::string::npos) << r.out;
  EXPECT_EQ(run("--can ''").status, 2);
  EXPECT_EQ(run("--can abcdefghijklmnopq").status, 2);
  const Outcome fast = run("--can can0 --period 5");  // the bus cannot carry 24 frames in 5 ms
  EXPECT_EQ(fast.status, 2) << fast.out;
  EXPECT_NE(fast.out.find("--can needs --period 7 ms or more"), std::string::npos) << fast.out;
}

// A module that stops answering is named by the servo layer and fails the program with exit 1 (a hardware failure,
// not a failed assembly), in any stage; at HOME too.
TEST(BoltNutServo, AModuleThatStopsAnsweringIsNamedAndExits1) {
  const Outcome r = run("--fail-module 9 --fail-at 40");  // simulated time 40 s is in the feed (stage 4)
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("stage 4: FSTEP_ACK: no reply from module 9"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("NOT ASSEMBLED"), std::string::npos) << r.out;
  const Outcome h = run("--fail-module 3 --fail-at 0");
  EXPECT_EQ(h.status, 1) << h.out;
  EXPECT_NE(h.out.find("HOME: no reply from module 3"), std::string::npos) << h.out;
  const Outcome alone = run("--fail-at 40");  // a time without a module did nothing before: now refused
  EXPECT_EQ(alone.status, 2) << alone.out;
  EXPECT_NE(alone.out.find("--fail-at needs --fail-module ID"), std::string::npos) << alone.out;
  for (const char* v : {"0", "13", "x", "-1"}) {
    const Outcome b = run(std::string("--fail-module ") + v);
    EXPECT_EQ(b.status, 2) << v << "\n" << b.out;
    EXPECT_NE(b.out.find("is not a module id in [1, 12]"), std::string::npos) << b.out;
  }
}

// Stage 3 that does not reach its target is a failed stage (exit 3, no feed), not an assembly.
TEST(BoltNutStage3, ATargetNeverReachedFailsTheStage) {
  const Outcome r = run("--target 0.001");
  EXPECT_EQ(r.status, 3) << r.out;
  EXPECT_NE(r.out.find("stage 3: the misalignment did not reach the target: rmrc_loop_until not_converged after 15 "
                       "iterations"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("(target 0.001 mm)"), std::string::npos) << r.out;
  // the test is the misalignment plus two standard errors: the message shows the margin it compared
  EXPECT_TRUE(std::regex_search(
      r.out,
      std::regex(R"(misalignment [0-9.]+ mm \+ 2 x its standard error [0-9.]+ mm = [0-9.]+ mm \(target 0\.001 mm\))")))
      << r.out;
  EXPECT_TRUE(std::regex_search(r.out, std::regex(R"(the feed \(stage 4\) +not completed)"))) << r.out;
}

// A run that fails before the adjustment still writes every plot (an empty history is an empty plot, not a loop
// that never ends) and prints no NaN.
TEST(BoltNutOutputs, PlotsOfARunThatFailedEarlyAreWrittenAndParse) {
  const std::string dir = ::testing::TempDir() + "/bolt_nut_svg_fail";
  ASSERT_EQ(std::system(("mkdir -p " + dir).c_str()), 0);
  const Outcome r = run("--dropout 0.5 --svg " + dir);
  EXPECT_EQ(r.status, 3) << r.out;
  EXPECT_NE(r.out.find("stage 3: too few valid marker frames"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("nan"), std::string::npos) << r.out;
  EXPECT_TRUE(std::regex_search(r.out, std::regex(R"(open-loop misalignment \(paper: 6\.7 mm\) +not measured)")))
      << r.out;
  for (const char* name : {"fig6_master.svg", "rmrc.svg", "misalignment.svg"}) {
    TiXmlDocument doc((dir + "/" + name).c_str());
    EXPECT_TRUE(doc.LoadFile()) << name << ": " << doc.ErrorDesc();
  }
}

TEST(BoltNutFlags, PeriodIsWholeMilliseconds) {
  const Outcome r = run("--period 2.5");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--period: '2.5' is not a whole number of milliseconds; valid: [1, 30] ms"), std::string::npos)
      << r.out;
  const Outcome ok = run("--period 5");
  EXPECT_EQ(ok.status, 0) << ok.out;
}

// The feed the flags ask for must be one the nut's wrist can follow (eq 18 spin within its speed limit, reached
// within the ramp under its acceleration limit): otherwise a usage error, not 36 s of simulation and a failed solve.
TEST(BoltNutFlags, AFeedTheWristCannotFollowIsRefused) {
  const Outcome r0 = run("--ramp 0");
  EXPECT_EQ(r0.status, 2) << r0.out;
  EXPECT_NE(r0.out.find("--ramp 0 s: reaching 3.14 rad/s of spin needs at least 0.188 s"), std::string::npos) << r0.out;
  const Outcome v = run("--feed-speed 100");
  EXPECT_EQ(v.status, 2) << v.out;
  EXPECT_NE(v.out.find("spins the nut at 314 rad/s (eq 18), beyond the slave wrist's 6.28 rad/s"), std::string::npos)
      << v.out;
  EXPECT_EQ(run("--ramp 0.19").status, 0);
}

// The largest kinematic errors the flags allow: the closed loop keeps the assembly within the clearance, and the
// feed distance is the plan's (the correction moves the bolt across the nut axis, not along the feed).
TEST(BoltNutClosedLoopFeed, LargestErrorScaleAssembles) {
  const Outcome r = run("--error-scale 10");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NEAR(last_number_after(r.out, "feed distance"), 10.0, 1e-3) << r.out;
}

// The numbers docs/bolt_nut.md and the README print for the default run (seed 1) and the paper's procedure, with
// every compiler (the simulated arms are drawn in a fixed order, see plant.hpp).
TEST(BoltNutDocs, DefaultRunReproducesTheDocumentedNumbers) {
  const Outcome r = run("");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("open-loop misalignment (measured) 6.548 mm, true 6.565 mm"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("RMRC iteration  1: misalignment 0.046 mm (true 0.035 mm)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("max misalignment 0.107 mm (true 0.037 mm)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("RMS fit error 1.024 mm"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("min distance between the arms 333.7 mm"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("min distance between the arms 40.6 mm"), std::string::npos) << r.out;
  const Outcome o = run("--open-loop-feed");
  ASSERT_EQ(o.status, 0) << o.out;
  EXPECT_NE(o.out.find("max misalignment 0.175 mm (true 0.134 mm)"), std::string::npos) << o.out;
#ifdef BOLT_NUT_SANITIZED
  GTEST_SKIP() << "the N = 100 trials tables are checked by the builds without sanitizers";
#endif
  const Outcome t = run("--trials 100");
  ASSERT_EQ(t.status, 0) << t.out;
  for (const char* row :
       {"100 / 100 (100.0 %)", "open-loop misalignment, measured                    7.650     15.838     21.894 mm",
        "after adjustment, true                              0.023      0.047      0.077 mm",
        "max during the feed, true                           0.031      0.048      0.077 mm"})
    EXPECT_NE(t.out.find(row), std::string::npos) << row << "\n" << t.out;
  const Outcome to = run("--trials 100 --open-loop-feed");
  ASSERT_EQ(to.status, 0) << to.out;
  EXPECT_NE(to.out.find("max during the feed, true                           0.108      0.218      0.273 mm"),
            std::string::npos)
      << to.out;
}

}  // namespace

// The viewer outputs (docs/viewer.md): --replay writes the recording, --html the page; their flags are checked.
TEST(BoltNutReplay, FlagsAreCheckedAndAnUnwritableRecordingFails) {
  const Outcome rate = run("--replay-rate 0 --replay x.json");
  EXPECT_EQ(rate.status, 2) << rate.out;
  EXPECT_NE(rate.out.find("--replay-rate: '0' is out of range; valid: (0, 1000] Hz"), std::string::npos) << rate.out;
  for (const char* bad : {"-5", "nan", "1e9", "fast"}) {
    const Outcome r = run(std::string("--replay x.json --replay-rate ") + bad);
    EXPECT_EQ(r.status, 2) << bad << ": " << r.out;
    EXPECT_NE(r.out.find("valid: (0, 1000] Hz"), std::string::npos) << r.out;
  }
  const Outcome alone = run("--replay-rate 50");
  EXPECT_EQ(alone.status, 2) << alone.out;
  EXPECT_NE(alone.out.find("--replay-rate needs --replay FILE or --html FILE"), std::string::npos) << alone.out;
  const Outcome trials = run("--trials 2 --html x.html");
  EXPECT_EQ(trials.status, 2) << trials.out;
  const Outcome full = run("--replay /dev/full");
  EXPECT_EQ(full.status, 1) << full.out;
  EXPECT_NE(full.out.find("bolt_nut: writing /dev/full failed: /dev/full: No space left on device"), std::string::npos)
      << full.out;
  const Outcome tpl =
      run_shell("COOPKIN_VIEWER_TEMPLATE=/no/such/viewer.html " + std::string(BOLT_NUT_EXE) + " --html x.html 2>&1");
  EXPECT_EQ(tpl.status, 2) << tpl.out;
  EXPECT_NE(tpl.out.find("--html: the viewer page /no/such/viewer.html cannot be read: No such file or directory"),
            std::string::npos)
      << tpl.out;
}

TEST(BoltNutReplay, TheRecordingHoldsTheFramesAtTheRateAsked) {
  const std::string dir = ::testing::TempDir() + "/bolt_nut_replay";
  ASSERT_EQ(std::system(("mkdir -p " + dir).c_str()), 0);
  const Outcome r = run("--replay " + dir + "/r.json --replay-rate 20");
  ASSERT_EQ(r.status, 0) << r.out;
  std::ifstream in(dir + "/r.json");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string j = ss.str();
  ASSERT_EQ(j.rfind("{\"format\":\"coopkin-replay\",\"version\":1", 0), 0u) << j.substr(0, 80);
  // 20 frames per simulated second at the 10 ms default period: one frame every 5 ticks (and the last tick).
  const std::regex count_re(R"("frame_count":([0-9]+))");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(j, m, count_re));
  const long frames = std::stol(m[1]);
  EXPECT_GT(frames, 1000) << r.out;  // ~66 s at 20 Hz
  EXPECT_LT(frames, 1400);
  for (const char* stage : {"\"registration\"", "\"1 start positions\"", "\"4 screw-in\"", "\"5 release and home\""})
    EXPECT_NE(j.find(stage), std::string::npos) << stage;
  EXPECT_NE(r.out.find("wrote " + dir + "/r.json (recording, " + std::to_string(frames) + " frames"), std::string::npos)
      << r.out;
}
