// SPDX-License-Identifier: BSD-3-Clause
// URDF loading: the PowerCube URDF and a 7-DOF URDF against their C++ models (FK and Jacobian to 1e-12), fixed
// joint folding, fixed-size conversion, and a malformed-input corpus where each case gets its exact error.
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
      {"no_path.urdf", "a", "b", "no path from base link 'a' to tip link 'b' (reached root link 'root' first)"},
      {"no_path.urdf", "root", "zzz", "tip link 'zzz' not found in robot 't'"},
      {"no_path.urdf", "yyy", "a", "base link 'yyy' not found in robot 't'"},
      {"does_not_exist.urdf", "a", "b", "does_not_exist.urdf': cannot open file"},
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

}  // namespace
}  // namespace test
}  // namespace coopkin
