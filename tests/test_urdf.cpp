// SPDX-License-Identifier: BSD-3-Clause
// URDF loading: the PowerCube URDF and a 7-DOF URDF against their C++ models (FK and Jacobian to 1e-12), fixed
// joint folding, fixed-size conversion, and a malformed-input corpus where each case gets its exact error.
// Regressions of issue 11 section 3: concurrent loads, deep nesting, velocity="0", directory/binary messages, long
// chains vs. loops.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#include "support.hpp"

#include "coopkin/urdf.hpp"

#ifndef COOPKIN_TEST_DATA_DIR
#error "COOPKIN_TEST_DATA_DIR must name tests/data"
#endif
#ifndef COOPKIN_MODELS_DIR
#error "COOPKIN_MODELS_DIR must name models/"
#endif

namespace coopkin {
namespace test {
namespace {

const std::string data = COOPKIN_TEST_DATA_DIR;
const std::string models_dir = COOPKIN_MODELS_DIR;

template <int N>
void same_kinematics(const ChainXd& loaded, const Chain<double, N>& reference, unsigned seed) {
  ASSERT_EQ(loaded.size(), reference.size());
  ASSERT_TRUE(loaded.valid());
  std::mt19937 rng(seed);
  for (int k = 0; k < 500; ++k) {
    const auto q = random_q(reference, rng);
    const Eigen::VectorXd qx = q;
    EXPECT_LT(rel_err(forward_kinematics(loaded, qx).matrix(), forward_kinematics(reference, q).matrix()), 1e-12);
    EXPECT_LT(rel_err(jacobian(loaded, qx), jacobian(reference, q)), 1e-12);
  }
  for (int i = 0; i < reference.size(); ++i) {
    EXPECT_DOUBLE_EQ(loaded.joint(i).limits().lower, reference.joint(i).limits().lower);
    EXPECT_DOUBLE_EQ(loaded.joint(i).limits().upper, reference.joint(i).limits().upper);
    EXPECT_DOUBLE_EQ(loaded.joint(i).limits().velocity, reference.joint(i).limits().velocity);
  }
}

TEST(Urdf, PowerCubeMatchesTheCppModel) {
  const ChainXd c = load_urdf(models_dir + "/powercube6.urdf", "base_link", "tool");
  same_kinematics(c, models::powercube6<double>(), 21u);
  const Chain<double, 6> fixed = to_fixed<6>(c);
  EXPECT_TRUE(fixed.valid());
  EXPECT_TRUE(std::isinf(fixed.joint(0).limits().acceleration));  // URDF has no acceleration limits
}

TEST(Urdf, SevenDofArmWithFixedJoints) {
  const ChainXd c = load_urdf(data + "/arm7.urdf", "world", "tcp");
  same_kinematics(c, arm_7r<double>(), 22u);
  // A branch: world -> camera passes a1..a3 only; the camera offset becomes the tool.
  const ChainXd cam = load_urdf(data + "/arm7.urdf", "world", "camera");
  EXPECT_EQ(cam.size(), 3);
  EXPECT_LT((cam.tool_translation() - Eigen::Vector3d(0.1, 0, 0)).norm(), 1e-15);
  // Generic IK on the redundant URDF arm.
  const Chain<double, 7> arm = to_fixed<7>(c);
  std::mt19937 rng(23);
  int ok = 0;
  for (int k = 0; k < 100; ++k) {
    const auto q = random_q(arm, rng, 0.3);
    const auto r = inverse_kinematics(arm, forward_kinematics(arm, q),
                                      Eigen::Matrix<double, 7, 1>(q + random_vec<double, 7>(7, rng, 0.3)));
    ok += r.ok() ? 1 : 0;
  }
  EXPECT_GE(ok, 98);
}

TEST(Urdf, FixedSizeConversionReportsMismatch) {
  const ChainXd c = load_urdf(models_dir + "/powercube6.urdf", "base_link", "tool");
  Chain<double, 7> out;
  EXPECT_FALSE(to_fixed<7>(c, out));
  try {
    (void)to_fixed<7>(c);
    FAIL() << "expected UrdfError";
  } catch (const UrdfError& e) {
    EXPECT_STREQ(e.what(), "chain has 6 moving joints, expected 7");
  }
}

struct BadCase {
  const char* file;
  const char* base;
  const char* tip;
  const char* message;  // exact substring of what()
};

TEST(Urdf, MalformedCorpusGetsExactErrors) {
  const BadCase cases[] = {
      {"truncated.urdf", "a", "b", "not a valid URDF: Error reading Element value."},
      {"not_xml.urdf", "a", "b", "not a valid URDF: Error document empty."},
      {"missing_parent.urdf", "a", "b", "parent link [nowhere] of joint [j1] not found"},
      {"cycle.urdf", "a", "b", "No root link found. The robot xml is not a valid tree."},
      {"unknown_type.urdf", "a", "b", "Joint [j1] has no known type [spherical]"},
      {"floating.urdf", "a", "b", "joint 'free' is floating: only revolute, continuous, prismatic and fixed"},
      {"mimic.urdf", "a", "c", "joint 'j2' mimics joint 'j1': mimic joints are not supported"},
      {"zero_axis.urdf", "a", "b", "joint 'j1': <axis> is zero"},
      {"nan_origin.urdf", "a", "b", "Unable to parse component [nan] to a double"},
      {"huge_number.urdf", "a", "b", "Unable to parse component [1e999] to a double"},
      {"limits_reversed.urdf", "a", "b", "joint 'j1': <limit> lower 1 > upper -1"},
      {"no_path.urdf", "a", "b", "base link 'a' is not an ancestor of tip link 'b', and the path from it to their "
                                 "common ancestor has the moving joint 'j1' (a base beside the arm must hang on fixed "
                                 "joints)"},
      {"no_path.urdf", "root", "zzz", "tip link 'zzz' not found in robot 't'"},
      {"no_path.urdf", "yyy", "a", "base link 'yyy' not found in robot 't'"},
      {"does_not_exist.urdf", "a", "b", "does_not_exist.urdf': cannot open file"},
      {"cycle_detached.urdf", "r", "c", "kinematic loop: link 'c' is its own ancestor (walking up from tip link 'c')"},
      {"directory.urdf", "a", "b", "directory.urdf': is a directory, not a URDF file"},
      {"binary.urdf", "a", "b", "binary.urdf': is a binary file, not URDF XML (NUL byte at offset 8, line 1)"},
      {"utf16.urdf", "a", "b", "is UTF-16 text (byte-order mark 0xFF 0xFE)"},
      {"latin1.urdf", "a", "b", "line 2: byte 0xE9 at offset 34 is not UTF-8"},
      {"empty.urdf", "a", "b", "empty.urdf': is empty"},
      {"bad_declaration.urdf", "a", "b", "line 1: XML declaration not in the plain form"},
  };
  for (const auto& c : cases) {
    const std::string path = data + "/urdf_bad/" + c.file;
    try {
      (void)load_urdf(path, c.base, c.tip);
      ADD_FAILURE() << c.file << ": loaded, expected an error";
    } catch (const UrdfError& e) {
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << c.file << ": " << e.what();
      EXPECT_NE(std::string(e.what()).find(c.file), std::string::npos) << "the message names the file: " << e.what();
    }
  }
}

TEST(Urdf, ContinuousJointsHaveNoPositionLimits) {
  const std::string xml = R"(<robot name="c"><link name="a"/><link name="b"/>
    <joint name="spin" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 2"/>
    <limit effort="1" velocity="3"/></joint></robot>)";
  const ChainXd c = load_urdf_string(xml, "a", "b");
  ASSERT_EQ(c.size(), 1);
  EXPECT_TRUE(std::isinf(c.joint(0).limits().lower));
  EXPECT_TRUE(std::isinf(c.joint(0).limits().upper));
  EXPECT_DOUBLE_EQ(c.joint(0).limits().velocity, 3.0);
  EXPECT_DOUBLE_EQ(c.joint(0).axis().norm(), 1.0);  // normalised
}

// ---- issue 11 section 3 regressions ------------------------------------------------------------------------------

/// Everything a load returns, exactly (hex floats), or the exact error text.
std::string load_outcome(const std::string& path, const std::string& base, const std::string& tip) {
  try {
    const ChainXd c = load_urdf(path, base, tip);
    std::ostringstream os;
    os << std::hexfloat << c.size() << ":";
    for (int i = 0; i < c.size(); ++i) {
      const auto& j = c.joint(i);
      os << " [" << static_cast<int>(j.type()) << " " << j.origin_rotation().reshaped().transpose() << " "
         << j.origin_translation().transpose() << " " << j.axis().transpose() << " " << j.limits().lower << " "
         << j.limits().upper << " " << j.limits().velocity << " " << j.limits().acceleration << "]";
    }
    os << " tool " << c.tool().matrix().reshaped().transpose();
    return os.str();
  } catch (const UrdfError& e) {
    return std::string("UrdfError: ") + e.what();
  }
}

/// A thread-safe console_bridge handler that counts what reaches it.
class CountingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel, const char*, int) override {
    std::lock_guard<std::mutex> lock(m_);
    ++count_;
    if (text.find("foreign") == std::string::npos) ++strangers_;
  }
  int count() {
    std::lock_guard<std::mutex> lock(m_);
    return count_;
  }
  int strangers() {
    std::lock_guard<std::mutex> lock(m_);
    return strangers_;
  }

 private:
  std::mutex m_;
  int count_{0};
  int strangers_{0};
};

// Defect: the log capture swapped console_bridge's process-wide handler per call, so two threads loading at once
// restored each other's destroyed capture (heap-use-after-free under ASan, segfault in Release). 6 threads load
// good and bad files 40 times each while a seventh logs through console_bridge; every result must equal the
// single-thread one, the other thread's messages must reach its own handler (none lost, none of urdfdom's), and the
// user's handler is back in place afterwards.
TEST(Urdf, ConcurrentLoadsFromSeveralThreadsGiveTheSingleThreadResults) {
  struct Job {
    std::string path, base, tip;
  };
  std::vector<Job> jobs = {{models_dir + "/powercube6.urdf", "base_link", "tool"},
                           {data + "/arm7.urdf", "world", "tcp"},
                           {data + "/arm7.urdf", "world", "camera"}};
  for (const char* bad : {"truncated.urdf", "not_xml.urdf", "missing_parent.urdf", "cycle.urdf", "unknown_type.urdf",
                          "floating.urdf", "nan_origin.urdf", "huge_number.urdf", "limits_reversed.urdf",
                          "no_path.urdf", "binary.urdf"})
    jobs.push_back({data + "/urdf_bad/" + bad, "a", "b"});
  std::vector<std::string> expected;
  for (const auto& j : jobs) expected.push_back(load_outcome(j.path, j.base, j.tip));
  EXPECT_NE(expected[0].find("6:"), std::string::npos) << expected[0];
  EXPECT_NE(expected[3].find("Error reading Element value"), std::string::npos) << expected[3];  // urdfdom's log

  CountingHandler mine;
  console_bridge::OutputHandler* const before = console_bridge::getOutputHandler();
  console_bridge::useOutputHandler(&mine);
  constexpr int kThreads = 6, kRounds = 40, kForeign = 2000;
  std::atomic<int> mismatches{0};
  std::mutex first_mutex;
  std::string first;
  std::vector<std::thread> pool;
  for (int t = 0; t < kThreads; ++t) {
    pool.emplace_back([&, t] {
      for (int r = 0; r < kRounds; ++r) {
        for (std::size_t k = 0; k < jobs.size(); ++k) {
          const std::size_t i = (k + static_cast<std::size_t>(t) * 3) % jobs.size();
          const std::string got = load_outcome(jobs[i].path, jobs[i].base, jobs[i].tip);
          if (got != expected[i]) {
            ++mismatches;
            std::lock_guard<std::mutex> lock(first_mutex);
            if (first.empty()) first = jobs[i].path + ":\n got " + got + "\n expected " + expected[i];
          }
        }
      }
    });
  }
  std::thread logger([] {
    for (int k = 0; k < kForeign; ++k) CONSOLE_BRIDGE_logWarn("foreign message %d", k);
  });
  for (auto& th : pool) th.join();
  logger.join();
  EXPECT_EQ(console_bridge::getOutputHandler(), &mine);
  console_bridge::useOutputHandler(before);
  EXPECT_EQ(mismatches.load(), 0) << first;
  EXPECT_EQ(mine.count(), kForeign);
  EXPECT_EQ(mine.strangers(), 0);
}

/// A robot with two links, the joint a -> b, and `inner` inside <robot> (urdfdom ignores unknown elements).
std::string robot_with(const std::string& inner) {
  return "<robot name=\"t\">\n<link name=\"a\"/><link name=\"b\"/>\n<joint name=\"j\" type=\"continuous\"><parent "
         "link=\"a\"/><child link=\"b\"/></joint>\n" +
         inner + "</robot>\n";
}

std::string nested(int levels) {  // one start tag per line
  std::string s;
  for (int k = 0; k < levels; ++k) s += "<x>\n";
  for (int k = 0; k < levels; ++k) s += "</x>";
  return s + "\n";
}

std::string error_of(const std::string& xml) {
  try {
    (void)load_urdf_string(xml, "a", "b");
  } catch (const UrdfError& e) {
    return e.what();
  }
  return "loaded";
}

// Defect: ~40,000 nested elements overflowed the stack in TinyXML (segfault instead of UrdfError). The element on
// line 4 + k is at level k + 2 (<robot> is level 1), so the first one over the limit of 256 is on line 259.
TEST(Urdf, DeeplyNestedXmlIsRefusedBeforeItOverflowsTheStack) {
  ASSERT_EQ(urdf_max_nesting_depth, 256);
  const std::string limit = "elements nested deeper than 256 levels (urdf_max_nesting_depth)";
  EXPECT_EQ(error_of(robot_with(nested(40000))), "URDF string: line 259: " + limit);
  EXPECT_EQ(error_of(robot_with(nested(256))), "URDF string: line 259: " + limit);
  // At the limit: 255 levels inside <robot> (256 in all) load ...
  const ChainXd c = load_urdf_string(robot_with(nested(255)), "a", "b");
  EXPECT_EQ(c.size(), 1);
  // ... and fail for another, named reason when something else is wrong (an unclosed element).
  EXPECT_NE(error_of(robot_with(nested(255) + "<x>")).find("not a valid URDF"), std::string::npos);
}

// The pre-scan must not count a document shallower than TinyXML then parses it: each case hides 40,000 levels from
// an XML reader that follows the spec rather than TinyXML (a DOCTYPE internal subset, a processing instruction,
// an attribute TinyXML does not honour quotes for, a stray UTF-8 lead byte TinyXML copies with what follows).
// Without the pre-scan each crashes; with it each is refused with a named reason.
TEST(Urdf, NestingHiddenFromASpecReaderIsStillCounted) {
  const std::string deep = nested(40000);
  const std::string doctype = "<!DOCTYPE robot [ <!-- > -->\n" + robot_with(deep) + "-- ]>\n";
  EXPECT_NE(error_of(doctype).find("elements nested deeper than 256 levels"), std::string::npos);
  const std::string pi = "<?target > \n" + robot_with(deep) + " ?>\n";
  EXPECT_NE(error_of(pi).find("elements nested deeper than 256 levels"), std::string::npos);
  const std::string decl = "<?xml version=\"1.0\" note=\" > \" ?>" + robot_with(deep);
  EXPECT_NE(error_of(decl).find("XML declaration not in the plain form"), std::string::npos);
  const std::string lead = robot_with("<x y=\"\xF0\"/><!-- \" >\n" + deep + "-->");
  EXPECT_NE(error_of(lead).find("byte 0xF0 at offset"), std::string::npos);
}

// The pre-scan reads comments, CDATA, processing instructions, quoted '>' and "/>", and empty tags: none of these
// count as nesting (a counter that missed any of them would refuse this file).
TEST(Urdf, PreScanReadsCommentsCdataQuotesAndEmptyTags) {
  std::string inner = "<!-- " + std::string(5000, '<') + " <x><x><x> -->\n<![CDATA[ " + nested(1000) + " ]]>\n";
  inner += "<?pi skip?>\n<gazebo reference=\"a>b\" other='/>'><plugin name=\"p\" filename=\"x\"/></gazebo>\n";
  for (int k = 0; k < 5000; ++k) inner += "<x/><y a='>' b=\"/>\"></y>";
  std::string xml = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!DOCTYPE robot>\n" + robot_with(inner + "\n");
  EXPECT_EQ(load_urdf_string(xml, "a", "b").size(), 1);
}

// Defect: velocity="0" in <limit> loaded as unlimited. URDF's velocity is the speed bound: 0 is honoured (the joint
// may not move), so every solve that moves joint j3 flags its speed limit, and a solve that keeps it still is ok.
TEST(Urdf, ZeroVelocityLimitIsHonouredNotUnlimited) {
  std::ifstream in(models_dir + "/powercube6.urdf");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string xml = ss.str();
  const std::string j3 = "effort=\"73\" velocity=\"2.6\"";
  const std::size_t at = xml.find(j3);
  ASSERT_NE(at, std::string::npos);
  xml.replace(at, j3.size(), "effort=\"73\" velocity=\"0\"");  // the first PR070 joint: j3
  const ChainXd still = load_urdf_string(xml, "base_link", "tool");
  const ChainXd free = load_urdf(models_dir + "/powercube6.urdf", "base_link", "tool");
  ASSERT_TRUE(still.valid());
  EXPECT_EQ(still.joint(2).limits().velocity, 0.0);
  EXPECT_EQ(free.joint(2).limits().velocity, 2.6);

  const auto master = models::powercube6<double>();
  Pose<double> base = Pose<double>::Identity();
  base.translation() = Eigen::Vector3d(0.9, 0, 0);
  const CooperativePair<double, 6, Eigen::Dynamic> p_still(master, still, base), p_free(master, free, base);
  std::mt19937 rng(31);
  int moved = 0;
  for (int k = 0; k < 300; ++k) {
    const auto qm = random_q(master, rng, 0.3);
    const Eigen::VectorXd qs = random_q(master, rng, 0.3);
    const Eigen::Matrix<double, 6, 1> qdm = random_vec<double, 6>(6, rng, 0.05);
    const Graspd g{};
    const auto rf = slave_velocity(p_free, qm, qdm, qs, g);
    const auto rs = slave_velocity(p_still, qm, qdm, qs, g);
    if (!rf.ok()) continue;  // a free arm near a singularity or over another limit: no statement
    ASSERT_NE(rf.qdot(2), 0.0);
    ++moved;
    EXPECT_EQ(rs.status, rf.status);  // the same numbers, and over the bound of 0 on j3: both reported
    EXPECT_TRUE(rs.limits.has(2, Limit::velocity)) << "j3 moves at " << rs.qdot(2) << " rad/s with a bound of 0";
    EXPECT_FALSE(rs.ok());
    // Standing still is allowed.
    EXPECT_TRUE(slave_velocity(p_still, qm, Eigen::Matrix<double, 6, 1>::Zero().eval(), qs, g).ok());
  }
  EXPECT_GE(moved, 200);
}

// Defect: the path walk stopped after 100,000 steps and called that a cycle, so a 100,001-joint chain was "a cycle".
// Loops are now found exactly (detached loops: cycle_detached.urdf in the corpus test) and a long chain loads.
TEST(Urdf, LongChainIsNotReportedAsACycle) {
  constexpr int kJoints = 100001;
  std::string xml = "<robot name=\"long\">\n<link name=\"l0\"/>\n";
  xml.reserve(std::size_t(kJoints) * 200);
  char buf[256];
  for (int k = 1; k <= kJoints; ++k) {
    std::snprintf(buf, sizeof buf,
                  "<link name=\"l%d\"/><joint name=\"j%d\" type=\"revolute\"><parent link=\"l%d\"/><child "
                  "link=\"l%d\"/><origin xyz=\"0 0 0.001\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" "
                  "effort=\"1\" velocity=\"1\"/></joint>\n",
                  k, k, k - 1, k);
    xml += buf;
  }
  xml += "</robot>\n";
  ASSERT_LT(xml.size(), urdf_max_document_bytes);
  const auto t0 = std::chrono::steady_clock::now();
  const ChainXd c = load_urdf_string(xml, "l0", "l100001");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "[ measured ] " << kJoints << "-joint chain (" << xml.size() << " bytes) loaded in " << seconds
            << " s\n";
  ASSERT_EQ(c.size(), kJoints);
  EXPECT_TRUE(c.valid());
  EXPECT_NEAR(forward_kinematics(c, Eigen::VectorXd::Zero(kJoints).eval()).translation().z(), 100.001, 1e-9);
}

// Issue 13: xacro input is named as such (not "not a valid URDF"), and a tool offset must be a rigid transform.
TEST(Urdf, XacroInputAndNonRigidToolOffsetsAreNamed) {
  const std::string xacro = R"(<?xml version="1.0"?>
<robot name="arm" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:property name="l" value="0.3"/>
  <link name="a"/><link name="b"/>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>)";
  try {
    load_urdf_string(xacro, "a", "b", "arm.urdf.xacro");
    FAIL() << "expected UrdfError";
  } catch (const UrdfError& e) {
    EXPECT_NE(std::string(e.what()).find("arm.urdf.xacro: this is xacro, not URDF"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("run xacro first"), std::string::npos) << e.what();
  }
  const std::string plain = R"(<robot name="arm"><link name="a"/><link name="b"/>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>)";
  Pose<double> offset = Pose<double>::Identity();
  offset.translation() << 0, 0, 0.1;
  const ChainXd c = load_urdf_string(plain, "a", "b", "arm", offset);
  EXPECT_LT((c.tool().translation() - Eigen::Vector3d(0, 0, 0.1)).norm(), 1e-15);
  for (int bad = 0; bad < 3; ++bad) {
    Pose<double> b = Pose<double>::Identity();
    if (bad == 0) b.linear()(0, 0) = 2;                  // scaled
    if (bad == 1) b.linear()(2, 2) = -1;                 // a reflection
    if (bad == 2) b.translation()(1) = std::nan("");     // not finite
    try {
      load_urdf_string(plain, "a", "b", "arm", b);
      ADD_FAILURE() << "expected UrdfError for offset " << bad;
    } catch (const UrdfError& e) {
      EXPECT_NE(std::string(e.what()).find("the tool offset is not a rigid transform"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace test
}  // namespace coopkin
