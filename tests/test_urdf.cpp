// SPDX-License-Identifier: BSD-3-Clause
// URDF loading: the PowerCube URDF and a 7-DOF URDF against their C++ models (FK and Jacobian to 1e-12), fixed
// joint folding, fixed-size conversion, and a malformed-input corpus where each case gets its exact error.
// Regressions: concurrent loads, deep nesting, velocity="0", directory/binary messages, long
// chains vs. loops.
#include <algorithm>
#include <atomic>
#include <iterator>
#include <limits>
#include <vector>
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
    const auto r = inverse_kinematics(arm, Eigen::Matrix<double, 7, 1>(q + random_vec<double, 7>(7, rng, 0.3)),
                                      forward_kinematics(arm, q));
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
      {"no_path.urdf", "a", "b",
       "base link 'a' is not an ancestor of tip link 'b', and the path from it to their "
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

// ---- Regressions ---------------------------------------------------------------------------------------------------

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
  for (const char* bad :
       {"truncated.urdf", "not_xml.urdf", "missing_parent.urdf", "cycle.urdf", "unknown_type.urdf", "floating.urdf",
        "nan_origin.urdf", "huge_number.urdf", "limits_reversed.urdf", "no_path.urdf", "binary.urdf"})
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
    const Graspd g =
        closing_grasp(p_free, ArmState(qm), ArmState(qs));  // closed: only the status and the limits decide ok()
    const auto rf = slave_velocity(p_free, ArmState(qm, qdm), ArmState(qs), g);
    const auto rs = slave_velocity(p_still, ArmState(qm, qdm), ArmState(qs), g);
    if (!rf.ok()) continue;  // a free arm near a singularity or over another limit: no statement
    ASSERT_NE(rf.qdot(2), 0.0);
    ++moved;
    EXPECT_EQ(rs.status, rf.status);  // the same numbers, and over the bound of 0 on j3: both reported
    EXPECT_TRUE(rs.limits.has(2, Limit::velocity)) << "j3 moves at " << rs.qdot(2) << " rad/s with a bound of 0";
    EXPECT_FALSE(rs.ok());
    // Standing still is allowed.
    EXPECT_TRUE(
        slave_velocity(p_still, ArmState(qm, Eigen::Matrix<double, 6, 1>::Zero().eval()), ArmState(qs), g).ok());
  }
  EXPECT_GE(moved, 200);
}

// Defect: the path walk stopped after 100,000 steps and called that a cycle, so a 100,001-joint chain was "a cycle".
// Loops are now found exactly (detached loops: cycle_detached.urdf in the corpus test) and a long chain loads.
TEST(Urdf, LongChainIsNotReportedAsACycle) {
  constexpr int kJoints = kSanitized ? 20001 : 100001;  // sanitized: the loader's memory on a long chain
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
  const ChainXd c = load_urdf_string(xml, "l0", "l" + std::to_string(kJoints));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "[ measured ] " << kJoints << "-joint chain (" << xml.size() << " bytes) loaded in " << seconds
            << " s\n";
  ASSERT_EQ(c.size(), kJoints);
  EXPECT_TRUE(c.valid());
  EXPECT_NEAR(forward_kinematics(c, Eigen::VectorXd::Zero(kJoints).eval()).translation().z(), 0.001 * kJoints, 1e-9);
}

// Xacro is recognised by its content, with the line and what was found; a bare xacro namespace is not xacro.
TEST(Urdf, XacroInputAndNonRigidToolOffsetsAreNamed) {
  const std::string head =
      "<?xml version=\"1.0\"?>\n<robot name=\"arm\" xmlns:xacro=\"http://www.ros.org/wiki/xacro\">\n";
  const std::string body = R"(  <link name="a"/><link name="b"/>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>)";
  struct Case {
    std::string text;
    const char* message;  // exact substring of what()
  };
  const Case cases[] = {
      {head + "  <xacro:property name=\"l\" value=\"0.3\"/>\n" + body,
       "arm.urdf.xacro: line 3: the xacro element <xacro:property>: this is xacro, not URDF yet: run xacro first"},
      {head + "  <link name=\"c\"><visual><origin xyz=\"0 0 ${l/2}\"/></visual></link>\n" + body,
       "arm.urdf.xacro: line 3: the xacro substitution \"${l/2}\" in the <origin> element"},
      {head +
           "  <link name=\"c\"><visual><geometry><mesh filename=\"$(find arm)/m.stl\"/></geometry></visual></link>\n" +
           body,
       "line 3: the xacro substitution \"$(find arm)\" in the <mesh> element"},
      // Another prefix bound to the xacro namespace, and xacro elements after a comment that quotes one.
      {"<robot name=\"arm\" xmlns:x=\"http://ros.org/wiki/xacro\">\n<!-- <x:macro> ${a} -->\n<x:macro name=\"m\"/>\n" +
           body,
       "line 3: the xacro element <x:macro>"},
  };
  for (const Case& c : cases) {
    try {
      load_urdf_string(c.text, "a", "b", "arm.urdf.xacro");
      ADD_FAILURE() << "expected UrdfError for " << c.text;
    } catch (const UrdfError& e) {
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
    }
  }
  // xacro's own output keeps the namespace: plain URDF, loads (comments quoting xacro are read over).
  const ChainXd plain_ns =
      load_urdf_string(head + "<!-- <xacro:macro name=\"m\"> ${x} $(arg y) -->\n" + body, "a", "b");
  EXPECT_EQ(plain_ns.size(), 1);
  EXPECT_TRUE(plain_ns.valid());
  // "$" in an attribute that starts no substitution is plain text.
  std::string dollar = head + body;
  dollar.replace(dollar.find("<link name=\"a\"/>"), 15,
                 "<link name=\"a\"><visual><geometry><mesh filename=\"m$5.stl\"/></geometry></visual></link>");
  EXPECT_EQ(load_urdf_string(dollar, "a", "b").size(), 1);
  // xacro's escape "$${" is a literal, not a substitution (the review's false positive).
  std::string escaped = head + body;
  escaped.replace(escaped.find("<link name=\"a\"/>"), 15,
                  "<link name=\"a\"><visual><geometry><mesh filename=\"m$${v}.stl\"/></geometry></visual></link>");
  EXPECT_EQ(load_urdf_string(escaped, "a", "b").size(), 1);
  // A namespace declaration inside a comment binds nothing: <y:macro> is then an unknown element, and loads as
  // urdfdom reads it (ignored), while the same declaration outside the comment makes it xacro.
  const std::string commented =
      "<robot name=\"arm\">\n<!-- xmlns:y=\"http://www.ros.org/wiki/xacro\" -->\n"
      "<y:macro name=\"m\"/>\n" +
      body;
  EXPECT_EQ(load_urdf_string(commented, "a", "b").size(), 1);
  std::string declared = commented;
  declared.replace(declared.find("<robot name=\"arm\">"), 18,
                   "<robot name=\"arm\" xmlns:y=\"http://www.ros.org/wiki/xacro\">");
  EXPECT_THROW(load_urdf_string(declared, "a", "b"), UrdfError);
  const std::string plain = R"(<robot name="arm"><link name="a"/><link name="b"/>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>)";
  Pose<double> offset = Pose<double>::Identity();
  offset.translation() << 0, 0, 0.1;
  const ChainXd c = load_urdf_string(plain, "a", "b", "arm", offset);
  EXPECT_LT((c.tool().translation() - Eigen::Vector3d(0, 0, 0.1)).norm(), 1e-15);
  for (int bad = 0; bad < 3; ++bad) {
    Pose<double> b = Pose<double>::Identity();
    if (bad == 0) b.linear()(0, 0) = 2;               // scaled
    if (bad == 1) b.linear()(2, 2) = -1;              // a reflection
    if (bad == 2) b.translation()(1) = std::nan("");  // not finite
    try {
      load_urdf_string(plain, "a", "b", "arm", b);
      ADD_FAILURE() << "expected UrdfError for offset " << bad;
    } catch (const UrdfError& e) {
      EXPECT_NE(std::string(e.what()).find("the tool offset is not a rigid transform"), std::string::npos) << e.what();
    }
  }
}

// Real generated descriptions (tests/data/robots/, each file names its source): they carry xacro's namespace, three
// hold mimic joints in side branches (gripper fingers), and their chains load with the file's joint names.
TEST(Urdf, GeneratedVendorFilesLoadWithJointNames) {
  struct Case {
    const char* file;
    const char* base;
    const char* tip;
    std::vector<std::string> joints;
  };
  const Case cases[] = {
      {"kuka_iiwa14_xacro_generated",
       "world",
       "iiwa_link_ee",
       {"iiwa_joint_1", "iiwa_joint_2", "iiwa_joint_3", "iiwa_joint_4", "iiwa_joint_5", "iiwa_joint_6",
        "iiwa_joint_7"}},
      {"abb_yumi",
       "world",
       "gripper_r_base",
       {"yumi_joint_1_r", "yumi_joint_2_r", "yumi_joint_7_r", "yumi_joint_3_r", "yumi_joint_4_r", "yumi_joint_5_r",
        "yumi_joint_6_r"}},
      {"ur5_robotiq_2f85",
       "world",
       "ee_link",
       {"shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"}},
      {"pr2",
       "base_footprint",
       "r_gripper_tool_frame",
       {"torso_lift_joint", "r_shoulder_pan_joint", "r_shoulder_lift_joint", "r_upper_arm_roll_joint",
        "r_elbow_flex_joint", "r_forearm_roll_joint", "r_wrist_flex_joint", "r_wrist_roll_joint"}},
  };
  for (const Case& c : cases) {
    const std::string path = data + "/robots/" + c.file + ".urdf";
    std::ifstream in(path);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("xmlns:xacro"), std::string::npos) << c.file << ": the corpus case needs the namespace";
    const ChainXd chain = load_urdf(path, c.base, c.tip);
    ASSERT_TRUE(chain.valid()) << c.file;
    ASSERT_EQ(chain.joint_names(), c.joints) << c.file;
    for (int i = 0; i < chain.size(); ++i) EXPECT_EQ(chain.joint_index(c.joints[static_cast<std::size_t>(i)]), i);
    EXPECT_EQ(chain.joint_index("no_such_joint"), -1);
    EXPECT_EQ(chain.joint_index(""), -1);
    EXPECT_EQ(chain.cast<float>().joint_names(), c.joints) << c.file;  // names survive a cast
  }
  // PR2: the torso is prismatic, the forearm and wrist rolls continuous.
  const ChainXd pr2 = load_urdf(data + "/robots/pr2.urdf", "base_footprint", "r_gripper_tool_frame");
  EXPECT_EQ(pr2.joint(0).type(), JointType::prismatic);
  EXPECT_EQ(pr2.joint(5).limits().lower, -std::numeric_limits<double>::infinity());
  EXPECT_EQ(pr2.joint(7).limits().upper, std::numeric_limits<double>::infinity());
}

TEST(Urdf, MimicJointsOnThePathAreRefusedAndInSideBranchesIgnored) {
  struct Case {
    const char* file;
    const char* base;
    const char* tip;
    const char* message;  // nullptr: loads
  };
  const Case cases[] = {
      {"mimic_on_path", "base", "tool",
       "joint 'j2' mimics joint 'j1': mimic joints are not supported on the chain from 'base' to 'tool'"},
      {"mimic_on_path", "l2", "tool", nullptr},  // the finger mimic hangs off l3: a side branch
      {"mimic_on_path", "base", "finger_b", "mimics joint"},
      {"abb_yumi", "world", "gripper_r_finger_l",
       "joint 'gripper_r_joint_m' mimics joint 'gripper_r_joint': mimic joints are not supported"},
      {"abb_yumi", "world", "gripper_r_finger_r", nullptr},  // the finger that is driven, not mimicked
      {"ur5_robotiq_2f85", "world", "left_inner_finger_pad",
       "joint 'left_inner_finger_joint' mimics joint 'finger_joint'"},
      {"pr2", "torso_lift_link", "r_gripper_r_finger_tip_link", "mimics joint 'r_gripper_l_finger_joint'"},
  };
  for (const Case& c : cases) {
    const std::string path = data + "/robots/" + c.file + ".urdf";
    if (c.message == nullptr) {
      EXPECT_NO_THROW((void)load_urdf(path, c.base, c.tip)) << c.file << " " << c.tip;
      continue;
    }
    try {
      (void)load_urdf(path, c.base, c.tip);
      ADD_FAILURE() << c.file << " " << c.tip << ": loaded, expected a mimic refusal";
    } catch (const UrdfError& e) {
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
    }
  }
  // Planar on the path: refused, naming the joint.
  const std::string planar = R"(<robot name="p"><link name="a"/><link name="b"/><link name="c"/>
  <joint name="slide" type="planar"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint>
  <joint name="j" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>)";
  try {
    (void)load_urdf_string(planar, "a", "c");
    ADD_FAILURE() << "planar loaded";
  } catch (const UrdfError& e) {
    EXPECT_NE(std::string(e.what()).find("joint 'slide' is planar"), std::string::npos) << e.what();
  }
  EXPECT_EQ(load_urdf_string(planar, "b", "c").size(), 1);  // beside the path: not read
}

// A cell as one description: chains between any two links, fixed transforms between any two links, the pair.
TEST(Urdf, CellModelGivesChainsTransformsAndThePair) {
  const UrdfModel yumi = load_urdf_model(data + "/robots/abb_yumi.urdf");
  EXPECT_EQ(yumi.name(), "yumi");
  EXPECT_EQ(yumi.root_link(), "world");
  EXPECT_TRUE(yumi.has_link("yumi_body"));
  EXPECT_FALSE(yumi.has_link("nope"));
  const auto links = yumi.link_names();
  EXPECT_TRUE(std::is_sorted(links.begin(), links.end()));
  EXPECT_NE(std::find(links.begin(), links.end(), "gripper_l_base"), links.end());
  // world -> yumi_body: a fixed z shift of 0.1 m (the file's world_joint), and its inverse.
  const Pose<double> w_T_b = yumi.fixed_transform("world", "yumi_body");
  EXPECT_LT((w_T_b.translation() - Eigen::Vector3d(0, 0, 0.1)).norm(), 1e-15);
  EXPECT_TRUE(w_T_b.linear().isIdentity(1e-15));
  EXPECT_TRUE((yumi.fixed_transform("yumi_body", "world") * w_T_b).matrix().isIdentity(1e-15));
  EXPECT_TRUE(yumi.fixed_transform("yumi_body", "yumi_body").matrix().isIdentity(0));
  // Across a moving joint: refused, naming it.
  for (const auto& ab : {std::pair<const char*, const char*>{"world", "yumi_link_1_r"},
                         std::pair<const char*, const char*>{"gripper_l_base", "gripper_r_base"}}) {
    try {
      (void)yumi.fixed_transform(ab.first, ab.second);
      ADD_FAILURE() << ab.first << " -> " << ab.second;
    } catch (const UrdfError& e) {
      EXPECT_NE(std::string(e.what()).find("has the moving joint 'yumi_joint_"), std::string::npos) << e.what();
    }
  }
  try {
    (void)yumi.fixed_transform("world", "nope");
    ADD_FAILURE();
  } catch (const UrdfError& e) {
    EXPECT_NE(std::string(e.what()).find("link 'nope' not found in robot 'yumi'"), std::string::npos) << e.what();
  }
  // The pair: both arms from the shared body; the chains equal load_urdf's, the slave base from the file.
  const auto pair = yumi.pair({"yumi_body", "gripper_r_base"}, {"world", "gripper_l_base"});
  ASSERT_TRUE(pair.valid());
  EXPECT_EQ(pair.master().size(), 7);
  EXPECT_EQ(pair.slave().joint_name(0), "yumi_joint_1_l");
  EXPECT_LT((pair.slave_base().matrix() - w_T_b.inverse().matrix()).cwiseAbs().maxCoeff(), 1e-15);
  const ChainXd right = load_urdf(data + "/robots/abb_yumi.urdf", "yumi_body", "gripper_r_base");
  const Eigen::VectorXd q = Eigen::VectorXd::LinSpaced(7, -0.4, 0.5);
  EXPECT_TRUE(forward_kinematics(pair.master(), q).isApprox(forward_kinematics(right, q), 0));
  // A tool offset through ArmLinks.
  Pose<double> tool = Pose<double>::Identity();
  tool.translation() = Eigen::Vector3d(0, 0, 0.13);
  const ChainXd with_tool = yumi.chain(ArmLinks{"world", "gripper_r_base", tool});
  EXPECT_LT((forward_kinematics(with_tool, q).translation() -
             (forward_kinematics(yumi.chain("world", "gripper_r_base"), q) * tool).translation())
                .norm(),
            1e-15);
  // A slave with fewer than 6 joints is refused by name.
  try {
    (void)yumi.pair({"world", "gripper_r_base"}, {"gripper_l_base", "gripper_l_finger_r"});
    ADD_FAILURE();
  } catch (const UrdfError& e) {
    EXPECT_NE(std::string(e.what()).find("has 1 moving joints; a slave needs at least 6"), std::string::npos)
        << e.what();
  }
  // Errors name the source.
  try {
    (void)load_urdf_model(data + "/urdf_bad/truncated.urdf");
    ADD_FAILURE();
  } catch (const UrdfError& e) {
    EXPECT_NE(std::string(e.what()).find("truncated.urdf': not a valid URDF"), std::string::npos) << e.what();
  }
  const UrdfModel s = load_urdf_model_string("<robot name=\"r\"><link name=\"a\"/></robot>", "mine");
  EXPECT_EQ(s.source(), "mine");
}

TEST(Urdf, JointNamesMustBeOnePerJointAndDistinct) {
  const ChainXd good = load_urdf(models_dir + "/powercube6.urdf", "base_link", "tool");
  const auto names = good.joint_names();
  ASSERT_EQ(names.size(), 6u);
  EXPECT_TRUE(ChainXd(good.joints(), good.tool(), names).valid());
  auto dup = names;
  dup[3] = dup[1];
  EXPECT_FALSE(ChainXd(good.joints(), good.tool(), dup).valid());
  auto empty = names;
  empty[0].clear();
  EXPECT_FALSE(ChainXd(good.joints(), good.tool(), empty).valid());
  auto few = names;
  few.pop_back();
  EXPECT_FALSE(ChainXd(good.joints(), good.tool(), few).valid());
  // Without names: valid, every name empty, nothing found.
  const ChainXd unnamed(good.joints(), good.tool());
  EXPECT_TRUE(unnamed.valid());
  EXPECT_EQ(unnamed.joint_names(), std::vector<std::string>(6));
  EXPECT_EQ(unnamed.joint_index(""), -1);
}

}  // namespace
}  // namespace test
}  // namespace coopkin
