// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file urdf.hpp
/// Load a serial chain from URDF (target coopkin::urdf, needs urdfdom). Not included by coopkin.hpp.
///
/// The chain runs from `base_link` to `tip_link`: revolute, continuous and prismatic joints become Joints (URDF
/// origin and axis semantics; continuous joints get no position limits), fixed joints fold into the next joint's
/// origin (or into the tool transform after the last moving joint), and the tool frame is the tip link's frame.
/// URDF has no acceleration limits: those are left unlimited. Floating and planar joints are refused, and so are
/// mimic joints (a mimic couples two joints, which a serial Chain of independent joints cannot represent).
/// Errors throw coopkin::UrdfError with a message that names the file, element and reason. Loading allocates and
/// may throw: do it before the real-time loop.

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include "chain.hpp"

namespace coopkin {

/// Error while loading a URDF: what() says which element and why.
class UrdfError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace detail {

/// Collects urdfdom's console_bridge messages while it parses, so they can go into the exception text.
class UrdfLogCapture : public console_bridge::OutputHandler {
 public:
  UrdfLogCapture() : previous_(console_bridge::getOutputHandler()) { console_bridge::useOutputHandler(this); }
  ~UrdfLogCapture() override { console_bridge::useOutputHandler(previous_); }
  UrdfLogCapture(const UrdfLogCapture&) = delete;
  UrdfLogCapture& operator=(const UrdfLogCapture&) = delete;
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      if (!text_.empty()) text_ += "; ";
      text_ += text;
    }
  }
  const std::string& text() const { return text_; }

 private:
  console_bridge::OutputHandler* previous_;
  std::string text_;
};

inline Pose<double> urdf_pose(const urdf::Pose& p) {
  Pose<double> T = Pose<double>::Identity();
  const Eigen::Quaterniond q(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z);
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return T;
}

inline bool urdf_pose_finite(const urdf::Pose& p) {
  const double v[7] = {p.position.x, p.position.y, p.position.z, p.rotation.x,
                       p.rotation.y, p.rotation.z, p.rotation.w};
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

inline const char* urdf_joint_type_name(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE: return "revolute";
    case urdf::Joint::CONTINUOUS: return "continuous";
    case urdf::Joint::PRISMATIC: return "prismatic";
    case urdf::Joint::FLOATING: return "floating";
    case urdf::Joint::PLANAR: return "planar";
    case urdf::Joint::FIXED: return "fixed";
    default: return "unknown";
  }
}

inline ChainXd chain_from_urdf_model(const urdf::ModelInterface& model, const std::string& base_link,
                                     const std::string& tip_link, const std::string& where) {
  const auto base = model.getLink(base_link);
  if (!base) throw UrdfError(where + ": base link '" + base_link + "' not found in robot '" + model.getName() + "'");
  const auto tip = model.getLink(tip_link);
  if (!tip) throw UrdfError(where + ": tip link '" + tip_link + "' not found in robot '" + model.getName() + "'");

  // Walk from the tip up to the base.
  std::vector<urdf::JointConstSharedPtr> path;
  urdf::LinkConstSharedPtr link = tip;
  std::size_t guard = 0;
  while (link && link->name != base_link) {
    if (++guard > 100000) throw UrdfError(where + ": link tree too deep (cycle?) above '" + tip_link + "'");
    if (!link->parent_joint)
      throw UrdfError(where + ": no path from base link '" + base_link + "' to tip link '" + tip_link +
                      "' (reached root link '" + link->name + "' first)");
    path.push_back(link->parent_joint);
    link = link->getParent();
  }
  if (!link)
    throw UrdfError(where + ": no path from base link '" + base_link + "' to tip link '" + tip_link + "'");

  ChainXd::Joints joints;
  Pose<double> pending = Pose<double>::Identity();
  for (auto it = path.rbegin(); it != path.rend(); ++it) {
    const urdf::Joint& j = **it;
    const std::string jname = "joint '" + j.name + "'";
    if (!urdf_pose_finite(j.parent_to_joint_origin_transform))
      throw UrdfError(where + ": " + jname + ": <origin> has a non-finite value");
    const Pose<double> origin = pending * urdf_pose(j.parent_to_joint_origin_transform);
    if (j.type == urdf::Joint::FIXED) {
      pending = origin;
      continue;
    }
    if (j.type != urdf::Joint::REVOLUTE && j.type != urdf::Joint::CONTINUOUS && j.type != urdf::Joint::PRISMATIC)
      throw UrdfError(where + ": " + jname + " is " + urdf_joint_type_name(j.type) +
                      ": only revolute, continuous, prismatic and fixed joints form a serial chain");
    if (j.mimic)
      throw UrdfError(where + ": " + jname + " mimics joint '" + j.mimic->joint_name +
                      "': mimic joints are not supported (a Chain's joints are independent)");
    const Eigen::Vector3d axis(j.axis.x, j.axis.y, j.axis.z);
    if (!axis.allFinite()) throw UrdfError(where + ": " + jname + ": <axis> has a non-finite value");
    if (!(axis.norm() > 1e-12)) throw UrdfError(where + ": " + jname + ": <axis> is zero");
    JointLimits<double> lim;
    if (j.limits) {
      if (j.type != urdf::Joint::CONTINUOUS) {
        lim.lower = j.limits->lower;
        lim.upper = j.limits->upper;
      }
      if (j.limits->velocity > 0) lim.velocity = j.limits->velocity;
      if (!std::isfinite(j.limits->lower) || !std::isfinite(j.limits->upper) || !std::isfinite(j.limits->velocity))
        throw UrdfError(where + ": " + jname + ": <limit> has a non-finite value");
      if (j.type != urdf::Joint::CONTINUOUS && lim.lower > lim.upper) {
        std::ostringstream os;
        os << where << ": " << jname << ": <limit> lower " << lim.lower << " > upper " << lim.upper;
        throw UrdfError(os.str());
      }
      if (j.limits->velocity < 0) throw UrdfError(where + ": " + jname + ": <limit> velocity is negative");
    }
    const JointType type = j.type == urdf::Joint::PRISMATIC ? JointType::prismatic : JointType::revolute;
    joints.emplace_back(type, origin.linear(), origin.translation(), axis, lim);
    pending = Pose<double>::Identity();
  }
  if (joints.empty())
    throw UrdfError(where + ": no moving joint between '" + base_link + "' and '" + tip_link + "'");
  return ChainXd(joints, pending);
}

}  // namespace detail

/// Chain from base_link to tip_link of the URDF text `xml`. Throws UrdfError (malformed XML, link not found, no
/// path, unsupported joint, zero axis, non-finite origin, inconsistent limits).
/// - Frames: the chain's base frame is base_link's frame; the tool frame is tip_link's frame.
/// - Units: URDF's (m, rad, rad/s or m/s).
/// - Sizes: one Joint per revolute/continuous/prismatic joint on the path.
/// - Pre: none (throws on every malformed input; not for a real-time path: allocates).
/// - Status: none: success returns the chain, failure throws UrdfError naming the element and the reason.
/// - Eq: none (model input).
inline ChainXd load_urdf_string(const std::string& xml, const std::string& base_link, const std::string& tip_link,
                                const std::string& where = "URDF string") {
  urdf::ModelInterfaceSharedPtr model;
  std::string log;
  {
    detail::UrdfLogCapture capture;
    try {
      model = urdf::parseURDF(xml);
    } catch (const std::exception& e) {
      throw UrdfError(where + ": urdfdom failed: " + e.what());
    }
    log = capture.text();
  }
  if (!model) throw UrdfError(where + ": not a valid URDF" + (log.empty() ? std::string() : ": " + log));
  return detail::chain_from_urdf_model(*model, base_link, tip_link, where);
}

/// Chain from base_link to tip_link of the URDF file at `path`. Throws UrdfError (file missing or unreadable, and
/// everything load_urdf_string reports).
/// - Frames: as load_urdf_string.
/// - Units: as load_urdf_string.
/// - Sizes: as load_urdf_string.
/// - Pre: none (throws UrdfError; allocates).
/// - Status: none: throws UrdfError.
/// - Eq: none (model input).
inline ChainXd load_urdf(const std::string& path, const std::string& base_link, const std::string& tip_link) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw UrdfError("'" + path + "': cannot open file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return load_urdf_string(ss.str(), base_link, tip_link, "'" + path + "'");
}

/// Fixed-size copy of a run-time-sized chain; false (and `out` untouched) when the joint count is not N.
/// - Frames: unchanged.
/// - Units: unchanged.
/// - Sizes: chain.size() must equal N.
/// - Pre: none.
/// - Status: the bool result (false on a size mismatch).
/// - Eq: none.
template <int N>
bool to_fixed(const ChainXd& chain, Chain<double, N>& out) noexcept {
  static_assert(N > 0, "N must be a fixed joint count");
  if (chain.size() != N) return false;
  typename Chain<double, N>::Joints js{};
  for (int i = 0; i < N; ++i) js[static_cast<std::size_t>(i)] = chain.joint(i);
  out = Chain<double, N>(js, chain.tool());
  return true;
}

/// Fixed-size copy of a run-time-sized chain; throws UrdfError naming both counts on a mismatch.
/// - Frames: unchanged.
/// - Units: unchanged.
/// - Sizes: chain.size() must equal N.
/// - Pre: none.
/// - Status: none: throws UrdfError on a size mismatch.
/// - Eq: none.
template <int N>
Chain<double, N> to_fixed(const ChainXd& chain) {
  Chain<double, N> out;
  if (!to_fixed<N>(chain, out))
    throw UrdfError("chain has " + std::to_string(chain.size()) + " moving joints, expected " + std::to_string(N));
  return out;
}

}  // namespace coopkin
