// SPDX-License-Identifier: BSD-3-Clause
// coopkin::replay (replay.hpp): the recording's layout and values, the limit flags, the bounds of the recorder
// (capacity, sizes, arms), strings safe inside an HTML page, and every write failure named. The viewer's side of
// the format is tested in a browser (viewer/tests).
#include <gtest/gtest.h>

#include <clocale>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <coopkin/coopkin.hpp>
#include <coopkin/replay.hpp>

#include "replay_frames.hpp"

namespace {

using namespace coopkin;
using replay::Recorder;

/// The numbers of each frame of a recording (null as NaN), read back from its text.
std::vector<std::vector<double>> frames_of(const std::string& j) { return test::recording_frames(j); }

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Replay, LayoutOfAFrameFollowsTheArms) {
  const auto pair = models::powercube_cell<double>();
  Recorder rec(pair, 4);
  ASSERT_TRUE(rec.valid());
  EXPECT_EQ(rec.stride(), 2u + 3 * 6 + 3 * 6 + 7 + 2);
  Eigen::Matrix<double, 6, 1> qm, qs, dm, ds;
  qm << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6;
  qs = -qm;
  dm.setConstant(0.01);
  ds.setConstant(-0.02);
  replay::Extras x;
  x.stage = 3;
  x.has_grasp = true;
  x.grasp.translation() = Eigen::Vector3d(0.01, 0.02, 0.3);
  x.grasp.linear() = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  x.misalignment = 1.5e-4;
  ASSERT_TRUE(rec.record(0.25, qm, dm, qs, ds, x));
  ASSERT_TRUE(rec.record(0.5, qm, dm, qs, ds));  // no extras: no stage, grasp or misalignment
  const std::string j = rec.json();
  EXPECT_EQ(j.rfind("{\"format\":\"coopkin-replay\",\"version\":1,\"mode\":\"replay\"", 0), 0u);
  EXPECT_NE(j.find("\"stride\":47,\"frame_count\":2,\"dropped\":0"), std::string::npos);
  const auto f = frames_of(j);
  ASSERT_EQ(f.size(), 2u);
  ASSERT_EQ(f[0].size(), 47u);
  EXPECT_EQ(f[0][0], 0.25);
  EXPECT_EQ(f[0][1], 3);
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(f[0][2 + i], qm(i), 1e-7);   // master q
    EXPECT_NEAR(f[0][8 + i], 0.01, 1e-6);    // master qdot
    EXPECT_EQ(f[0][14 + i], 0);              // master flags
    EXPECT_NEAR(f[0][20 + i], qs(i), 1e-7);  // slave q
    EXPECT_NEAR(f[0][26 + i], -0.02, 1e-6);  // slave qdot
  }
  EXPECT_NEAR(f[0][38], 0.01, 1e-9);
  EXPECT_NEAR(f[0][40], 0.3, 1e-9);
  EXPECT_NEAR(f[0][43], std::sin(0.25), 1e-7);  // quaternion z of 0.5 rad about z
  EXPECT_NEAR(f[0][44], std::cos(0.25), 1e-7);  // w
  EXPECT_NEAR(f[0][45], 1.5e-4, 1e-8);
  EXPECT_TRUE(std::isnan(f[0][46]));  // true misalignment not given: null
  EXPECT_EQ(f[1][1], -1);
  for (int i = 38; i < 47; ++i) EXPECT_TRUE(std::isnan(f[1][std::size_t(i)])) << i;
  // The geometry: the slave base and a joint of the pair, as the chain holds them.
  char base[64];
  std::snprintf(base, sizeof base, "%.12g", pair.slave_base().translation().x());
  EXPECT_NE(j.find(base), std::string::npos);
}

TEST(Replay, LimitFlagsComeFromTheArmsLimits) {
  const auto arm = models::powercube6<double>();
  Recorder rec({replay::arm_of("arm", arm)}, 3);
  Eigen::Matrix<double, 6, 1> q = Eigen::Matrix<double, 6, 1>::Zero(), qd = q;
  q(1) = arm.joint(1).limits().upper + 0.01;     // beyond a position limit
  qd(2) = 1.5 * arm.joint(2).limits().velocity;  // beyond a speed limit
  ASSERT_TRUE(rec.record(0.0, q, qd));
  ASSERT_TRUE(rec.record(0.1, q, Eigen::VectorXd()));  // speeds unknown: no speed flag
  const auto f = frames_of(rec.json());
  ASSERT_EQ(f[0].size(), 2u + 18 + 9);
  EXPECT_EQ(f[0][14 + 1], replay::position_limit);
  EXPECT_EQ(f[0][14 + 2], replay::speed_limit);
  EXPECT_EQ(f[0][14 + 0], 0);
  EXPECT_EQ(f[1][14 + 2], 0);
  EXPECT_TRUE(std::isnan(f[1][8 + 2]));
}

TEST(Replay, FramesThatCannotBeShownAreRefusedNotWritten) {
  Recorder rec({replay::arm_of("arm", models::powercube6<double>())}, 10);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
  const Eigen::VectorXd none;
  ASSERT_TRUE(rec.record(1.0, q, none));
  q(4) = std::nan("");
  EXPECT_FALSE(rec.record(1.1, q, none));  // a joint position that is not a number
  q(4) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(rec.record(1.1, q, none));
  q(4) = 0;
  EXPECT_FALSE(rec.record(std::nan(""), q, none));  // no time
  EXPECT_FALSE(rec.record(0.5, q, none));           // earlier than the last frame
  EXPECT_TRUE(rec.record(1.0, q, none));            // the same time again is a frame
  Eigen::VectorXd qd = Eigen::VectorXd::Constant(6, std::nan(""));
  EXPECT_TRUE(rec.record(1.2, q, qd));  // unknown speeds are written null
  EXPECT_EQ(rec.size(), 3u);
  EXPECT_EQ(rec.dropped(), 4u);
  EXPECT_TRUE(std::isnan(frames_of(rec.json())[2][8]));
}

TEST(Replay, NumbersAreTheCLocalesWhateverLocaleTheProgramSet) {
  Recorder rec({replay::arm_of("arm", models::powercube6<double>())}, 1);
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(6, 1.5707963);
  ASSERT_TRUE(rec.record(0.5, q, Eigen::VectorXd()));
  const std::string c = rec.json();
  const char* comma_locales[] = {"de_DE.UTF-8", "de_DE.utf8", "fr_FR.UTF-8", "C.UTF-8"};
  std::string used;
  for (const char* l : comma_locales)
    if (std::setlocale(LC_NUMERIC, l)) {
      used = l;
      break;
    }
  const std::string other = rec.json();
  std::setlocale(LC_NUMERIC, "C");
  EXPECT_EQ(other, c) << "in locale " << used;
  EXPECT_NE(c.find("[0.5,-1,1.570796"), std::string::npos) << c.substr(c.find("\"frames\""), 80);
}

TEST(Replay, BoundsAreRefusedWithAStatusNeverOverrun) {
  const auto pair = models::powercube_cell<double>();
  Recorder rec(pair, 2);
  const Eigen::VectorXd q6 = Eigen::VectorXd::Zero(6), q7 = Eigen::VectorXd::Zero(7), none;
  EXPECT_FALSE(rec.record(0.0, q6, none));            // one arm's record on a two-arm recorder
  EXPECT_FALSE(rec.record(0.0, q7, none, q6, none));  // wrong sizes
  EXPECT_FALSE(rec.record(0.0, q6, q7, q6, none));
  EXPECT_TRUE(rec.record(0.0, q6, none, q6, none));
  EXPECT_TRUE(rec.record(0.1, q6, none, q6, none));
  EXPECT_FALSE(rec.record(0.2, q6, none, q6, none));  // full
  EXPECT_EQ(rec.size(), 2u);
  EXPECT_EQ(rec.dropped(), 4u);
  EXPECT_NE(rec.json().find("\"frame_count\":2,\"dropped\":4"), std::string::npos);
  // Capacity 0: valid, records nothing.
  Recorder empty(pair, 0);
  EXPECT_TRUE(empty.valid());
  EXPECT_FALSE(empty.record(0.0, q6, none, q6, none));
  // A capacity whose numbers do not fit: invalid, nothing allocated or thrown.
  Recorder huge(pair, std::numeric_limits<std::size_t>::max());
  EXPECT_FALSE(huge.valid());
  EXPECT_FALSE(huge.record(0.0, q6, none, q6, none));
  // No arm, three arms, an arm without joints, an arm of 65 joints: invalid. 1, 33 and 64 joints: valid.
  const replay::Arm a6 = replay::arm_of("a", models::powercube6<double>());
  EXPECT_FALSE(Recorder({}, 1).valid());
  EXPECT_FALSE(Recorder({a6, a6, a6}, 1).valid());
  EXPECT_FALSE(Recorder({replay::Arm{}}, 1).valid());
  for (int n : {1, 33, 64, 65}) {
    replay::Arm a;
    a.joints.assign(std::size_t(n), a6.joints[0]);
    Recorder r({a}, 1);
    EXPECT_EQ(r.valid(), n <= 64) << n;
    const Eigen::VectorXd q = Eigen::VectorXd::Zero(n);
    EXPECT_EQ(r.record(0.0, q, Eigen::VectorXd()), n <= 64) << n;
  }
}

TEST(Replay, FloatChainsAndNamedChains) {
  const auto pair = models::powercube_cell<float>();
  Recorder rec(pair, 1);
  const Eigen::Matrix<float, 6, 1> q = Eigen::Matrix<float, 6, 1>::Constant(0.25f), qd = q;
  ASSERT_TRUE(rec.record(0.0, q, qd, q, qd));
  EXPECT_NEAR(frames_of(rec.json())[0][2], 0.25, 1e-7);
  std::vector<Joint<double>> jd;
  const Chain<double, 6> md = pair.master().cast<double>();
  for (const auto& j : md.joints()) jd.push_back(j);
  const ChainXd named(ChainXd::Joints(jd.begin(), jd.end()), Pose<double>::Identity(),
                      {"shoulder_pan", "b", "c", "d", "e", "wrist"});
  ASSERT_TRUE(named.valid());
  const replay::Arm a = replay::arm_of("ur", named);
  EXPECT_EQ(a.joint_names.front(), "shoulder_pan");
  EXPECT_NE(Recorder({a}, 0).json().find("\"name\":\"wrist\""), std::string::npos);
}

TEST(Replay, TextIsSafeInsideAnHtmlScriptElement) {
  Recorder rec({replay::arm_of("a\"b", models::powercube6<double>())}, 0);
  rec.set_title("</script><script>alert(1)</script> & \"quoted\" \\ \n");
  rec.set_stages({"<!--"});
  const std::string j = rec.json();
  EXPECT_EQ(j.find('<'), std::string::npos);
  EXPECT_EQ(j.find('>'), std::string::npos);
  EXPECT_NE(j.find("\\u003c/script\\u003e"), std::string::npos);
  EXPECT_NE(j.find("\\\"quoted\\\" \\\\ \\u000a"), std::string::npos);
  EXPECT_NE(j.find("\"name\":\"a\\\"b\""), std::string::npos);
}

TEST(Replay, WritesTheFilesAndNamesEveryFailure) {
  const std::string dir = ::testing::TempDir();
  Recorder rec(models::powercube_cell<double>(), 1);
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
  ASSERT_TRUE(rec.record(0.0, q, q, q, q));
  const replay::WriteResult ok = rec.write_json(dir + "/replay_ok.json");
  ASSERT_TRUE(ok.ok) << ok.error;
  EXPECT_EQ(slurp(dir + "/replay_ok.json"), rec.json());
  EXPECT_EQ(ok.bytes, rec.json().size());
  const replay::WriteResult missing_dir = rec.write_json(dir + "/no_such_dir/x.json");
  EXPECT_FALSE(missing_dir.ok);
  EXPECT_EQ(missing_dir.error, dir + "/no_such_dir/x.json: No such file or directory");
  const replay::WriteResult full = rec.write_json("/dev/full");
  EXPECT_FALSE(full.ok);
  EXPECT_EQ(full.error, "/dev/full: No space left on device");
  // The page: the template's marker replaced by the recording, once.
  {
    std::ofstream t(dir + "/replay_tpl.html");
    t << "<html><script id=\"coopkin-recording\">" << replay::template_marker << "</script></html>";
  }
  const replay::WriteResult page = rec.write_html(dir + "/replay_page.html", dir + "/replay_tpl.html");
  ASSERT_TRUE(page.ok) << page.error;
  EXPECT_EQ(slurp(dir + "/replay_page.html"),
            "<html><script id=\"coopkin-recording\">" + rec.json() + "</script></html>");
  const replay::WriteResult no_tpl = rec.write_html(dir + "/x.html", dir + "/no_such_template.html");
  EXPECT_FALSE(no_tpl.ok);
  EXPECT_EQ(no_tpl.error, dir + "/no_such_template.html: No such file or directory");
  for (const std::string& body :
       {std::string("<html></html>"), std::string(replay::template_marker) + replay::template_marker}) {
    std::ofstream(dir + "/replay_bad_tpl.html") << body;
    const replay::WriteResult bad = rec.write_html(dir + "/x.html", dir + "/replay_bad_tpl.html");
    EXPECT_FALSE(bad.ok);
    EXPECT_NE(bad.error.find("not a coopkin viewer template (it must hold /*COOPKIN_RECORDING*/ once)"),
              std::string::npos)
        << bad.error;
  }
}

}  // namespace
