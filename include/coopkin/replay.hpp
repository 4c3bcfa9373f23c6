// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file replay.hpp
/// Recordings of a run for coopkin's viewer (docs/viewer.md): the cell's geometry once, then per frame both arms'
/// joint positions and speeds, the stage, the grasp, the misalignment and the limit flags. Recorder::record is
/// allocation-free and noexcept (the frames are preallocated); writing the file allocates and does I/O, after the
/// loop. Not part of coopkin.hpp (it uses the C standard library's files).
///
/// Frames: world = the master's base frame O2; the slave's base is the pair's O2_T_O1; the grasp is T2_T_T1 (the
/// slave tool in the master tool's frame, grasp.hpp). Units: m, rad, s.

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "chain.hpp"
#include "pair.hpp"

namespace coopkin {
namespace replay {

/// The format's version: the viewer refuses a recording of another major version with a message saying both.
inline constexpr int format_version = 1;
/// Where a viewer template takes the recording (once, inside its `<script id="coopkin-recording">` element).
inline constexpr const char* template_marker = "/*COOPKIN_RECORDING*/";

/// One arm as the viewer draws it: its base in the world frame, its joints (the chain's own: origin in the parent
/// joint frame, axis in the joint frame, limits), its tool, and a label per frame.
struct Arm {
  std::string name;                             ///< "master", "slave", or a robot's name
  Pose<double> base{Pose<double>::Identity()};  ///< world_T_base
  std::vector<Joint<double>> joints;            ///< as Chain::joints()
  std::vector<std::string> joint_names;         ///< one per joint (empty: j1, j2, ...)
  std::vector<std::string> frame_labels;        ///< label of each joint frame (e.g. its URDF child link)
  std::string base_label{"base"};               ///< label of the base frame
  std::string tool_label{"tool"};               ///< label of the tool frame
  Pose<double> tool{Pose<double>::Identity()};  ///< last joint frame -> tool frame
};

/// The arm of a chain (any scalar, any size), with its base at `world_T_base`: a copy in double.
/// \param name the arm's name ("master", "slave", or a robot's name)
/// \param chain the chain; its joints and tool are copied as it holds them
/// \param world_T_base the base in the recording's world frame (a cell's O2) [m]
/// \return the arm, with the joint names of a run-time-sized chain, else j1, j2, ...
template <typename Scalar, int N>
Arm arm_of(std::string name, const Chain<Scalar, N>& chain,
           const Pose<double>& world_T_base = Pose<double>::Identity()) {
  Arm a;
  a.name = std::move(name);
  a.base = world_T_base;
  const Chain<double, N> c = chain.template cast<double>();
  for (int i = 0; i < c.size(); ++i) {
    a.joints.push_back(c.joint(i));
    if constexpr (N == Eigen::Dynamic) {
      a.joint_names.push_back(c.joint_name(i).empty() ? "j" + std::to_string(i + 1) : c.joint_name(i));
    } else {
      a.joint_names.push_back("j" + std::to_string(i + 1));
    }
  }
  a.frame_labels = a.joint_names;
  a.tool = c.tool();
  return a;
}

/// A held part drawn in an arm's tool frame: a cylinder (size: radius, length, -) along the tool z axis, a
/// hexagonal prism (across-flats width, length, -) or a box (x, y, z).
struct Part {
  std::string name;                                ///< e.g. "bolt"
  std::string shape{"cylinder"};                   ///< "cylinder", "hexagon" or "box"
  int arm{0};                                      ///< index of the arm whose tool holds it
  Pose<double> in_tool{Pose<double>::Identity()};  ///< tool_T_part (the part's centre and axes)
  Vector3<double> size{0.01, 0.05, 0.0};           ///< [m], as the shape says
  std::string color{"#c8a040"};                    ///< CSS colour
};

/// What a frame carries besides the joints: every field may stay at its default (not shown).
struct Extras {
  int stage{-1};                                                       ///< index into Recording::stages, -1 none
  bool has_grasp{false};                                               ///< grasp is set
  Pose<double> grasp{Pose<double>::Identity()};                        ///< T2_T_T1, the grasp the solve held
  double misalignment{std::numeric_limits<double>::quiet_NaN()};       ///< measured [m]
  double true_misalignment{std::numeric_limits<double>::quiet_NaN()};  ///< the simulation's truth [m]
};

/// Bits of a joint's limit flag in a frame.
enum LimitFlag : int {
  position_limit = 1,  ///< q outside [lower, upper]
  speed_limit = 2,     ///< |qdot| above the speed limit
};

/// Result of writing a file: ok, or the reason (the file name and the C library's message).
struct WriteResult {
  bool ok{false};        ///< the whole file was written and closed
  std::string error;     ///< empty when ok: "<file>: <reason>"
  std::size_t bytes{0};  ///< bytes written
};

/// A recording under way: the arms and parts fixed at construction, then up to `capacity` frames.
class Recorder {
 public:
  /// One or two arms, room for `capacity` frames (allocated here, once).
  Recorder(std::vector<Arm> arms, std::size_t capacity) : arms_(std::move(arms)), capacity_(capacity) {
    stride_ = 2;                                                // t, stage
    for (const Arm& a : arms_) stride_ += 3 * a.joints.size();  // q, qdot, flags
    stride_ += 7 + 2;                                           // grasp (p, quaternion xyzw), misalignments
    for (const Arm& a : arms_) valid_ = valid_ && !a.joints.empty() && a.joints.size() <= 64;
    valid_ = valid_ && (arms_.size() == 1 || arms_.size() == 2) && capacity_ <= max_numbers / stride_;
    if (valid_) data_.assign(capacity_ * stride_, 0.0);
  }
  /// The pair's two arms: the master at the world origin (O2), the slave at O2_T_O1.
  template <typename Scalar, int NM, int NS>
  Recorder(const CooperativePair<Scalar, NM, NS>& pair, std::size_t capacity)
      : Recorder(
            {arm_of("master", pair.master()), arm_of("slave", pair.slave(), pair.slave_base().template cast<double>())},
            capacity) {}

  /// Most numbers a recorder holds (2^28 doubles, 2 GiB): a larger capacity leaves the recorder invalid.
  static constexpr std::size_t max_numbers = std::size_t(1) << 28;

  /// False when the arms cannot be recorded (none, more than two, an arm without joints or with more than 64) or
  /// the capacity times stride() passes max_numbers.
  bool valid() const noexcept { return valid_; }

  /// Title shown by the viewer.
  void set_title(std::string title) { title_ = std::move(title); }
  /// Stage names (Extras::stage indexes them).
  void set_stages(std::vector<std::string> stages) { stages_ = std::move(stages); }
  /// A held part.
  void add_part(Part p) { parts_.push_back(std::move(p)); }
  /// "replay" (a time line) or "pose" (the viewer shows one slider per joint instead).
  void set_mode(std::string mode) { mode_ = std::move(mode); }

  /// Record one frame at time t [s]: each arm's q and qdot (arms() order; qdot of size 0 reads as unknown), the
  /// extras. The limit flags come from the arms' limits. False, and nothing recorded (dropped() counts it), when
  /// the recorder is full or invalid, a vector has the wrong size, a joint position or t is not finite, or t is
  /// earlier than the last frame's. No heap, no exceptions (vectors, not expressions: a static_assert says so).
  template <typename Q0, typename D0>
  bool record(double t, const Eigen::MatrixBase<Q0>& q0, const Eigen::MatrixBase<D0>& qdot0,
              const Extras& x = {}) noexcept {
    static_assert(readable_in_place<Q0>() && readable_in_place<D0>(), "record() takes vectors: .eval() an expression");
    if (arms_.size() != 1) return drop();
    return record_impl(t, q0, qdot0, q0, qdot0, x);
  }
  /// Both arms: master (arm 0) and slave (arm 1).
  template <typename Q0, typename D0, typename Q1, typename D1>
  bool record(double t, const Eigen::MatrixBase<Q0>& q0, const Eigen::MatrixBase<D0>& qdot0,
              const Eigen::MatrixBase<Q1>& q1, const Eigen::MatrixBase<D1>& qdot1, const Extras& x = {}) noexcept {
    static_assert(
        readable_in_place<Q0>() && readable_in_place<D0>() && readable_in_place<Q1>() && readable_in_place<D1>(),
        "record() takes vectors: .eval() an expression");
    if (arms_.size() != 2) return drop();
    return record_impl(t, q0, qdot0, q1, qdot1, x);
  }

  const std::vector<Arm>& arms() const noexcept { return arms_; }  ///< the arms, master first
  std::size_t size() const noexcept { return frames_; }            ///< frames recorded
  std::size_t capacity() const noexcept { return capacity_; }      ///< frames it has room for
  std::size_t dropped() const noexcept { return dropped_; }        ///< record() calls refused
  /// Numbers per frame (docs/viewer.md, "Frames").
  std::size_t stride() const noexcept { return stride_; }

  /// The recording as JSON text (docs/viewer.md). Non-finite numbers are written as null.
  std::string json() const {
    std::string s;
    s.reserve(256 + frames_ * stride_ * 8);
    s += "{\"format\":\"coopkin-replay\",\"version\":";
    s += std::to_string(format_version);
    s += ",\"mode\":";
    str(s, mode_);
    s += ",\"title\":";
    str(s, title_);
    s += ",\"units\":{\"length\":\"m\",\"angle\":\"rad\",\"time\":\"s\"},\"arms\":[";
    for (std::size_t k = 0; k < arms_.size(); ++k) {
      const Arm& a = arms_[k];
      if (k) s += ',';
      s += "{\"name\":";
      str(s, a.name);
      s += ",\"base\":";
      pose(s, a.base);
      s += ",\"base_label\":";
      str(s, a.base_label);
      s += ",\"tool\":";
      pose(s, a.tool);
      s += ",\"tool_label\":";
      str(s, a.tool_label);
      s += ",\"joints\":[";
      for (std::size_t i = 0; i < a.joints.size(); ++i) {
        const Joint<double>& j = a.joints[i];
        if (i) s += ',';
        s += "{\"name\":";
        str(s, i < a.joint_names.size() ? a.joint_names[i] : "j" + std::to_string(i + 1));
        s += ",\"label\":";
        str(s, i < a.frame_labels.size() ? a.frame_labels[i] : std::string());
        s += j.type() == JointType::revolute ? ",\"type\":\"revolute\"" : ",\"type\":\"prismatic\"";
        s += ",\"origin\":";
        pose(s, j.origin());
        s += ",\"axis\":[";
        for (int c = 0; c < 3; ++c) num(s, j.axis()(c), 9, c > 0);
        s += "],\"lower\":";
        num(s, j.limits().lower, 9, false);
        s += ",\"upper\":";
        num(s, j.limits().upper, 9, false);
        s += ",\"velocity\":";
        num(s, j.limits().velocity, 9, false);
        s += '}';
      }
      s += "]}";
    }
    s += "],\"parts\":[";
    for (std::size_t k = 0; k < parts_.size(); ++k) {
      const Part& p = parts_[k];
      if (k) s += ',';
      s += "{\"name\":";
      str(s, p.name);
      s += ",\"shape\":";
      str(s, p.shape);
      s += ",\"arm\":" + std::to_string(p.arm) + ",\"in_tool\":";
      pose(s, p.in_tool);
      s += ",\"size\":[";
      for (int c = 0; c < 3; ++c) num(s, p.size(c), 9, c > 0);
      s += "],\"color\":";
      str(s, p.color);
      s += '}';
    }
    s += "],\"stages\":[";
    for (std::size_t k = 0; k < stages_.size(); ++k) {
      if (k) s += ',';
      str(s, stages_[k]);
    }
    s += "],\"stride\":" + std::to_string(stride_) + ",\"frame_count\":" + std::to_string(frames_) +
         ",\"dropped\":" + std::to_string(dropped_) + ",\"frames\":[";
    for (std::size_t f = 0; f < frames_; ++f) {
      const double* d = &data_[f * stride_];
      if (f) s += ',';
      s += '[';
      std::size_t i = 0;
      num(s, d[i++], 9, false);  // t
      num(s, d[i++], 0);         // stage
      for (const Arm& a : arms_) {
        const std::size_t n = a.joints.size();
        for (std::size_t j = 0; j < n; ++j) num(s, d[i++], 7);  // q
        for (std::size_t j = 0; j < n; ++j) num(s, d[i++], 4);  // qdot
        for (std::size_t j = 0; j < n; ++j) num(s, d[i++], 0);  // flags
      }
      for (int j = 0; j < 7; ++j) num(s, d[i++], 7);  // grasp
      num(s, d[i++], 4);
      num(s, d[i++], 4);
      s += ']';
    }
    s += "]}";
    return s;
  }

  /// Write json() to `path`.
  WriteResult write_json(const std::string& path) const { return write_file(path, json()); }

  /// Write a self-contained viewer page: the template at `template_path` (the built viewer, docs/viewer.md) with
  /// this recording in place of its marker.
  WriteResult write_html(const std::string& path, const std::string& template_path) const {
    WriteResult r;
    std::string page;
    if (!read_file(template_path, page, r.error)) return r;
    const std::size_t at = page.find(template_marker);
    if (at == std::string::npos || page.find(template_marker, at + 1) != std::string::npos) {
      r.error = template_path + ": not a coopkin viewer template (it must hold " + template_marker + " once)";
      return r;
    }
    page.replace(at, std::strlen(template_marker), json());
    return write_file(path, page);
  }

 private:
  bool drop() noexcept {
    ++dropped_;
    return false;
  }

  template <typename Q0, typename D0, typename Q1, typename D1>
  bool record_impl(double t, const Eigen::MatrixBase<Q0>& q0, const Eigen::MatrixBase<D0>& qdot0,
                   const Eigen::MatrixBase<Q1>& q1, const Eigen::MatrixBase<D1>& qdot1, const Extras& x) noexcept {
    if (!valid_ || frames_ >= capacity_ || !std::isfinite(t) || (frames_ > 0 && t < last_t_)) return drop();
    const auto n0 = static_cast<Eigen::Index>(arms_[0].joints.size());
    if (q0.size() != n0 || (qdot0.size() != 0 && qdot0.size() != n0)) return drop();
    if (arms_.size() == 2) {
      const auto n1 = static_cast<Eigen::Index>(arms_[1].joints.size());
      if (q1.size() != n1 || (qdot1.size() != 0 && qdot1.size() != n1)) return drop();
      if (!finite(q1)) return drop();
    }
    if (!finite(q0)) return drop();
    double* d = &data_[frames_ * stride_];
    std::size_t i = 0;
    d[i++] = t;
    d[i++] = x.stage;
    put_arm(arms_[0], q0, qdot0, d, i);
    if (arms_.size() == 2) put_arm(arms_[1], q1, qdot1, d, i);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    if (x.has_grasp) {
      const Eigen::Quaterniond qu(x.grasp.linear());
      const Vector3<double> p = x.grasp.translation();
      const double g[7] = {p.x(), p.y(), p.z(), qu.x(), qu.y(), qu.z(), qu.w()};
      for (double v : g) d[i++] = v;
    } else {
      for (int k = 0; k < 7; ++k) d[i++] = nan;
    }
    d[i++] = x.misalignment;
    d[i++] = x.true_misalignment;
    ++frames_;
    last_t_ = t;
    return true;
  }

  template <typename Q>
  static bool finite(const Eigen::MatrixBase<Q>& q) noexcept {
    for (Eigen::Index j = 0; j < q.size(); ++j)
      if (!std::isfinite(static_cast<double>(q(j)))) return false;
    return true;
  }
  /// record() reads its vectors in place: an expression (J * x) would be evaluated once per coefficient, on the
  /// heap; evaluate it into a vector first.
  template <typename Q>
  static constexpr bool readable_in_place() noexcept {
    return (int(Q::Flags) & Eigen::DirectAccessBit) != 0;
  }

  template <typename Q, typename D>
  static void put_arm(const Arm& a, const Eigen::MatrixBase<Q>& q, const Eigen::MatrixBase<D>& qdot, double* d,
                      std::size_t& i) noexcept {
    const Eigen::Index n = static_cast<Eigen::Index>(a.joints.size());
    const bool speeds = qdot.size() == n;
    for (Eigen::Index j = 0; j < n; ++j) d[i++] = static_cast<double>(q(j));
    for (Eigen::Index j = 0; j < n; ++j)
      d[i++] = speeds ? static_cast<double>(qdot(j)) : std::numeric_limits<double>::quiet_NaN();
    for (Eigen::Index j = 0; j < n; ++j) {
      const JointLimits<double>& l = a.joints[static_cast<std::size_t>(j)].limits();
      const double qj = static_cast<double>(q(j));
      int f = 0;
      if (!(qj >= l.lower && qj <= l.upper)) f |= position_limit;
      if (speeds && !(std::fabs(static_cast<double>(qdot(j))) <= l.velocity)) f |= speed_limit;
      d[i++] = f;
    }
  }

  /// v with `digits` significant digits (printf's %.*g), or an integer when digits is 0 (%.0f); null when not
  /// finite. std::to_chars: the C locale's digits whatever locale the program set.
  static void num(std::string& s, double v, int digits, bool comma = true) {
    if (comma) s += ',';
    if (!std::isfinite(v)) {
      s += "null";
      return;
    }
    char b[400];  // %.0f of 1e308 has 309 digits
    const std::to_chars_result r = digits > 0 ? std::to_chars(b, b + sizeof b, v, std::chars_format::general, digits)
                                              : std::to_chars(b, b + sizeof b, v, std::chars_format::fixed, 0);
    s.append(b, r.ptr);
  }
  static void str(std::string& s, const std::string& v) {
    s += '"';
    for (unsigned char c : v) {
      if (c == '"' || c == '\\') {
        s += '\\';
        s += static_cast<char>(c);
      } else if (c < 0x20 || c == '<' || c == '>' || c == '&') {  // safe inside an HTML <script> element
        char b[8];
        std::snprintf(b, sizeof b, "\\u%04x", c);
        s += b;
      } else {
        s += static_cast<char>(c);
      }
    }
    s += '"';
  }
  static void pose(std::string& s, const Pose<double>& T) {
    s += "{\"R\":[";
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) num(s, T.linear()(r, c), 12, r + c > 0);
    s += "],\"p\":[";
    for (int c = 0; c < 3; ++c) num(s, T.translation()(c), 12, c > 0);
    s += "]}";
  }
  static bool read_file(const std::string& path, std::string& out, std::string& error) {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) {
      error = path + ": " + std::strerror(errno);
      return false;
    }
    char b[65536];
    std::size_t n;
    while ((n = std::fread(b, 1, sizeof b, f)) > 0) out.append(b, n);
    const bool bad = std::ferror(f) != 0;
    std::fclose(f);
    if (bad) error = path + ": read error";
    return !bad;
  }
  static WriteResult write_file(const std::string& path, const std::string& text) {
    WriteResult r;
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) {
      r.error = path + ": " + std::strerror(errno);
      return r;
    }
    const std::size_t n = std::fwrite(text.data(), 1, text.size(), f);
    const bool flushed = std::fflush(f) == 0;
    const bool closed = std::fclose(f) == 0;
    if (n != text.size() || !flushed || !closed) {
      r.error = path + ": " + std::strerror(errno);
      return r;
    }
    r.ok = true;
    r.bytes = n;
    return r;
  }

  std::vector<Arm> arms_;
  std::vector<Part> parts_;
  std::vector<std::string> stages_;
  std::string title_, mode_{"replay"};
  std::size_t capacity_{0}, stride_{0}, frames_{0}, dropped_{0};
  double last_t_{0};
  std::vector<double> data_;
  bool valid_{true};
};

}  // namespace replay
}  // namespace coopkin
