// SPDX-License-Identifier: BSD-3-Clause
// bolt_nut: the paper's five-stage bolt-and-nut assembly (Section 4), end to end, in simulation, through the
// tri-layered controller of Section 3:
//   cooperation layer  - master plan; slave solved from it every tick (slave_rates: velocity and acceleration with
//                        residual feedback), the Stage-4 screw coupling (eq 18)
//   servo layer        - 12 simulated PowerCube modules on one simulated CAN bus, one FSTEP_ACK command and one
//                        reply per module per control period, under their speed and acceleration limits
//   adjustment layer   - a simulated Optotrak (0.1 mm RMS, marker bodies on both tools, the paper's marker at
//                        (33, -34, -4) mm), registered to the robot base by the program, and RMRC steps on the master
// The "real" arms differ from the controller's nominal model (link lengths, joint zero offsets, slave base pose),
// seeded, so the open-loop bolt/nut misalignment is a few millimetres as in the paper.
// Run with --help for the flags. Exit status 0 only when the assembly completes within the clearance.
#include <algorithm>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "coopkin/coopkin.hpp"
#include "../svg_plot.hpp"
#include "../adapters/sim_optotrak.hpp"
#include "../adapters/sim_powercube.hpp"

using namespace coopkin;
namespace pc = coopkin::adapters::powercube;
namespace ot = coopkin::adapters::optotrak;
using Vec3 = Eigen::Vector3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Q = Eigen::Matrix<double, 6, 1>;
using Pose3 = Pose<double>;

namespace {

// ---- options -------------------------------------------------------------------------------------------------------
struct Options {
  unsigned seed = 1;
  double noise_mm = 0.1;       // Optotrak 3D RMS noise per marker
  double dropout = 0.0;        // probability that a marker is missing in a tracker frame
  double pitch_mm = 2.0;       // thread pitch
  double feed_speed_mm = 1.0;  // Stage-4 feed speed [mm/s]
  double feed_mm = 10.0;       // Stage-4 feed distance (bolt length 44 mm; 5 turns at 2 mm)
  double clearance_mm = 0.6;   // eq 20
  double target_mm = 0.1;      // Stage-3 adjustment target
  double period_ms = 10.0;     // control period
  double ramp_s = 0.5;         // Stage-4 speed ramps (0 = the paper's velocity steps)
  double error_scale = 1.0;    // scale of the real arms' kinematic errors
  bool adjust = true;          // run Stage 3
  int max_rmrc = 15;
  std::string csv, svg;
};

/// The longest stage the program simulates [s] (stage 4's feed time is bounded by it; every tick count is checked
/// against it), and so the most ticks any stage may have: kMaxStageSeconds / period (600,000 at 1 ms).
constexpr double kMaxStageSeconds = 600.0;

/// The valid range of a numeric flag: [lo, hi], or (lo, hi] when lo_open.
struct Range {
  double lo, hi;
  bool lo_open;
  const char* unit;
};
constexpr Range kNoise{0, 10, false, "mm"}, kDropout{0, 0.9, false, ""}, kPitch{0.1, 10, false, "mm"},
    kFeedSpeed{0.01, 100, false, "mm/s"}, kFeed{0.1, 40, false, "mm"}, kClearance{0, 10, true, "mm"},
    kTarget{0, 10, true, "mm"}, kPeriod{1, 30, false, "ms"}, kRamp{0, 60, false, "s"},
    kErrorScale{0, 10, false, ""};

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
      {"--period MS", "control period", range_text(kPeriod), "10"},
      {"--ramp S", "Stage-4 speed ramp time, 0 = velocity steps", range_text(kRamp), "0.5"},
      {"--error-scale X", "scale of the real arms' kinematic errors", range_text(kErrorScale), "1"},
  };
  std::printf("bolt_nut: the paper's bolt-nut assembly by two cooperating PowerCube arms, simulated.\n\n");
  for (const Row& r : rows)
    std::printf("  %-17s %-48s %-24s (default %s)\n", r.flag, r.what, r.range.c_str(), r.def);
  std::printf(
      "  --no-adjust       skip Stage 3 (the open-loop misalignment then jams the feed)\n"
      "  --csv FILE        write every tick (time, stage, joints, tool positions, misalignment, residual)\n"
      "  --svg DIR         write fig6_master.svg, fig7_slave.svg, rmrc.svg into DIR\n"
      "  --help            this text\n\n"
      "The feed time, feed / feed-speed + 2 ramp, must not exceed %.0f s (the longest stage the program runs).\n"
      "Exit status: 0 assembled; 2 a usage error; 3 not assembled (a jam, too few valid marker frames, a failed\n"
      "stage 3-5); 1 any other failure (registration, stages 1-2, an output file or stdout that cannot be written).\n",
      kMaxStageSeconds);
}

[[noreturn]] void usage_error(const std::string& message) {
  std::fprintf(stderr, "bolt_nut: %s (see --help)\n", message.c_str());
  std::exit(2);
}

bool parse(int argc, char** argv, Options& o) {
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
    } else if (a == "--noise") o.noise_mm = num("--noise", kNoise);
    else if (a == "--dropout") o.dropout = num("--dropout", kDropout);
    else if (a == "--pitch") o.pitch_mm = num("--pitch", kPitch);
    else if (a == "--feed-speed") o.feed_speed_mm = num("--feed-speed", kFeedSpeed);
    else if (a == "--feed") o.feed_mm = num("--feed", kFeed);
    else if (a == "--clearance") o.clearance_mm = num("--clearance", kClearance);
    else if (a == "--target") o.target_mm = num("--target", kTarget);
    else if (a == "--period") o.period_ms = num("--period", kPeriod);
    else if (a == "--ramp") o.ramp_s = num("--ramp", kRamp);
    else if (a == "--error-scale") o.error_scale = num("--error-scale", kErrorScale);
    else if (a == "--no-adjust") o.adjust = false;
    else if (a == "--csv") o.csv = next("--csv");
    else if (a == "--svg") o.svg = next("--svg");
    else {
      std::fprintf(stderr, "bolt_nut: unknown option '%s' (see --help)\n", a.c_str());
      return false;
    }
  }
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

std::string fmt(const char* f, double a) {
  char b[128];
  std::snprintf(b, sizeof b, f, a);
  return b;
}

/// ", misalignment X mm" for a measured misalignment [m], ", misalignment not measured (markers missing)" for NaN.
std::string misalignment_text(double m) {
  return std::isfinite(m) ? fmt(", misalignment %.2f mm", 1e3 * m) : ", misalignment not measured (markers missing)";
}

/// Ticks of a stage of T seconds at period dt: ceil(T / dt - 1e-9), or -1 when T is not finite, negative, or longer
/// than kMaxStageSeconds (no float -> int conversion of an out-of-range value).
int checked_ticks(double T, double dt) {
  if (!(T >= 0) || !(T <= kMaxStageSeconds) || !(dt > 0)) return -1;
  const double n = std::ceil(T / dt - 1e-9);
  if (!(n >= 0) || !(n <= kMaxStageSeconds / dt + 1)) return -1;
  return static_cast<int>(n);
}

// ---- the real (perturbed) arms -----------------------------------------------------------------------------------
struct RealArm {
  Chain<double, 6> chain;
  Q zero_offset = Q::Zero();
  Pose3 fk(const Q& q) const { return forward_kinematics(chain, Q(q + zero_offset)); }
};

RealArm perturbed_arm(const Chain<double, 6>& nominal, std::mt19937& rng, double scale) {
  std::normal_distribution<double> len(0.0, 2.0e-3 * scale);    // 2 mm per link length
  std::normal_distribution<double> zero(0.0, 0.3 * M_PI / 180 * scale);  // 0.3 deg per joint zero
  auto js = nominal.joints();
  for (int i : {2, 3}) {
    Pose3 o = js[static_cast<std::size_t>(i)].origin();
    o.translation().y() += len(rng);
    js[static_cast<std::size_t>(i)] = Joint<double>::revolute(o, js[static_cast<std::size_t>(i)].axis(),
                                                              js[static_cast<std::size_t>(i)].limits());
  }
  Pose3 tool = nominal.tool();
  tool.translation().y() += len(rng);
  RealArm r{Chain<double, 6>(js, tool)};
  for (int i = 0; i < 6; ++i) r.zero_offset(i) = zero(rng);
  return r;
}

// ---- marker bodies on the tools (tool frame, metres): marker 0 is the paper's (33, -34, -4) mm ----------------------
Eigen::Matrix<double, 3, 4> marker_body() {
  Eigen::Matrix<double, 3, 4> m;
  m.col(0) = Vec3(0.033, -0.034, -0.004);
  m.col(1) = Vec3(-0.035, -0.030, -0.010);
  m.col(2) = Vec3(0.030, 0.036, -0.012);
  m.col(3) = Vec3(-0.028, 0.033, 0.020);
  return m;
}

// ---- helpers ---------------------------------------------------------------------------------------------------------
double quintic(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10 - 15 * s + 6 * s * s);
}
double quintic_d(double s, double T) {
  if (s <= 0 || s >= 1) return 0;
  return 30 * s * s * (1 - s) * (1 - s) / T;
}
double quintic_dd(double s, double T) {
  if (s <= 0 || s >= 1) return 0;
  return 60 * s * (1 - s) * (1 - 2 * s) / (T * T);
}

/// Tool pose with the bolt/nut axis (tool z) along `dir` and tool x along base x.
Pose3 facing(const Vec3& p, double dir) {
  Pose3 T = Pose3::Identity();
  T.linear().col(0) = Vec3(dir, 0, 0);
  T.linear().col(2) = Vec3(0, dir, 0);
  T.linear().col(1) = T.linear().col(2).cross(T.linear().col(0));
  T.translation() = p;
  return T;
}

/// Link segments of an arm (shoulder-elbow, elbow-wrist, wrist-tool) in the reference frame.
void segments(const Chain<double, 6>& arm, const Pose3& base, const Q& q, Vec3 pts[4]) {
  pts[0] = base.translation();
  // elbow = after joint 3's origin, wrist = joint 4's origin
  Pose3 acc = base;
  for (int i = 0; i < 6; ++i) {
    acc = acc * arm.joint(i).origin();
    if (i == 2) pts[1] = acc.translation();
    if (i == 3) pts[2] = acc.translation();
    acc = acc * Eigen::AngleAxisd(q(i), arm.joint(i).axis());
  }
  pts[3] = (acc * arm.tool()).translation();
}

double segment_distance(const Vec3& p1, const Vec3& q1, const Vec3& p2, const Vec3& q2) {
  const Vec3 d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.dot(d1), e = d2.dot(d2), f = d2.dot(r);
  double s, t;
  if (a <= 1e-12 && e <= 1e-12) return r.norm();
  if (a <= 1e-12) {
    s = 0;
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= 1e-12) {
      t = 0;
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), den = a * e - b * b;
      s = den > 1e-12 ? std::clamp((b * f - c * e) / den, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p1 + d1 * s) - (p2 + d2 * t)).norm();
}

double arm_distance(const CooperativePair<double, 6, 6>& cell, const Q& qm, const Q& qs) {
  Vec3 a[4], b[4];
  segments(cell.master(), Pose3::Identity(), qm, a);
  segments(cell.slave(), cell.slave_base(), qs, b);
  double d = 1e9;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) d = std::min(d, segment_distance(a[i], a[i + 1], b[j], b[j + 1]));
  return d;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

/// The paper's cell, except that the slave's wrist roll (j6, which spins the nut) turns without limit: 5 turns
/// (the paper's 10 mm at 2 mm pitch) or even its quoted 3 exceed any PowerCube roll range (+-266 deg B21,
/// +-420 deg PW070 = 1.5 and 2.3 turns), so the paper's nut wrist must have been continuous or regripped.
CooperativePair<double, 6, 6> cell_with_continuous_nut_wrist() {
  const auto c = models::powercube_cell<double>();
  auto js = c.slave().joints();
  JointLimits<double> l = js[5].limits();
  l.lower = -std::numeric_limits<double>::infinity();
  l.upper = std::numeric_limits<double>::infinity();
  js[5] = Joint<double>::revolute(js[5].origin(), js[5].axis(), l);
  return CooperativePair<double, 6, 6>(c.master(), Chain<double, 6>(js, c.slave().tool()), c.slave_base());
}

// ---- the simulated cell ---------------------------------------------------------------------------------------------
struct Tick {
  double t;
  int stage;
  Q qm, qs;
  Vec3 master_marker, slave_marker;  // Optotrak, registered into the base frame [m]
  double misalignment;               // measured [m]
  double true_misalignment;          // from the real arms [m]
  double residual;                   // closed-chain residual of the commanded joints (nominal model) [m or rad]
};

class Cell {
 public:
  Cell(const Options& o)
      : o_(o), dt_(o.period_ms * 1e-3), nominal_(cell_with_continuous_nut_wrist()), ctrl_(nominal_), rng_(o.seed) {
    real_m_ = perturbed_arm(nominal_.master(), rng_, o.error_scale);
    real_s_ = perturbed_arm(nominal_.slave(), rng_, o.error_scale);
    std::normal_distribution<double> bp(0.0, 2.0e-3 * o.error_scale), br(0.0, 0.2 * M_PI / 180 * o.error_scale);
    real_base_ = nominal_.slave_base();
    real_base_.translation() += Vec3(bp(rng_), bp(rng_), bp(rng_));
    real_base_.linear() = (Eigen::AngleAxisd(br(rng_), Vec3::UnitX()) * Eigen::AngleAxisd(br(rng_), Vec3::UnitY()) *
                           Eigen::AngleAxisd(br(rng_), Vec3::UnitZ()))
                              .toRotationMatrix() *
                          real_base_.linear();
    // Modules 1-6 master, 7-12 slave, starting at home.
    home_ << 0.0, M_PI / 2, -2.0, 0.0, 1.8, 0.0;
    for (int arm = 0; arm < 2; ++arm)
      for (int i = 0; i < 6; ++i) {
        const auto& l = (arm == 0 ? nominal_.master() : nominal_.slave()).joint(i).limits();
        const float lo = std::isfinite(l.lower) ? float(l.lower) : -1e6f, hi = std::isfinite(l.upper) ? float(l.upper) : 1e6f;
        bus_.add(pc::SimulatedModule(1 + 6 * arm + i, lo, hi, float(l.velocity), float(l.acceleration), float(home_(i))));
      }
    for (int id = 1; id <= 12; ++id) {
      bus_.send(pc::encode_command(id, pc::Command::home));
      drain();
    }
    cmd_m_ = cmd_s_ = home_;
    act_m_ = act_s_ = home_;
    // The tracker: somewhere in the room, not in the robot's frame.
    ot::SimulatorOptions so;
    so.noise_rms = o.noise_mm * 1e-3;
    so.dropout = o.dropout;
    so.frame_rate = 100.0;
    so.latency = 0.005;
    so.seed = o.seed * 7919u + 1u;
    so.camera_T_world = Eigen::Translation3d(0.35, -2.1, 0.9) * Eigen::AngleAxisd(0.3, Vec3::UnitZ()) *
                        Eigen::AngleAxisd(-0.2, Vec3::UnitX());
    tracker_ = std::make_unique<ot::SimulatedOptotrak>(
        [this](double, std::array<Vec3, ot::kMaxMarkers>& out) {
          const Pose3 Tm = real_m_.fk(act_m_), Ts = real_base_ * real_s_.fk(act_s_);
          const auto body = marker_body();
          for (int i = 0; i < 4; ++i) {
            out[static_cast<std::size_t>(i)] = Tm * Vec3(body.col(i));
            out[static_cast<std::size_t>(4 + i)] = Ts * Vec3(body.col(i));
          }
          return 8;
        },
        so);
  }

  const Options& options() const { return o_; }
  double dt() const { return dt_; }
  double time() const { return t_; }
  const CooperativePair<double, 6, 6>& ctrl() const { return ctrl_; }
  const Q& home() const { return home_; }
  Q cmd_m() const { return cmd_m_; }
  Q cmd_s() const { return cmd_s_; }

  /// Register the tracker to the master base: touch 8 poses with the master marker (servo settles at each).
  double register_tracker_frame() {
    const Q offsets[8] = {(Q() << 0.3, -0.2, 0.2, 0.3, -0.3, 0.5).finished(), (Q() << -0.4, 0.1, -0.1, -0.5, 0.2, -0.4).finished(),
                          (Q() << 0.1, 0.3, 0.2, 0.2, -0.5, 0.1).finished(),  (Q() << -0.2, -0.3, 0.1, -0.3, 0.1, 0.6).finished(),
                          (Q() << 0.5, 0.0, -0.2, 0.4, 0.3, -0.2).finished(), (Q() << -0.5, 0.2, 0.2, 0.1, -0.2, 0.3).finished(),
                          (Q() << 0.2, -0.1, -0.2, -0.2, 0.4, -0.6).finished(), (Q() << 0.0, 0.25, 0.05, 0.6, -0.1, 0.2).finished()};
    Eigen::Matrix<double, 3, 8> tr, base;
    std::uint32_t seen = 0;  // poses where marker 0 was visible in enough frames
    for (int k = 0; k < 8; ++k) {
      Q q = home_ + offsets[k];
      for (int i = 0; i < 6; ++i) {
        const auto& l = nominal_.master().joint(i).limits();
        q(i) = std::clamp(q(i), l.lower + 0.1, l.upper - 0.1);
      }
      move_joints(q, cmd_s_, 1.0, 0, false);
      settle(0.3);
      const auto f = average_frame(20);
      tr.col(k) = f.positions[0];
      if (f.has(0)) seen |= 1u << k;
      base.col(k) = forward_kinematics(nominal_.master(), q) * Vec3(marker_body().col(0));
    }
    move_joints(home_, cmd_s_, 1.0, 0, false);
    const auto fit = register_tracker<double, 8>(tr, base, seen);
    base_T_tracker_ = fit.pose;
    return fit.ok() ? fit.rms_error : -1.0;
  }

  /// Measured tool poses (bolt = master, nut = slave) in the registered base frame, averaged over n frames (each
  /// marker over the frames in which it was visible; see average_frame). False when a tool has fewer than 3 markers
  /// visible in enough frames.
  bool measure(Pose3& bolt, Pose3& nut, int n = 1) {
    const auto f = average_frame(n);
    Eigen::Matrix<double, 3, 4> mb, ms;
    std::uint32_t vb = 0, vs = 0;
    for (int i = 0; i < 4; ++i) {
      mb.col(i) = base_T_tracker_ * f.positions[static_cast<std::size_t>(i)];
      ms.col(i) = base_T_tracker_ * f.positions[static_cast<std::size_t>(4 + i)];
      if (f.has(i)) vb |= 1u << i;
      if (f.has(4 + i)) vs |= 1u << i;
    }
    const auto fb = body_pose_from_markers<double, 4>(marker_body(), mb, vb);
    const auto fs = body_pose_from_markers<double, 4>(marker_body(), ms, vs);
    if (!fb.ok() || !fs.ok()) return false;
    bolt = fb.pose;
    nut = fs.pose;
    last_marker_m_ = mb.col(0);
    last_marker_s_ = ms.col(0);
    return true;
  }
  double true_misalignment() const {
    return axis_misalignment(real_m_.fk(act_m_), Pose3(real_base_ * real_s_.fk(act_s_))).offset;
  }

  /// Servo layer: one control period. Sends one FSTEP_ACK per module, reads one reply each, advances the modules.
  void servo(const Q& qm, const Q& qs) {
    cmd_m_ = qm;
    cmd_s_ = qs;
    const auto ms = static_cast<std::uint16_t>(std::lround(o_.period_ms));
    for (int i = 0; i < 6; ++i) {
      bus_.send(pc::encode_fstep(1 + i, float(qm(i)), ms));
      bus_.send(pc::encode_fstep(7 + i, float(qs(i)), ms));
    }
    const int substeps = 10;
    for (int k = 0; k < substeps; ++k) bus_.step(float(dt_ / substeps));
    pc::CanFrame f;
    while (bus_.receive(f)) {
      pc::MotionAck ack;
      const int id = pc::reply_module(f);
      if (id >= 1 && id <= 12 && pc::decode_motion_ack(f, id, pc::Motion::fstep_ack, ack) == pc::DecodeError::none)
        ++acks_;
    }
    for (int i = 0; i < 6; ++i) {
      act_m_(i) = bus_.module(1 + i)->position();
      act_s_(i) = bus_.module(7 + i)->position();
      peak_v_m_(i) = std::max(peak_v_m_(i), double(std::fabs(bus_.module(1 + i)->velocity())));
      peak_v_s_(i) = std::max(peak_v_s_(i), double(std::fabs(bus_.module(7 + i)->velocity())));
      if (bus_.module(1 + i)->state() & pc::state_error) module_errors_ |= 1u << i;
      if (bus_.module(7 + i)->state() & pc::state_error) module_errors_ |= 1u << (6 + i);
    }
    for (int i = 0; i < 6; ++i) {
      const auto& lm = nominal_.master().joint(i).limits();
      const auto& ls = nominal_.slave().joint(i).limits();
      margin_m_ = std::min(margin_m_, std::min(qm(i) - lm.lower, lm.upper - qm(i)));
      margin_s_ = std::min(margin_s_, std::min(qs(i) - ls.lower, ls.upper - qs(i)));
    }
    t_ += dt_;
  }

  void record(int stage, const Grasp<double>* grasp) {
    Tick k;
    k.t = t_;
    k.stage = stage;
    k.qm = cmd_m_;
    k.qs = cmd_s_;
    Pose3 b, n;
    if (measure(b, n)) {
      k.master_marker = last_marker_m_;
      k.slave_marker = last_marker_s_;
      k.misalignment = axis_misalignment(b, n).offset;
    } else {
      k.master_marker = k.slave_marker = Vec3::Constant(std::nan(""));
      k.misalignment = std::nan("");
    }
    k.true_misalignment = true_misalignment();
    k.residual = grasp ? constraint_residual(ctrl_, cmd_m_, cmd_s_, *grasp).norm() : std::nan("");
    ticks_.push_back(k);
  }

  /// Joint-space move of both arms (quintic), `stage` for the record; returns the smallest arm distance seen.
  double move_joints(const Q& qm_goal, const Q& qs_goal, double T, int stage, bool rec = true) {
    const Q qm0 = cmd_m_, qs0 = cmd_s_;
    // Stretch the move so that the quintic's peak speed (1.875 d / T) and acceleration (5.774 d / T^2) stay
    // within 80 % of every joint's limits.
    for (int i = 0; i < 6; ++i) {
      const auto& l = nominal_.master().joint(i).limits();
      for (double d : {std::fabs(qm_goal(i) - qm0(i)), std::fabs(qs_goal(i) - qs0(i))}) {
        T = std::max(T, 1.875 * d / (0.8 * l.velocity));
        T = std::max(T, std::sqrt(5.774 * d / (0.8 * l.acceleration)));
      }
    }
    double dmin = 1e9;
    const int ticks = checked_ticks(T, dt_), n = std::max(1, ticks);
    if (ticks < 0) {
      fail(fmt("a joint move of %.0f s is longer than the longest stage", T) + fmt(" (%.0f s)", kMaxStageSeconds));
      return dmin;
    }
    for (int k = 1; k <= n; ++k) {
      const double s = quintic(double(k) / n);
      const Q qm = qm0 + s * (qm_goal - qm0), qs = qs0 + s * (qs_goal - qs0);
      servo(qm, qs);
      dmin = std::min(dmin, arm_distance(ctrl_, qm, qs));
      if (rec) record(stage, nullptr);
    }
    return dmin;
  }
  void settle(double T) {
    const int n = checked_ticks(T, dt_);
    if (n < 0) fail(fmt("a settle of %.0f s is longer than the longest stage", T));
    for (int k = 0; k < n; ++k) servo(cmd_m_, cmd_s_);
  }

  /// What the cooperation layer's solve said this tick: the numerical status and the limits it flagged.
  struct SolveReport {
    Status status{Status::ok};
    Limit limits{Limit::none};  ///< kinds flagged (speed, acceleration, position within the look-ahead)
    int joint{-1};              ///< first flagged slave joint (0-based), -1 when none
    bool ok() const { return usable(status) && limits == Limit::none; }
    std::string text() const {
      std::string t = to_string(status);
      if (joint >= 0) t += std::string(", ") + to_string(limits) + " limit flagged on slave joint " + std::to_string(joint + 1);
      return t;
    }
  };
  /// The cooperation layer for one tick: the master at q_m(t) with qdot, qddot (planned), the slave from eqs 11-13
  /// with residual feedback (slave_rates). Returns the measured solve time [s].
  double cooperate(const Q& qm, const Q& qdm, const Q& qddm, const Grasp<double>& g, Q& qs, Q& qds, SolveReport& st) {
    const auto t0 = std::chrono::steady_clock::now();
    CooperationOptions<double> co;
    co.pose_gain = 20.0;
    co.accel_stiffness = 100.0;
    co.accel_damping = 20.0;
    // One call per tick: qdot (eq 11) and qddot (eqs 12-13) from one factorisation of the slave Jacobian.
    const auto r = slave_rates(ctrl_, ArmState<double, 6>(qm, qdm, qddm), ArmState<double, 6>(qs, qds), g, co);
    const auto t1 = std::chrono::steady_clock::now();
    st.status = r.status;
    st.joint = r.limits.first();
    st.limits = st.joint < 0 ? Limit::none : r.limits[st.joint];
    if (r.ok()) {
      qs += r.qdot * dt_ + 0.5 * r.qddot * dt_ * dt_;
      qds = r.qdot + r.qddot * dt_;
    }
    return std::chrono::duration<double>(t1 - t0).count();
  }

  void set_ctrl_base(const Pose3& b) { ctrl_ = CooperativePair<double, 6, 6>(nominal_.master(), nominal_.slave(), b); }
  const std::vector<Tick>& ticks() const { return ticks_; }
  Q peak_v_m() const { return peak_v_m_; }
  Q peak_v_s() const { return peak_v_s_; }
  double margin_m() const { return margin_m_; }
  double margin_s() const { return margin_s_; }
  long frames() const { return bus_.frames_sent() + bus_.frames_received(); }
  std::uint32_t module_errors() const { return module_errors_; }
  /// CAN frames the bus refused (an encoder's refusal) or the modules rejected as malformed: none in a correct run.
  long refused_frames() const { return bus_.refused() + bus_.rejected_frames(); }
  /// The first failure of a move or settle (a tick count beyond the longest stage), empty if none.
  const std::string& error() const { return error_; }

 private:
  /// The average of n tracker frames while the arms hold: each marker over the frames in which it was visible
  /// (a missing marker's NaN is never averaged in). A marker counts as visible in the result only when it was
  /// visible in at least half of the n frames (rounded up); otherwise its bit is clear and its position NaN.
  ot::MarkerFrame average_frame(int n) {
    ot::MarkerFrame acc;
    std::array<int, ot::kMaxMarkers> cnt{};
    ot::MarkerFrame f;
    for (int k = 0; k < n; ++k) {
      if (k > 0) servo(cmd_m_, cmd_s_);  // frames arrive at 100 Hz while the arms hold
      if (!tracker_->latest(t_, f)) continue;
      acc.count = f.count;
      for (int i = 0; i < f.count; ++i) {
        if (!f.has(i)) continue;
        if (cnt[static_cast<std::size_t>(i)] == 0) acc.positions[static_cast<std::size_t>(i)].setZero();
        acc.positions[static_cast<std::size_t>(i)] += f.positions[static_cast<std::size_t>(i)];
        ++cnt[static_cast<std::size_t>(i)];
      }
    }
    const int need = std::max(1, (n + 1) / 2);
    for (int i = 0; i < acc.count; ++i) {
      if (cnt[static_cast<std::size_t>(i)] >= need) {
        acc.positions[static_cast<std::size_t>(i)] /= cnt[static_cast<std::size_t>(i)];
        acc.valid |= 1u << i;
      } else {
        acc.positions[static_cast<std::size_t>(i)].setConstant(std::nan(""));
      }
    }
    return acc;
  }
  void fail(const std::string& e) {
    if (error_.empty()) error_ = e;
  }
  void drain() {
    pc::CanFrame f;
    while (bus_.receive(f)) {
    }
  }

  Options o_;
  double dt_, t_ = 0;
  CooperativePair<double, 6, 6> nominal_, ctrl_;
  std::mt19937 rng_;
  RealArm real_m_, real_s_;
  Pose3 real_base_;
  Q home_, cmd_m_, cmd_s_, act_m_, act_s_;
  Q peak_v_m_ = Q::Zero(), peak_v_s_ = Q::Zero();
  double margin_m_ = 1e9, margin_s_ = 1e9;
  pc::SimulatedBus bus_;
  long acks_ = 0;
  std::uint32_t module_errors_ = 0;
  std::unique_ptr<ot::SimulatedOptotrak> tracker_;
  Pose3 base_T_tracker_ = Pose3::Identity();
  Vec3 last_marker_m_ = Vec3::Zero(), last_marker_s_ = Vec3::Zero();
  std::vector<Tick> ticks_;
  std::string error_;
};

struct StageInfo {
  const char* name;
  double t0, t1;
  double max_residual = 0;
  double max_misalignment = 0;
};

void progress(int stage, const char* name, double t0, double t1, const std::string& extra) {
  std::printf("stage %d  %-22s t = %6.2f .. %6.2f s  %s\n", stage, name, t0, t1, extra.c_str());
  std::fflush(stdout);
}


}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (!parse(argc, argv, o)) return 2;
  Cell cell(o);
  const double dt = cell.dt();
  std::vector<double> solve_times;
  std::vector<StageInfo> stages;
  std::vector<double> rmrc_history;
  bool failed = false;
  std::string failure;

  std::printf("coopkin bolt_nut: seed %u, control period %.0f ms, Optotrak noise %.2f mm RMS, pitch %.2f mm, "
              "feed %.2f mm at %.2f mm/s, clearance %.2f mm\n",
              o.seed, o.period_ms, o.noise_mm, o.pitch_mm, o.feed_mm, o.feed_speed_mm, o.clearance_mm);
  const double reg_rms = cell.register_tracker_frame();
  if (reg_rms < 0) {
    std::printf("registration failed: the marker was visible in half of the frames at fewer than 3 of the 8 poses, "
                "or they were collinear\n");
    return 1;
  }
  std::printf("tracker registered to the master base from 8 marker positions: RMS fit error %.3f mm\n", 1e3 * reg_rms);

  // ---- Stage 1: master to (100, 300, 450) mm, slave 400 mm away along y, facing it ---------------------------------
  const double t_s1 = cell.time();
  const auto& arm = cell.ctrl().master();
  const Pose3 bolt_start = facing(Vec3(0.100, 0.300, 0.450), 1.0);
  const auto ikm = models::powercube_ik_nearest(arm, bolt_start, cell.home());
  Grasp<double> g;
  g.r = Vec3(0, 0, 0.400);
  const Pose3 nut_start = slave_target(cell.ctrl(), ikm.q, g);
  const auto iks = models::powercube_ik_nearest(cell.ctrl().slave(), nut_start, cell.home());
  if (!ikm.ok() || !iks.ok()) {
    std::printf("stage 1: no in-limit IK solution (master %s, slave %s)\n", to_string(ikm.status), to_string(iks.status));
    return 1;
  }
  const double dmin1 = cell.move_joints(ikm.q, iks.q, 4.0, 1);
  progress(1, "approach start", t_s1, cell.time(),
           fmt("min distance between the arms %.1f mm", 1e3 * dmin1) +
               misalignment_text(cell.ticks().back().misalignment));
  stages.push_back({"1 start positions", t_s1, cell.time()});

  // ---- Stage 2: cooperative approach, master +100 mm along y in 10 s, gap 400 -> 50 mm -----------------------------
  const double t_s2 = cell.time();
  Q qm = ikm.q, qs = iks.q, qds = Q::Zero();
  StageInfo s2{"2 cooperative approach", t_s2, 0};
  {
    const double T = 10.0;
    const int n = checked_ticks(T, dt);  // 10 s: in range for every valid --period
    for (int k = 1; k <= n; ++k) {
      const double t = k * dt, s = t / T;
      const double sp = quintic(s), spd = quintic_d(s, T), spdd = quintic_dd(s, T);
      const Pose3 Tm = facing(Vec3(0.100, 0.300 + 0.100 * sp, 0.450), 1.0);
      const auto ik = models::powercube_ik_nearest(arm, Tm, qm);
      Grasp<double> gk;
      gk.r = Vec3(0, 0, 0.400 - 0.350 * sp);
      gk.r_dot = Vec3(0, 0, -0.350 * spd);
      gk.r_ddot = Vec3(0, 0, -0.350 * spdd);
      // The slave follows from the master's state at the start of the tick.
      Grasp<double> gprev;
      const double s0 = (k - 1) * dt / T;
      gprev.r = Vec3(0, 0, 0.400 - 0.350 * quintic(s0));
      gprev.r_dot = Vec3(0, 0, -0.350 * quintic_d(s0, T));
      gprev.r_ddot = Vec3(0, 0, -0.350 * quintic_dd(s0, T));
      const Pose3 Tm0 = facing(Vec3(0.100, 0.300 + 0.100 * quintic(s0), 0.450), 1.0);
      const Q qm0 = models::powercube_ik_nearest(arm, Tm0, qm).q;
      Vec6 tw0 = Vec6::Zero(), acc0 = Vec6::Zero();
      tw0(1) = 0.100 * quintic_d(s0, T);
      acc0(1) = 0.100 * quintic_dd(s0, T);
      const auto J0 = jacobian(arm, qm0);
      const Q qdm0 = J0.partialPivLu().solve(tw0);
      const Q qddm0 = J0.partialPivLu().solve(Vec6(acc0 - jacobian_dot_times_qdot(arm, qm0, qdm0)));
      Cell::SolveReport st;
      solve_times.push_back(cell.cooperate(qm0, qdm0, qddm0, gprev, qs, qds, st));
      if (!st.ok()) {
        failed = true;
        failure = std::string("stage 2: slave solve ") + st.text();
        break;
      }
      qm = ik.q;
      cell.servo(qm, qs);
      cell.record(2, &gk);
      s2.max_residual = std::max(s2.max_residual, cell.ticks().back().residual);
    }
  }
  s2.t1 = cell.time();
  stages.push_back(s2);
  progress(2, "cooperative approach", t_s2, cell.time(),
           fmt("max closed-chain residual %.2e", s2.max_residual) +
               misalignment_text(cell.ticks().back().misalignment));
  if (failed) {
    std::printf("FAILED: %s\n", failure.c_str());
    return 1;
  }

  // ---- Stage 3: Optotrak + RMRC on the master until the misalignment is within the target ---------------------------
  const double t_s3 = cell.time();
  Grasp<double> gap;
  gap.r = Vec3(0, 0, 0.050);
  cell.settle(0.2);
  Pose3 bolt, nut;
  if (!cell.measure(bolt, nut, 10)) {
    std::printf("FAILED: stage 3: too few valid marker frames: a tool has fewer than 3 markers visible in 5 of 10 "
                "frames (--dropout %.2f)\n", o.dropout);
    return 3;
  }
  const double open_loop = axis_misalignment(bolt, nut).offset;
  const double open_loop_true = cell.true_misalignment();
  rmrc_history.push_back(open_loop);
  std::printf("open-loop misalignment (measured) %.3f mm, true %.3f mm\n", 1e3 * open_loop, 1e3 * open_loop_true);
  int iterations = 0;
  if (o.adjust) {
    Pose3 T21 = Pose3::Identity();
    T21.linear() = relative_rotation(gap.theta);
    T21.translation() = gap.r;
    RmrcOptions<double> ro;
    ro.max_joint_step = 0.05;
    double mis = open_loop;
    while (mis > o.target_mm * 1e-3 && iterations < o.max_rmrc) {
      const Pose3 desired_bolt = nut * T21.inverse();
      const Vec6 e = pose_error(bolt, desired_bolt);
      const auto step = rmrc_step(arm, qm, e, ro);
      if (!step.ok()) {
        std::printf("stage 3: rmrc_step %s\n", to_string(step.status));
        break;
      }
      qm = step.q_next;
      for (int k = 0; k < checked_ticks(0.3, dt); ++k) {
        cell.servo(qm, qs);
        cell.record(3, nullptr);
      }
      if (!cell.measure(bolt, nut, 10)) {
        failed = true;
        failure = fmt("stage 3: too few valid marker frames after RMRC iteration %.0f: a tool has fewer than 3 "
                      "markers visible in 5 of 10 frames", double(iterations + 1));
        break;
      }
      mis = axis_misalignment(bolt, nut).offset;
      rmrc_history.push_back(mis);
      ++iterations;
      std::printf("  RMRC iteration %2d: misalignment %.3f mm (true %.3f mm), |dq| %.4f rad\n", iterations, 1e3 * mis,
                  1e3 * cell.true_misalignment(), step.dq.norm());
    }
  }
  // The adjustment moved the master away from the nominal closed chain: the controller's slave base estimate is
  // updated so that the adjusted configuration satisfies the constraint exactly (a calibration update).
  {
    Pose3 T21 = Pose3::Identity();
    T21.linear() = relative_rotation(gap.theta);
    T21.translation() = gap.r;
    cell.set_ctrl_base(forward_kinematics(arm, qm) * T21 * forward_kinematics(cell.ctrl().slave(), qs).inverse());
  }
  StageInfo s3{"3 RMRC adjustment", t_s3, cell.time()};
  stages.push_back(s3);
  progress(3, "RMRC adjustment", t_s3, cell.time(),
           std::to_string(iterations) + " iterations" + fmt(", misalignment %.3f mm", 1e3 * rmrc_history.back()) +
               fmt(" (target %.2f mm)", o.target_mm));

  // ---- Stage 4: screw-in at the coupled speeds (eq 18), stopped by the timer ------------------------------------------
  const double t_s4 = cell.time();
  const ScrewCoupling<double> screw(o.pitch_mm * 1e-3);
  const ScrewFeedProfile<double> feed(screw, gap, o.feed_mm * 1e-3, o.feed_speed_mm * 1e-3, o.ramp_s);
  const Pose3 bolt_pose0 = forward_kinematics(arm, qm);
  StageInfo s4{"4 screw-in", t_s4, 0};
  double max_feed_mis = 0, max_feed_true = 0;
  bool jam = false;
  std::vector<double> recent;  // the measured misalignment of the last kJamWindow ticks, NaN where not measured
  constexpr std::size_t kJamWindow = 10, kMinMeasured = 5;
  double moved_mm = 0;  // how far the commanded master moved the bolt along its axis (not the profile's word)
  qds.setZero();
  const bool ran4 = !failed;  // stage 3 could not measure: no feed
  if (ran4) {
    const int n = checked_ticks(feed.duration(), dt);
    if (n < 0) {
      failed = true;
      failure = fmt("stage 4: the feed profile lasts %g s, not in [0, ", feed.duration()) +
                fmt("%.0f] s", kMaxStageSeconds);
    }
    for (int k = 0; k < n; ++k) {
      const double t = k * dt;
      Pose3 Tm = bolt_pose0;
      Tm.translation() += feed.fed(t) * bolt_pose0.linear().col(2);
      const Q qm_t = models::powercube_ik_nearest(arm, Tm, qm).q;
      Vec6 tw = Vec6::Zero();
      tw.head<3>() = feed.master_feed_speed(t) * bolt_pose0.linear().col(2);
      const auto J = jacobian(arm, qm_t);
      const Q qdm_t = J.partialPivLu().solve(tw);
      const Q qddm_t = J.partialPivLu().solve(Vec6(-jacobian_dot_times_qdot(arm, qm_t, qdm_t)));
      const Grasp<double> gk = feed.grasp(t);
      Cell::SolveReport st;
      solve_times.push_back(cell.cooperate(qm_t, qdm_t, qddm_t, gk, qs, qds, st));
      if (!st.ok()) {
        failed = true;
        failure = std::string("stage 4: slave solve ") + st.text();
        break;
      }
      Pose3 Tn = bolt_pose0;
      Tn.translation() += feed.fed(t + dt) * bolt_pose0.linear().col(2);
      qm = models::powercube_ik_nearest(arm, Tn, qm_t).q;
      cell.servo(qm, qs);
      const Grasp<double> gnext = feed.grasp(t + dt);
      cell.record(4, &gnext);
      const auto& tk = cell.ticks().back();
      s4.max_residual = std::max(s4.max_residual, tk.residual);
      recent.push_back(tk.misalignment);
      if (recent.size() > kJamWindow) recent.erase(recent.begin());
      // A tick whose markers were not visible has no measurement (NaN): it is skipped, never averaged in (one NaN
      // would make the average NaN, and "NaN > clearance" is false: a jam nobody sees).
      double sum = 0;
      std::size_t measured = 0;
      for (double v : recent)
        if (std::isfinite(v)) {
          sum += v;
          ++measured;
        }
      max_feed_true = std::max(max_feed_true, tk.true_misalignment);
      if (recent.size() == kJamWindow && measured < kMinMeasured) {
        failed = true;
        failure = fmt("stage 4: too few valid marker frames at t = %.2f s: ", cell.time()) +
                  fmt("the misalignment was measured in %.0f", double(measured)) +
                  fmt(" of the last %.0f ticks", double(kJamWindow)) +
                  fmt(" (need %.0f); the clearance cannot be checked", double(kMinMeasured));
        break;
      }
      if (measured == 0) continue;
      const double avg = sum / double(measured);
      max_feed_mis = std::max(max_feed_mis, avg);
      if (avg > o.clearance_mm * 1e-3) {
        jam = true;
        failure = fmt("stage 4: JAM at t = %.2f s: ", cell.time()) +
                  fmt("misalignment %.3f mm exceeds the clearance", 1e3 * avg) + fmt(" of %.2f mm", o.clearance_mm);
        break;
      }
    }
  }
  moved_mm = 1e3 * (forward_kinematics(arm, qm).translation() - bolt_pose0.translation()).dot(bolt_pose0.linear().col(2));
  s4.t1 = cell.time();
  s4.max_misalignment = max_feed_mis;
  stages.push_back(s4);
  const Grasp<double> gend = feed.grasp(feed.duration());
  const double fed_mm = 1e3 * (gap.r.z() - gend.r.z());  // printed only when the feed completed
  const double turns = std::fabs(gend.theta - gap.theta) / (2 * M_PI);
  // The feed is done only when the bolt really moved --feed (a profile that ends early or never moves, e.g. the
  // 0 mm "fed" of a negative ramp, is no assembly).
  if (!jam && !failed && !(std::fabs(moved_mm - o.feed_mm) <= 1e-2)) {
    failed = true;
    failure = fmt("stage 4: the feed moved the bolt %.3f mm", moved_mm) + fmt(" of the %.3f mm asked", o.feed_mm);
  }
  const bool feed_done = ran4 && !jam && !failed;
  if (ran4)
    progress(4, "screw-in", t_s4, cell.time(),
           fmt("fed %.2f mm", feed_done ? fed_mm : 0.0) + fmt(", %.2f turns", feed_done ? turns : 0.0) +
               fmt(" at %.4f rad/s", screw.spin_rate(o.feed_speed_mm * 1e-3)) +
               fmt(", max misalignment %.3f mm", 1e3 * max_feed_mis) + fmt(", max residual %.2e", s4.max_residual));
  if (jam || failed) {
    std::printf("%s\n", failure.c_str());
  }

  // ---- Stage 5: release, retreat, carry to (-100, 300, -200) mm, release, home -----------------------------------------
  double dmin5 = 1e9;
  if (!jam && !failed) {
    const double t_s5 = cell.time();
    // The slave opens and retreats 100 mm along its own tool axis.
    const Pose3 nut_now = forward_kinematics(cell.ctrl().slave(), qs);
    Pose3 retreat = nut_now;
    retreat.translation() -= 0.100 * nut_now.linear().col(2);
    const auto qr = models::powercube_ik_nearest(cell.ctrl().slave(), retreat, qs);
    dmin5 = std::min(dmin5, cell.move_joints(qm, qr.q, 3.0, 5));
    // The master carries the assembly away and puts it down.
    Pose3 down = Pose3::Identity();  // put the assembly down: tool axis vertical
    down.linear().col(0) = Vec3(1, 0, 0);
    down.linear().col(2) = Vec3(0, 0, -1);
    down.linear().col(1) = down.linear().col(2).cross(down.linear().col(0));
    down.translation() = Vec3(-0.100, 0.300, -0.200);
    const auto qd = models::powercube_ik_nearest(arm, down, qm);
    dmin5 = std::min(dmin5, cell.move_joints(qd.q, qr.q, 5.0, 5));
    cell.settle(0.5);  // release
    dmin5 = std::min(dmin5, cell.move_joints(cell.home(), cell.home(), 5.0, 5));
    stages.push_back({"5 release and home", t_s5, cell.time()});
    progress(5, "release and home", t_s5, cell.time(),
             std::string("retreat IK ") + to_string(qr.status) + ", put-down IK " + to_string(qd.status) +
                 fmt(", min distance between the arms %.1f mm", 1e3 * dmin5));
    if (!qr.ok() || !qd.ok()) {
      failed = true;
      failure = "stage 5: no in-limit IK solution";
      std::printf("FAILED: %s\n", failure.c_str());
    }
    if (!cell.error().empty()) {
      failed = true;
      failure = "stage 5: " + cell.error();
      std::printf("FAILED: %s\n", failure.c_str());
    }
  }

  // ---- summary ---------------------------------------------------------------------------------------------------------
  const bool ok = !jam && !failed && cell.module_errors() == 0u && cell.refused_frames() == 0 && cell.error().empty();
  std::printf("\n%-44s %s\n", "summary", ok ? "ASSEMBLED" : "NOT ASSEMBLED");
  std::printf("%-44s %.3f mm (true %.3f mm)\n", "open-loop misalignment (paper: 6.7 mm)", 1e3 * open_loop,
              1e3 * open_loop_true);
  for (std::size_t i = 1; i < rmrc_history.size(); ++i)
    std::printf("%-44s %.3f mm\n", fmt("  after RMRC iteration %.0f", double(i)).c_str(), 1e3 * rmrc_history[i]);
  std::printf("%-44s %.3f mm (true %.3f mm; clearance %.2f mm, paper: 0.22 mm after adjustment)\n",
              "max misalignment during the feed", 1e3 * max_feed_mis, 1e3 * max_feed_true, o.clearance_mm);
  std::printf("%-44s %.3f (feed %.2f mm / pitch %.2f mm)\n", "turns made", feed_done ? turns : 0.0, o.feed_mm,
              o.pitch_mm);
  std::printf("%-44s %.3f mm in %.2f s\n", "feed distance", feed_done ? moved_mm : 0.0, feed.duration());
  std::printf("%-44s master %.3f rad, slave %.3f rad\n", "smallest joint-limit margin", cell.margin_m(), cell.margin_s());
  const auto lim = cell.ctrl().master().velocity_limits();
  std::printf("%-44s", "peak joint speed / limit, master");
  for (int i = 0; i < 6; ++i) std::printf(" %.3f/%.1f", cell.peak_v_m()(i), lim(i));
  std::printf("\n%-44s", "peak joint speed / limit, slave");
  for (int i = 0; i < 6; ++i) std::printf(" %.3f/%.1f", cell.peak_v_s()(i), lim(i));
  std::printf("\n");
  for (const auto& s : stages)
    if (s.max_residual > 0)
      std::printf("%-44s %.2e\n", (std::string("max closed-chain residual, stage ") + s.name).c_str(), s.max_residual);
  std::printf("%-44s %.2f us median, %.2f us max over %zu ticks\n", "cooperation-layer solve time per tick",
              1e6 * median(solve_times), solve_times.empty() ? 0.0 : 1e6 * *std::max_element(solve_times.begin(), solve_times.end()),
              solve_times.size());
  std::printf("%-44s %ld frames, %.0f%% of a 500 kbit/s bus\n", "CAN traffic", cell.frames(),
              100.0 * double(cell.frames()) * 130.0 / (cell.time() * 500e3));
  std::printf("%-44s %s\n", "module errors", cell.module_errors() ? "yes" : "none");
  std::printf("%-44s %ld\n", "CAN frames refused or rejected", cell.refused_frames());

  // ---- outputs -------------------------------------------------------------------------------------------------------
  if (!o.csv.empty()) {
    FILE* f = std::fopen(o.csv.c_str(), "w");
    if (!f) {
      std::fprintf(stderr, "bolt_nut: cannot open %s for writing: %s\n", o.csv.c_str(), std::strerror(errno));
      return 1;
    }
    std::fprintf(f, "t,stage");
    for (int i = 1; i <= 6; ++i) std::fprintf(f, ",qm%d", i);
    for (int i = 1; i <= 6; ++i) std::fprintf(f, ",qs%d", i);
    std::fprintf(f, ",master_x,master_y,master_z,slave_x,slave_y,slave_z,misalignment,true_misalignment,residual\n");
    for (const auto& k : cell.ticks()) {
      std::fprintf(f, "%.4f,%d", k.t, k.stage);
      for (int i = 0; i < 6; ++i) std::fprintf(f, ",%.9f", k.qm(i));
      for (int i = 0; i < 6; ++i) std::fprintf(f, ",%.9f", k.qs(i));
      std::fprintf(f, ",%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6e,%.6e,%.3e\n", k.master_marker.x(), k.master_marker.y(),
                   k.master_marker.z(), k.slave_marker.x(), k.slave_marker.y(), k.slave_marker.z(), k.misalignment,
                   k.true_misalignment, k.residual);
    }
    // Every write is checked (the stream's error flag) and so is the close, which flushes (a full disk or
    // /dev/full fails here).
    const bool written = !std::ferror(f);
    const int write_errno = errno;
    if (std::fclose(f) != 0 || !written) {
      std::fprintf(stderr, "bolt_nut: writing %s failed: %s\n", o.csv.c_str(),
                   std::strerror(written ? errno : write_errno));
      return 1;
    }
    std::printf("wrote %s (%zu ticks)\n", o.csv.c_str(), cell.ticks().size());
  }
  if (!o.svg.empty()) {
    using namespace coopkin::examples;
    std::vector<Band> bands;
    const char* colors[] = {"#e8e8e8", "#d6ecff", "#ffe9c7", "#dff5d8", "#f0dcf5"};
    const char* labels[] = {"1 (L1)", "2 (L2)", "3 (L3)", "4 screw", "5"};
    const double t0 = stages.empty() ? 0.0 : stages[0].t0;  // plots start with stage 1 (after registration)
    for (std::size_t i = 0; i < stages.size(); ++i)
      bands.push_back({stages[i].t0 - t0, stages[i].t1 - t0, labels[i], colors[i]});
    for (int arm_i = 0; arm_i < 2; ++arm_i) {
      Series sx{"X", "#c0392b", {}, {}}, sy{"Y", "#27ae60", {}, {}}, sz{"Z", "#2c3e80", {}, {}};
      for (const auto& k : cell.ticks()) {
        if (k.stage < 1) continue;
        const Vec3& p = arm_i == 0 ? k.master_marker : k.slave_marker;
        sx.x.push_back(k.t - t0);
        sy.x.push_back(k.t - t0);
        sz.x.push_back(k.t - t0);
        sx.y.push_back(1e3 * p.x());
        sy.y.push_back(1e3 * p.y());
        sz.y.push_back(1e3 * p.z());
      }
      const std::string file = o.svg + (arm_i == 0 ? "/fig6_master.svg" : "/fig7_slave.svg");
      const std::string title = arm_i == 0 ? "Master (bolt) marker position, Optotrak (cf. paper Fig. 6)"
                                           : "Slave (nut) marker position, Optotrak (cf. paper Fig. 7)";
      if (!write_svg_plot(file, title, "time since stage 1 started [s]", "position [mm]", {sx, sy, sz}, bands)) {
        std::fprintf(stderr, "bolt_nut: writing %s failed: %s\n", file.c_str(), std::strerror(errno));
        return 1;
      }
    }
    Series m{"misalignment", "#8e44ad", {}, {}, true};
    for (std::size_t i = 0; i < rmrc_history.size(); ++i) {
      m.x.push_back(double(i));
      m.y.push_back(1e3 * rmrc_history[i]);
    }
    if (!write_svg_plot(o.svg + "/rmrc.svg", "Bolt/nut axis misalignment per RMRC iteration (eq 19)", "RMRC iteration",
                        "misalignment [mm]", {m}, std::vector<Band>{},
                        std::vector<HLine>{HLine{o.clearance_mm, "clearance (eq 20)", "#c0392b"},
                                           HLine{o.target_mm, "target", "#27ae60"}},
                        true)) {
      std::fprintf(stderr, "bolt_nut: writing %s/rmrc.svg failed: %s\n", o.svg.c_str(), std::strerror(errno));
      return 1;
    }
    std::printf("wrote %s/fig6_master.svg, %s/fig7_slave.svg, %s/rmrc.svg\n", o.svg.c_str(), o.svg.c_str(),
                o.svg.c_str());
  }
  // The report itself is an output: a stdout that cannot be written (bolt_nut > /dev/full) fails the program.
  if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
    std::fprintf(stderr, "bolt_nut: writing the report to stdout failed: %s\n", std::strerror(errno));
    return 1;
  }
  return ok ? 0 : 3;
}
