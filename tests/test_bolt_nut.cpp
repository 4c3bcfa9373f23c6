// SPDX-License-Identifier: BSD-3-Clause
// End-to-end runs of examples/bolt_nut: three seeds complete within the clearance (adjusted misalignment <= the
// target, closed-chain residual <= 1e-6 during cooperation, turns = feed / pitch); without adjustment the feed
// jams and the program exits non-zero; the SVG plots parse as XML and hold the expected series; the CSV has
// every tick.
#include <gtest/gtest.h>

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

Outcome run(const std::string& args) {
  const std::string cmd = std::string(BOLT_NUT_EXE) + " " + args + " 2>&1";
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
  for (const char* name : {"fig6_master.svg", "fig7_slave.svg", "rmrc.svg"}) {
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
    if (std::string(name) == "rmrc.svg") {
      EXPECT_EQ(ids, std::vector<std::string>({"misalignment"}));
      EXPECT_EQ(hlines, 2);  // clearance and target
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

}  // namespace
