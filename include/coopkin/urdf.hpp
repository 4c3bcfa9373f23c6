// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file urdf.hpp
/// Load serial chains and whole cells from URDF (target coopkin::urdf, needs urdfdom). Not included by coopkin.hpp.
///
/// load_urdf_model parses a description once (one arm, or a cell with both arms); its UrdfModel gives the chain
/// between any two links, the fixed transform between any two links, and a cell's CooperativePair. load_urdf is
/// the one-chain shortcut. Loading allocates and throws coopkin::UrdfError naming the file, element and reason: do
/// it before the real-time loop. What a chain is made of, how limits are read, which input is refused before the
/// parser and why, and thread safety: docs/urdf.md.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <unordered_set>
#include <vector>

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include "chain.hpp"
#include "fixed.hpp"  // to_fixed<N>(chain, out): the noexcept overload, Eigen only
#include "pair.hpp"

// Header-only by default: every function below is inline. A target linking coopkin::instances built with urdfdom
// gets COOPKIN_EXTERN_URDF: this header then declares the loader's entry points only, and the library
// (src/instances_urdf.cpp, COOPKIN_DEFINE_INSTANCES) holds their one definition.
#if defined(COOPKIN_EXTERN_URDF) && !defined(COOPKIN_DEFINE_INSTANCES)
/// Defined when the loader's definitions come from coopkin::instances (this header then declares them only).
#define COOPKIN_URDF_DECLARATIONS_ONLY
#endif
#if defined(COOPKIN_URDF_DECLARATIONS_ONLY) || defined(COOPKIN_DEFINE_INSTANCES)
/// The loader's entry points: plain declarations and the library's one definition.
#define COOPKIN_URDF_API
#else
/// The loader's entry points: inline (header-only, the default).
#define COOPKIN_URDF_API inline
#endif

namespace coopkin {

/// Error while loading a URDF: what() says which element and why.
class UrdfError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Largest URDF text the loader accepts [bytes] (64 MiB; a 100,001-joint chain is about 18 MB).
inline constexpr std::size_t urdf_max_document_bytes = std::size_t(64) << 20;
/// Deepest element nesting the loader accepts (the `<robot>` element is level 1; real URDFs use fewer than 10).
inline constexpr int urdf_max_nesting_depth = 256;

#if !defined(COOPKIN_URDF_DECLARATIONS_ONLY)  // the loader's internals: the definitions need them
namespace detail {

/// Serialises urdfdom parses (the console_bridge handler is process-wide). One per program (inline function).
inline std::mutex& urdf_parse_mutex() {
  static std::mutex m;
  return m;
}

/// The console_bridge handler installed while urdfdom parses. Immortal (never destroyed): console_bridge keeps the
/// previous handler for restorePreviousOutputHandler(), and that may be this one long after a load ended. Messages
/// of the loading thread go into its sink; messages of other threads go on to the handler that was installed.
class UrdfLogRouter final : public console_bridge::OutputHandler {
 public:
  static UrdfLogRouter& instance() {
    static UrdfLogRouter* const router = new UrdfLogRouter();  // deliberately never deleted
    return *router;
  }
  void log(const std::string& text, console_bridge::LogLevel level, const char* file, int line) override {
    console_bridge::OutputHandler* forward = nullptr;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (sink_ != nullptr && std::this_thread::get_id() == owner_) {
        if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
          if (!sink_->empty()) *sink_ += "; ";
          *sink_ += text;
        }
        return;
      }
      forward = forward_;
    }
    if (forward != nullptr) forward->log(text, level, file, line);
  }
  /// Start capturing the calling thread's messages into *sink; returns the handler to restore. Call with
  /// urdf_parse_mutex() held.
  console_bridge::OutputHandler* begin(std::string* sink) {
    console_bridge::OutputHandler* previous = console_bridge::getOutputHandler();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      sink_ = sink;
      owner_ = std::this_thread::get_id();
      if (previous != this) forward_ = previous;
    }
    console_bridge::useOutputHandler(this);
    return previous;
  }
  void end(console_bridge::OutputHandler* previous) {
    console_bridge::useOutputHandler(previous);
    std::lock_guard<std::mutex> lock(mutex_);
    sink_ = nullptr;
    owner_ = std::thread::id();
  }

 private:
  UrdfLogRouter() = default;
  std::mutex mutex_;
  std::string* sink_{nullptr};
  std::thread::id owner_{};
  console_bridge::OutputHandler* forward_{nullptr};
};

/// Collects urdfdom's console_bridge messages (warnings and errors) while it parses, for the exception text.
/// Holds urdf_parse_mutex() for its lifetime.
class UrdfLogCapture {
 public:
  UrdfLogCapture() : lock_(urdf_parse_mutex()), previous_(UrdfLogRouter::instance().begin(&text_)) {}
  ~UrdfLogCapture() { UrdfLogRouter::instance().end(previous_); }
  UrdfLogCapture(const UrdfLogCapture&) = delete;
  UrdfLogCapture& operator=(const UrdfLogCapture&) = delete;
  /// The captured text; read it before the capture ends (the owning thread only).
  const std::string& text() const { return text_; }

 private:
  std::lock_guard<std::mutex> lock_;
  std::string text_;  // declared before previous_: begin() gets its address during construction
  console_bridge::OutputHandler* previous_;
};

/// 1-based line of byte offset `pos`.
inline std::size_t urdf_line_of(const std::string& xml, std::size_t pos) {
  std::size_t line = 1;
  for (std::size_t i = 0; i < pos && i < xml.size(); ++i) line += xml[i] == '\n' ? 1u : 0u;
  return line;
}

inline std::string urdf_hex_byte(unsigned char c) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "0x%02X", static_cast<unsigned>(c));
  return buf;
}

inline bool urdf_starts_with(const std::string& s, std::size_t i, const char* p, bool ignore_case = false) {
  for (std::size_t k = 0; p[k] != '\0'; ++k) {
    if (i + k >= s.size()) return false;
    char a = s[i + k];
    char b = p[k];
    if (ignore_case) {
      if (a >= 'A' && a <= 'Z') a = static_cast<char>(a - 'A' + 'a');
      if (b >= 'A' && b <= 'Z') b = static_cast<char>(b - 'A' + 'a');
    }
    if (a != b) return false;
  }
  return true;
}

inline bool urdf_ascii_alpha(unsigned char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); }
inline bool urdf_ascii_digit(unsigned char c) { return c >= '0' && c <= '9'; }
inline bool urdf_name_char(unsigned char c) {
  return urdf_ascii_alpha(c) || urdf_ascii_digit(c) || c == '_' || c == '.' || c == ':' || c == '-';
}
inline bool urdf_space(unsigned char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

/// End (one past the closing '>') of the `<?xml` declaration at i, or npos when it is not in the plain form
/// `<?xml` [name chars] (ws name ws* = ws* "value" | 'value')* ws* [?] `>`, values of [A-Za-z0-9_.:/+-]. In that
/// form TinyXML 2.6 ends it at its first '>' too, whichever attributes it honours quotes for (version, encoding,
/// standalone) and whichever it reads over (up to the next white space or '>').
inline std::size_t urdf_plain_declaration_end(const std::string& s, std::size_t i) {
  const std::size_t n = s.size();
  std::size_t j = i + 5;
  while (j < n && urdf_name_char(static_cast<unsigned char>(s[j]))) ++j;  // <?xml-stylesheet ...
  for (;;) {
    const std::size_t ws = j;
    while (j < n && urdf_space(static_cast<unsigned char>(s[j]))) ++j;
    if (j < n && s[j] == '>') return j + 1;
    if (j + 1 < n && s[j] == '?' && s[j + 1] == '>') return j + 2;
    if (j == ws || j >= n) return std::string::npos;  // attributes need white space before them
    const unsigned char c0 = static_cast<unsigned char>(s[j]);
    if (!(urdf_ascii_alpha(c0) || c0 == '_')) return std::string::npos;
    while (j < n && urdf_name_char(static_cast<unsigned char>(s[j]))) ++j;
    while (j < n && urdf_space(static_cast<unsigned char>(s[j]))) ++j;
    if (j >= n || s[j] != '=') return std::string::npos;
    ++j;
    while (j < n && urdf_space(static_cast<unsigned char>(s[j]))) ++j;
    if (j >= n || (s[j] != '"' && s[j] != '\'')) return std::string::npos;
    const char quote = s[j++];
    while (j < n && s[j] != quote) {
      const unsigned char c = static_cast<unsigned char>(s[j]);
      if (!(urdf_ascii_alpha(c) || urdf_ascii_digit(c) || c == '_' || c == '.' || c == ':' || c == '/' || c == '+' ||
            c == '-'))
        return std::string::npos;
      ++j;
    }
    if (j >= n) return std::string::npos;
    ++j;  // closing quote
  }
}

/// The checks before urdfdom sees the text (docs/urdf.md, "Input bounds"): size, text (not binary, UTF-8), nesting
/// depth. `noun` is "file" or "string" for the messages.
inline void urdf_prescan(const std::string& xml, const std::string& where, const char* noun) {
  const std::size_t n = xml.size();
  if (n > urdf_max_document_bytes)
    throw UrdfError(where + ": " + std::to_string(n) + " bytes, more than the loader's limit of " +
                    std::to_string(urdf_max_document_bytes) + " bytes (urdf_max_document_bytes)");
  std::size_t first = 0;
  while (first < n && urdf_space(static_cast<unsigned char>(xml[first]))) ++first;
  if (first == n) throw UrdfError(where + ": is empty" + (n > 0 ? " (only white space)" : std::string()));
  if (n >= 2 && ((static_cast<unsigned char>(xml[0]) == 0xFF && static_cast<unsigned char>(xml[1]) == 0xFE) ||
                 (static_cast<unsigned char>(xml[0]) == 0xFE && static_cast<unsigned char>(xml[1]) == 0xFF)))
    throw UrdfError(where + ": is UTF-16 text (byte-order mark " + urdf_hex_byte(static_cast<unsigned char>(xml[0])) +
                    " " + urdf_hex_byte(static_cast<unsigned char>(xml[1])) +
                    "); URDF is read as UTF-8: convert it (e.g. iconv -f UTF-16 -t UTF-8)");
  const std::string binary =
      std::string(": is ") + (noun[0] == 'f' ? "a binary file" : "binary data") + ", not URDF XML";
  const std::size_t nul = xml.find('\0');
  if (nul != std::string::npos)
    throw UrdfError(where + binary + " (NUL byte at offset " + std::to_string(nul) + ", line " +
                    std::to_string(urdf_line_of(xml, nul)) + ")");
  // Control bytes and UTF-8. Valid UTF-8 matters beyond politeness: TinyXML in UTF-8 mode copies a lead byte's
  // whole sequence without looking at it, so a stray lead byte could swallow the '<' or quote the scan below sees.
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char c = static_cast<unsigned char>(xml[i]);
    if (c < 0x20 && c != '\t' && c != '\n' && c != '\r')
      throw UrdfError(where + binary + " (control byte " + urdf_hex_byte(c) + " at offset " + std::to_string(i) +
                      ", line " + std::to_string(urdf_line_of(xml, i)) + ")");
    if (c < 0x80) continue;
    const int more = c >= 0xC2 && c <= 0xDF ? 1 : c >= 0xE0 && c <= 0xEF ? 2 : c >= 0xF0 && c <= 0xF4 ? 3 : -1;
    bool ok = more > 0 && i + static_cast<std::size_t>(more) < n;
    for (int k = 1; ok && k <= more; ++k) {
      const unsigned char d = static_cast<unsigned char>(xml[i + static_cast<std::size_t>(k)]);
      ok = d >= 0x80 && d <= 0xBF;
    }
    if (!ok)
      throw UrdfError(where + ": line " + std::to_string(urdf_line_of(xml, i)) + ": byte " + urdf_hex_byte(c) +
                      " at offset " + std::to_string(i) + " is not UTF-8 (URDF text is read as UTF-8)");
    i += static_cast<std::size_t>(more);
  }
  // Nesting depth, reading the markup as TinyXML 2.6's Identify()/Parse() do.
  int depth = 0;
  std::size_t i = 0;
  while (i < n) {
    if (xml[i] != '<') {  // text runs to the next '<' (entities cannot contain one)
      ++i;
      continue;
    }
    std::size_t end = std::string::npos;
    if (urdf_starts_with(xml, i, "<?xml", true)) {
      end = urdf_plain_declaration_end(xml, i);
      if (end == std::string::npos)
        throw UrdfError(where + ": line " + std::to_string(urdf_line_of(xml, i)) +
                        ": XML declaration not in the plain form <?xml version=\"1.0\" encoding=\"UTF-8\"?> (values "
                        "of letters, digits and _.:/+- only)");
    } else if (urdf_starts_with(xml, i, "<!--")) {
      end = xml.find("-->", i + 4);
      if (end != std::string::npos) end += 3;
    } else if (urdf_starts_with(xml, i, "<![CDATA[")) {
      end = xml.find("]]>", i + 9);
      if (end != std::string::npos) end += 3;
    } else if (urdf_starts_with(xml, i, "</")) {  // an end tag: TinyXML accepts only '</name' ws* '>'
      if (depth > 0) --depth;
      end = xml.find('>', i + 2);
      if (end != std::string::npos) end += 1;
    } else if (i + 1 < n && (urdf_ascii_alpha(static_cast<unsigned char>(xml[i + 1])) || xml[i + 1] == '_' ||
                             static_cast<unsigned char>(xml[i + 1]) >= 127)) {
      // A start tag: '>' outside quoted attribute values ends it; "/>" makes it empty. (TinyXML stops with an error
      // at a quote anywhere else in a tag, and at a '/' not directly before the '>'.)
      char quote = 0;
      bool slash = false;
      for (std::size_t j = i + 1; j < n; ++j) {
        const char c = xml[j];
        if (quote != 0) {
          if (c == quote) quote = 0;
        } else if (c == '"' || c == '\'') {
          quote = c;
          slash = false;
        } else if (c == '>') {
          end = j + 1;
          break;
        } else {
          slash = c == '/';
        }
      }
      if (end != std::string::npos && !slash && ++depth > urdf_max_nesting_depth)
        throw UrdfError(where + ": line " + std::to_string(urdf_line_of(xml, i)) + ": elements nested deeper than " +
                        std::to_string(urdf_max_nesting_depth) + " levels (urdf_max_nesting_depth)");
    } else {  // <!DOCTYPE ...>, <?target ...>, "< x": TinyXML reads an "unknown" node up to the first '>'
      end = xml.find('>', i + 1);
      if (end != std::string::npos) end += 1;
    }
    if (end == std::string::npos) return;  // unterminated: TinyXML stops there with an error, no deeper
    i = end;
  }
}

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
    case urdf::Joint::REVOLUTE:
      return "revolute";
    case urdf::Joint::CONTINUOUS:
      return "continuous";
    case urdf::Joint::PRISMATIC:
      return "prismatic";
    case urdf::Joint::FLOATING:
      return "floating";
    case urdf::Joint::PLANAR:
      return "planar";
    case urdf::Joint::FIXED:
      return "fixed";
    default:
      return "unknown";
  }
}

inline ChainXd chain_from_urdf_model(const urdf::ModelInterface& model, const std::string& base_link,
                                     const std::string& tip_link, const std::string& where,
                                     const Pose<double>& tool_offset) {
  const auto base = model.getLink(base_link);
  if (!base) throw UrdfError(where + ": base link '" + base_link + "' not found in robot '" + model.getName() + "'");
  const auto tip = model.getLink(tip_link);
  if (!tip) throw UrdfError(where + ": tip link '" + tip_link + "' not found in robot '" + model.getName() + "'");

  // Walk from the tip up to the root, remembering every ancestor. urdfdom checks that the model has one root, not
  // that every link reaches it: links in a loop apart from the root tree (b -> c -> b) are accepted, so a visited
  // set finds loops exactly (no step bound: a chain of any length below urdf_max_document_bytes is walked).
  std::vector<urdf::JointConstSharedPtr> up;     // tip's parent joint first
  std::vector<const urdf::Link*> tip_ancestors;  // tip, its parent, ... (the root last)
  std::unordered_set<const urdf::Link*> visited;
  for (urdf::LinkConstSharedPtr link = tip; link; link = link->getParent()) {
    if (!visited.insert(link.get()).second)
      throw UrdfError(where + ": kinematic loop: link '" + link->name +
                      "' is its own ancestor (walking up from tip link '" + tip_link +
                      "'); a serial chain needs a tree");
    tip_ancestors.push_back(link.get());
    if (link->name == base_link) break;
    if (!link->parent_joint) break;
    up.push_back(link->parent_joint);
  }
  // The base need not be an ancestor of the tip: a frame beside the arm (UR's `base`, fixed under `base_link`) is a
  // base too. Walk up from it to the first ancestor the tip shares (the common ancestor); every joint on that walk
  // must be fixed, and their transforms give where the common ancestor is in the base frame.
  Pose<double> base_T_ancestor = Pose<double>::Identity();
  const urdf::Link* ancestor = nullptr;
  {
    std::unordered_set<const urdf::Link*> on_tip_path(tip_ancestors.begin(), tip_ancestors.end());
    std::unordered_set<const urdf::Link*> seen;
    for (urdf::LinkConstSharedPtr link = base; link; link = link->getParent()) {
      if (on_tip_path.count(link.get())) {
        ancestor = link.get();
        break;
      }
      if (!seen.insert(link.get()).second)
        throw UrdfError(where + ": kinematic loop: link '" + link->name +
                        "' is its own ancestor (walking up from base "
                        "link '" +
                        base_link + "'); a serial chain needs a tree");
      if (!link->parent_joint) break;
      const urdf::Joint& j = *link->parent_joint;
      if (j.type != urdf::Joint::FIXED)
        throw UrdfError(where + ": base link '" + base_link + "' is not an ancestor of tip link '" + tip_link +
                        "', and the path from it to their common ancestor has the moving joint '" + j.name +
                        "' (a base beside the arm must hang on fixed joints)");
      if (!urdf_pose_finite(j.parent_to_joint_origin_transform))
        throw UrdfError(where + ": joint '" + j.name + "': <origin> has a non-finite value");
      base_T_ancestor = base_T_ancestor * urdf_pose(j.parent_to_joint_origin_transform).inverse();
    }
  }
  if (!ancestor)
    throw UrdfError(where + ": no path from base link '" + base_link + "' to tip link '" + tip_link +
                    "' (they share no ancestor)");
  // The moving part: the tip's parent joints below the common ancestor, from the ancestor down.
  std::vector<urdf::JointConstSharedPtr> path;
  for (std::size_t k = 0; k < up.size() && tip_ancestors[k] != ancestor; ++k) path.push_back(up[k]);

  ChainXd::Joints joints;
  std::vector<std::string> names;
  Pose<double> pending = base_T_ancestor;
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
                      "': mimic joints are not supported on the chain from '" + base_link + "' to '" + tip_link +
                      "' (a Chain's joints are independent; mimic joints in side branches, such as gripper fingers, "
                      "are ignored)");
    const Eigen::Vector3d axis(j.axis.x, j.axis.y, j.axis.z);
    if (!axis.allFinite()) throw UrdfError(where + ": " + jname + ": <axis> has a non-finite value");
    if (!(axis.norm() > 1e-12)) throw UrdfError(where + ": " + jname + ": <axis> is zero");
    JointLimits<double> lim;
    if (j.limits) {
      if (j.type != urdf::Joint::CONTINUOUS) {
        lim.lower = j.limits->lower;
        lim.upper = j.limits->upper;
      }
      lim.velocity = j.limits->velocity;  // literal: velocity="0" is a speed bound of 0 (docs/urdf.md)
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
    names.push_back(j.name);
    pending = Pose<double>::Identity();
  }
  if (joints.empty()) throw UrdfError(where + ": no moving joint between '" + base_link + "' and '" + tip_link + "'");
  return ChainXd(joints, pending * tool_offset, std::move(names));
}

/// root_T_link for a link whose path to the model's root (or to `stop`, when met) has fixed joints only; throws
/// naming the first moving joint. Sets *reached to the last link walked (the root, or `stop`).
inline Pose<double> urdf_fixed_up(const urdf::ModelInterface& model, const urdf::Link* link, const urdf::Link* stop,
                                  const std::string& where, const std::string& from, const std::string& to) {
  Pose<double> T = Pose<double>::Identity();  // top_T_link, built from the link upwards
  std::unordered_set<const urdf::Link*> seen;
  while (link != stop && link->parent_joint) {
    if (!seen.insert(link).second)
      throw UrdfError(where + ": kinematic loop: link '" + link->name + "' is its own ancestor");
    const urdf::Joint& j = *link->parent_joint;
    if (j.type != urdf::Joint::FIXED)
      throw UrdfError(where + ": the path from link '" + from + "' to link '" + to + "' has the moving joint '" +
                      j.name + "' (" + urdf_joint_type_name(j.type) +
                      "): a fixed transform needs fixed joints only (take a chain across moving joints)");
    if (!urdf_pose_finite(j.parent_to_joint_origin_transform))
      throw UrdfError(where + ": joint '" + j.name + "': <origin> has a non-finite value");
    T = urdf_pose(j.parent_to_joint_origin_transform) * T;
    link = model.getLink(j.parent_link_name).get();
    if (link == nullptr) throw UrdfError(where + ": joint '" + j.name + "': parent link not found");
  }
  return T;
}

/// from_T_to across fixed joints only (see UrdfModel::fixed_transform).
inline Pose<double> urdf_fixed_transform(const urdf::ModelInterface& model, const std::string& from_link,
                                         const std::string& to_link, const std::string& where) {
  const auto a = model.getLink(from_link);
  if (!a) throw UrdfError(where + ": link '" + from_link + "' not found in robot '" + model.getName() + "'");
  const auto b = model.getLink(to_link);
  if (!b) throw UrdfError(where + ": link '" + to_link + "' not found in robot '" + model.getName() + "'");
  // The common ancestor: the first of a's ancestors (a included) that is also one of b's.
  std::unordered_set<const urdf::Link*> b_up;
  for (urdf::LinkConstSharedPtr l = b; l; l = l->getParent())
    if (!b_up.insert(l.get()).second) break;  // a loop: urdf_fixed_up names it
  const urdf::Link* common = nullptr;
  {
    std::unordered_set<const urdf::Link*> seen;
    for (urdf::LinkConstSharedPtr l = a; l && seen.insert(l.get()).second; l = l->getParent())
      if (b_up.count(l.get())) {
        common = l.get();
        break;
      }
  }
  if (common == nullptr) throw UrdfError(where + ": links '" + from_link + "' and '" + to_link + "' share no ancestor");
  const Pose<double> c_T_a = urdf_fixed_up(model, a.get(), common, where, from_link, to_link);
  const Pose<double> c_T_b = urdf_fixed_up(model, b.get(), common, where, from_link, to_link);
  return c_T_a.inverse() * c_T_b;
}

}  // namespace detail

namespace detail {

/// Where and how a text is xacro rather than URDF: an element in the xacro namespace (`<xacro:macro>`, ...) or a
/// `${...}` / `$(...)` substitution in an attribute value, outside comments and CDATA. Empty `what` when the text
/// is plain URDF. A bare `xmlns:xacro` declaration is not xacro content: xacro leaves it in its own output.
struct UrdfXacroFinding {
  std::size_t pos{std::string::npos};
  std::string what;
};

inline UrdfXacroFinding urdf_find_xacro(const std::string& xml) {
  // The prefixes bound to the xacro namespace (xmlns:PREFIX="http://www.ros.org/wiki/xacro", or ros.org/wiki/xacro);
  // "xacro" always counts, as xacro itself accepts it undeclared.
  std::unordered_set<std::string> prefixes{"xacro"};
  // A declaration inside a comment binds nothing: skip the comments' spans (in order, as the search moves on).
  std::size_t comment_begin = xml.find("<!--"), comment_end = 0;
  for (std::size_t at = xml.find("xmlns:"); at != std::string::npos; at = xml.find("xmlns:", at + 6)) {
    while (comment_begin != std::string::npos && comment_begin < at) {
      const std::size_t close = xml.find("-->", comment_begin + 4);
      comment_end = close == std::string::npos ? xml.size() : close + 3;
      if (comment_end > at) break;
      comment_begin = xml.find("<!--", comment_end);
    }
    if (comment_begin != std::string::npos && comment_begin < at && at < comment_end) continue;
    std::size_t e = at + 6;
    while (e < xml.size() && urdf_name_char(static_cast<unsigned char>(xml[e])) && xml[e] != ':') ++e;
    std::size_t v = e;
    while (v < xml.size() && (urdf_space(static_cast<unsigned char>(xml[v])) || xml[v] == '=')) ++v;
    if (v >= xml.size() || (xml[v] != '"' && xml[v] != '\'')) continue;
    const std::size_t close = xml.find(xml[v], v + 1);
    if (close == std::string::npos) continue;
    const std::string uri = xml.substr(v + 1, close - v - 1);
    if (uri.find("ros.org/wiki/xacro") != std::string::npos || uri.find("wiki.ros.org/xacro") != std::string::npos)
      prefixes.insert(xml.substr(at + 6, e - at - 6));
  }
  const std::size_t n = xml.size();
  std::size_t i = 0;
  while (i < n) {
    if (xml[i] != '<') {
      ++i;
      continue;
    }
    if (urdf_starts_with(xml, i, "<!--")) {
      const std::size_t e = xml.find("-->", i + 4);
      if (e == std::string::npos) break;
      i = e + 3;
      continue;
    }
    if (urdf_starts_with(xml, i, "<![CDATA[")) {
      const std::size_t e = xml.find("]]>", i + 9);
      if (e == std::string::npos) break;
      i = e + 3;
      continue;
    }
    if (i + 1 < n && (xml[i + 1] == '?' || xml[i + 1] == '!')) {
      const std::size_t e = xml.find('>', i + 1);
      if (e == std::string::npos) break;
      i = e + 1;
      continue;
    }
    const bool end_tag = i + 1 < n && xml[i + 1] == '/';
    std::size_t j = i + (end_tag ? 2 : 1);
    const std::size_t name_begin = j;
    while (j < n && urdf_name_char(static_cast<unsigned char>(xml[j]))) ++j;
    const std::string tag = xml.substr(name_begin, j - name_begin);
    const std::size_t colon = tag.find(':');
    if (colon != std::string::npos && colon + 1 < tag.size() && prefixes.count(tag.substr(0, colon)) != 0)
      return {i, "the xacro element <" + tag + ">"};
    // The rest of the tag: quoted attribute values, up to the '>' outside quotes.
    char quote = 0;
    for (; j < n; ++j) {
      const char c = xml[j];
      if (quote != 0) {
        if (c == quote) {
          quote = 0;
        } else if (c == '$' && j + 1 < n && xml[j + 1] == '$') {
          ++j;  // xacro's escape "$${" / "$$(": a literal "${" in xacro's output, not a substitution
        } else if (c == '$' && j + 1 < n && (xml[j + 1] == '{' || xml[j + 1] == '(')) {
          std::size_t e = j + 2;
          while (e < n && e < j + 40 && xml[e] != quote && xml[e] != (xml[j + 1] == '{' ? '}' : ')')) ++e;
          const std::string sub = xml.substr(j, std::min(e + 1, n) - j);
          return {j, "the xacro substitution \"" + sub + "\" in the <" + tag + "> element"};
        }
      } else if (c == '"' || c == '\'') {
        quote = c;
      } else if (c == '>') {
        break;
      }
    }
    i = j + 1;
  }
  return {};
}

/// Parse URDF text once: the pre-scan, the xacro check, urdfdom (its messages in the error).
inline urdf::ModelInterfaceSharedPtr urdf_parse_text(const std::string& xml, const std::string& where,
                                                     const char* noun) {
  urdf_prescan(xml, where, noun);
  const UrdfXacroFinding xacro = urdf_find_xacro(xml);
  if (!xacro.what.empty())
    throw UrdfError(where + ": line " + std::to_string(urdf_line_of(xml, xacro.pos)) + ": " + xacro.what +
                    ": this is xacro, not URDF yet: run xacro first, e.g. `xacro robot.urdf.xacro > robot.urdf`, "
                    "and load its output");
  urdf::ModelInterfaceSharedPtr model;
  std::string log;
  {
    UrdfLogCapture capture;
    try {
      model = urdf::parseURDF(xml);
    } catch (const std::exception& e) {
      throw UrdfError(where + ": urdfdom failed: " + e.what());
    }
    log = capture.text();
  }
  if (!model) throw UrdfError(where + ": not a valid URDF" + (log.empty() ? std::string() : ": " + log));
  return model;
}

inline void urdf_check_tool_offset(const Pose<double>& tool_offset, const std::string& where) {
  if (!tool_offset.matrix().allFinite() ||
      !(tool_offset.linear().transpose() * tool_offset.linear()).isIdentity(1e-9) ||
      !(tool_offset.linear().determinant() > 0))
    throw UrdfError(where + ": the tool offset is not a rigid transform (finite, with a rotation matrix)");
}

/// The text of a URDF file, read with the loader's bounds (a FIFO or /dev/zero never ends).
inline std::string urdf_read_file(const std::string& path, const std::string& where) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw UrdfError(where + ": is a directory, not a URDF file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw UrdfError(where + ": cannot open file");
  std::string text;
  std::vector<char> buf(std::size_t(1) << 16);
  while (text.size() <= urdf_max_document_bytes) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const std::streamsize got = in.gcount();
    if (got > 0) text.append(buf.data(), static_cast<std::size_t>(got));
    if (!in) break;
  }
  if (in.bad()) throw UrdfError(where + ": read error");
  if (text.size() > urdf_max_document_bytes)
    throw UrdfError(where + ": larger than the loader's limit of " + std::to_string(urdf_max_document_bytes) +
                    " bytes (urdf_max_document_bytes)");
  return text;
}

inline ChainXd load_urdf_text(const std::string& xml, const std::string& base_link, const std::string& tip_link,
                              const std::string& where, const char* noun, const Pose<double>& tool_offset) {
  urdf_check_tool_offset(tool_offset, where);
  const urdf::ModelInterfaceSharedPtr model = urdf_parse_text(xml, where, noun);
  return chain_from_urdf_model(*model, base_link, tip_link, where, tool_offset);
}

}  // namespace detail
#endif

/// Chain from base_link to tip_link of the URDF text `xml` (docs/urdf.md). Allocates: not for a real-time path.
/// Safe to call from several threads at once.
/// Frames: the chain's base frame is base_link's frame, the tool frame tip_link's frame times tool_offset.
/// \param xml URDF text (UTF-8)
/// \param base_link any link that hangs on fixed joints from an ancestor of tip_link (an ancestor itself, or a
///        frame beside the arm such as UR's `base` under `base_link`)
/// \param tip_link the link whose frame is the tool frame
/// \param where how the error messages name the text
/// \param tool_offset tip_T_tool, a rigid transform [m]
/// \return the chain, one Joint per revolute, continuous or prismatic joint on the path, in URDF's units (m, rad,
///         rad/s or m/s; velocity="0" is a speed bound of 0, not "unlimited")
/// \throws UrdfError naming the element and the reason: text too large, binary or not UTF-8, nested deeper than
///         urdf_max_nesting_depth, malformed XML, xacro input, link not found, no path, kinematic loop, unsupported
///         joint, zero axis, non-finite origin, inconsistent limits, a tool offset that is not rigid
COOPKIN_URDF_API ChainXd load_urdf_string(const std::string& xml, const std::string& base_link,
                                          const std::string& tip_link, const std::string& where = "URDF string",
                                          const Pose<double>& tool_offset = Pose<double>::Identity());

/// Chain from base_link to tip_link of the URDF file at `path`: load_urdf_string on the file's text. Allocates.
/// Safe to call from several threads at once.
/// \param path file name
/// \param base_link, tip_link, tool_offset the arguments of load_urdf_string
/// \return the chain, as load_urdf_string's (frames, units, sizes)
/// \throws UrdfError for a file missing, a directory, unreadable, larger than urdf_max_document_bytes or binary, and
///         everything load_urdf_string reports
/// \see load_urdf_string
COOPKIN_URDF_API ChainXd load_urdf(const std::string& path, const std::string& base_link, const std::string& tip_link,
                                   const Pose<double>& tool_offset = Pose<double>::Identity());

/// The links of one arm in a robot description: the chain runs from `base` to `tip`, the tool frame is the tip
/// link's frame times `tool_offset`.
struct ArmLinks {
  std::string base;                                    ///< the arm's base link (its chain's base frame)
  std::string tip;                                     ///< the link whose frame is the tool frame
  Pose<double> tool_offset{Pose<double>::Identity()};  ///< tip_T_tool (identity: the tip link's frame)
};

/// A whole robot description parsed once: one arm, or a cell with both arms (under `world`, or a two-arm robot).
/// Take the chain between any two links and the fixed transform between any two links from it, as often as
/// needed; a cell's CooperativePair comes from pair(). Loading and every query allocate and may throw UrdfError:
/// configure time, not the real-time loop. Copies share the parsed tree (immutable); safe to query from several
/// threads at once.
class UrdfModel {
 public:
  /// The robot's name (the `<robot name>` attribute).
  const std::string& name() const noexcept { return model_->getName(); }
  /// Where the text came from ('path' or the `where` given for a string), as the error messages say it.
  const std::string& source() const noexcept { return where_; }
  /// The root link of the tree.
  std::string root_link() const { return model_->getRoot() ? model_->getRoot()->name : std::string(); }
  /// True when the description has a link of this name.
  bool has_link(const std::string& link) const { return static_cast<bool>(model_->getLink(link)); }
  /// Every link name, sorted.
  std::vector<std::string> link_names() const;

  /// The chain from base_link to tip_link, with its joint names (as load_urdf: frames, units, limits, refusals).
  ChainXd chain(const std::string& base_link, const std::string& tip_link,
                const Pose<double>& tool_offset = Pose<double>::Identity()) const;
  /// The chain of one arm.
  ChainXd chain(const ArmLinks& arm) const { return chain(arm.base, arm.tip, arm.tool_offset); }

  /// from_T_to: the pose of `to_link`'s frame in `from_link`'s frame, across fixed joints only (both links hang on
  /// fixed joints from their common ancestor). Throws UrdfError naming a link that is missing, or the first moving
  /// joint on the path (a transform across moving joints depends on joint values: take a chain).
  Pose<double> fixed_transform(const std::string& from_link, const std::string& to_link) const;

  /// The master/slave pair of a cell: both chains, and the slave base O2_T_O1 = fixed_transform(master.base,
  /// slave.base) read from the description (paper notation: O2 the master base, O1 the slave base). The two arms
  /// may share links (a common torso) only through fixed joints. Throws UrdfError as chain() and fixed_transform()
  /// do, and for a slave chain of fewer than 6 joints.
  CooperativePair<double, Eigen::Dynamic, Eigen::Dynamic> pair(const ArmLinks& master, const ArmLinks& slave) const;

  /// The urdfdom model (for what coopkin does not expose: visuals, inertias).
  const urdf::ModelInterface& urdfdom() const noexcept { return *model_; }

 private:
  friend UrdfModel load_urdf_model_string(const std::string&, const std::string&);
  friend UrdfModel load_urdf_model(const std::string&);
  UrdfModel(urdf::ModelInterfaceSharedPtr model, std::string where)
      : model_(std::move(model)), where_(std::move(where)) {}
  urdf::ModelInterfaceSharedPtr model_;
  std::string where_;
};

/// Parse the URDF text `xml` once, as a whole (all checks of load_urdf_string before the tree is kept).
/// Frames: the file's link frames; UrdfModel::fixed_transform and pair() state theirs.
/// \param xml URDF text (UTF-8)
/// \param where how the messages name the text
/// \return the model
/// \throws UrdfError naming the element and the reason (the checks of load_urdf_string; chain errors come from
///         UrdfModel::chain)
COOPKIN_URDF_API UrdfModel load_urdf_model_string(const std::string& xml, const std::string& where = "URDF string");

/// Parse the URDF file at `path` once, as a whole (a robot or a cell with both arms). Frames: the file's link frames.
/// \param path file name
/// \return the model
/// \throws UrdfError for the file errors of load_urdf and everything load_urdf_model_string reports
COOPKIN_URDF_API UrdfModel load_urdf_model(const std::string& path);

#if !defined(COOPKIN_URDF_DECLARATIONS_ONLY)  // the definitions (inline, or the library's one copy)
COOPKIN_URDF_API ChainXd load_urdf_string(const std::string& xml, const std::string& base_link,
                                          const std::string& tip_link, const std::string& where,
                                          const Pose<double>& tool_offset) {
  return detail::load_urdf_text(xml, base_link, tip_link, where, "string", tool_offset);
}

COOPKIN_URDF_API ChainXd load_urdf(const std::string& path, const std::string& base_link, const std::string& tip_link,
                                   const Pose<double>& tool_offset) {
  const std::string where = "'" + path + "'";
  const std::string text = detail::urdf_read_file(path, where);
  return detail::load_urdf_text(text, base_link, tip_link, where, "file", tool_offset);
}

COOPKIN_URDF_API std::vector<std::string> UrdfModel::link_names() const {
  std::vector<std::string> out;
  for (const auto& kv : model_->links_) out.push_back(kv.first);
  std::sort(out.begin(), out.end());
  return out;
}

COOPKIN_URDF_API ChainXd UrdfModel::chain(const std::string& base_link, const std::string& tip_link,
                                          const Pose<double>& tool_offset) const {
  detail::urdf_check_tool_offset(tool_offset, where_);
  return detail::chain_from_urdf_model(*model_, base_link, tip_link, where_, tool_offset);
}

COOPKIN_URDF_API Pose<double> UrdfModel::fixed_transform(const std::string& from_link,
                                                         const std::string& to_link) const {
  return detail::urdf_fixed_transform(*model_, from_link, to_link, where_);
}

COOPKIN_URDF_API CooperativePair<double, Eigen::Dynamic, Eigen::Dynamic> UrdfModel::pair(const ArmLinks& master,
                                                                                         const ArmLinks& slave) const {
  const ChainXd m = chain(master), s = chain(slave);
  if (s.size() < 6)
    throw UrdfError(where_ + ": the slave chain from '" + slave.base + "' to '" + slave.tip + "' has " +
                    std::to_string(s.size()) + " moving joints; a slave needs at least 6");
  return CooperativePair<double, Eigen::Dynamic, Eigen::Dynamic>(m, s, fixed_transform(master.base, slave.base));
}

COOPKIN_URDF_API UrdfModel load_urdf_model_string(const std::string& xml, const std::string& where) {
  return UrdfModel(detail::urdf_parse_text(xml, where, "string"), where);
}

COOPKIN_URDF_API UrdfModel load_urdf_model(const std::string& path) {
  const std::string where = "'" + path + "'";
  return UrdfModel(detail::urdf_parse_text(detail::urdf_read_file(path, where), where, "file"), where);
}
#endif

/// Fixed-size copy of a run-time-sized chain (the noexcept overload `to_fixed<N>(chain, out)` is in
/// coopkin/fixed.hpp, which needs no urdfdom).
/// \param chain the chain, chain.size() == N
/// \return the same joint frames and tool, bit for bit
/// \throws UrdfError naming both counts when chain.size() != N
template <int N>
Chain<double, N> to_fixed(const ChainXd& chain) {
  Chain<double, N> out;
  if (!to_fixed<N>(chain, out))
    throw UrdfError("chain has " + std::to_string(chain.size()) + " moving joints, expected " + std::to_string(N));
  return out;
}

}  // namespace coopkin
