// SPDX-License-Identifier: BSD-3-Clause
// The browser tests' fixtures (tests/viewer/*.test.mjs): viewer pages written through coopkin::replay, and the world
// positions of every joint frame computed with the library's own forward kinematics, which the tests project with
// the viewer's camera and look for in the screenshots.
//   viewer_fixture cell OUTDIR TEMPLATE          cell.html, truncated.html, badversion.html, cell_expected.json
//   viewer_fixture pose URDF BASE TIP OUT.json   the joint frames of coopkin-view's chain at its start and test poses
//   viewer_fixture pose-cell URDF MB MT SB ST OUT.json   the same for a cell's two arms
//   viewer_fixture replay RECORDING.json OUT.json        frames of a bolt_nut recording, one per stage 1-5
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <coopkin/coopkin.hpp>
#include <coopkin/replay.hpp>
#include <coopkin/urdf.hpp>

#include "../replay_frames.hpp"

namespace {

using coopkin::ChainXd;
using coopkin::Pose;
using Eigen::VectorXd;

[[noreturn]] void die(const std::string& m) {
  std::fprintf(stderr, "viewer_fixture: %s\n", m.c_str());
  std::exit(1);
}

/// World positions of each joint frame's origin, then the tool's: library forward kinematics of the chain's first
/// i joints (identity tool), and of the whole chain.
template <typename Chain>
std::vector<Eigen::Vector3d> joint_points(const Chain& c, const Pose<double>& world_T_base, const VectorXd& q) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 1; i <= c.size(); ++i) {
    ChainXd::Joints js(c.joints().begin(), c.joints().begin() + i);
    const ChainXd sub(js);
    pts.push_back(world_T_base * coopkin::forward_kinematics(sub, q.head(i)).translation());
  }
  pts.push_back(world_T_base * coopkin::forward_kinematics(c, q).translation());
  return pts;
}

void points_json(std::ostream& o, const std::vector<Eigen::Vector3d>& pts) {
  o << '[';
  for (std::size_t i = 0; i < pts.size(); ++i) {
    char b[96];
    std::snprintf(b, sizeof b, "%s[%.9g,%.9g,%.9g]", i ? "," : "", pts[i].x(), pts[i].y(), pts[i].z());
    o << b;
  }
  o << ']';
}

void vec_json(std::ostream& o, const VectorXd& v) {
  o << '[';
  for (Eigen::Index i = 0; i < v.size(); ++i) o << (i ? "," : "") << std::to_string(v(i));
  o << ']';
}

void write(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  if (!f.flush()) die("cannot write " + path);
}

/// One arm's pose of a test: joint values and the expected points.
struct ArmPose {
  VectorXd q;
  std::vector<Eigen::Vector3d> points;
};

void arms_json(std::ostream& o, const std::vector<ArmPose>& arms) {
  o << "{\"q\":[";
  for (std::size_t k = 0; k < arms.size(); ++k) {
    if (k) o << ',';
    vec_json(o, arms[k].q);
  }
  o << "],\"points\":[";
  for (std::size_t k = 0; k < arms.size(); ++k) {
    if (k) o << ',';
    points_json(o, arms[k].points);
  }
  o << "]}";
}

int cell(const std::string& dir, const std::string& tpl) {
  const auto pair = coopkin::models::powercube_cell<double>();
  coopkin::replay::Recorder rec(pair, 61);
  rec.set_title("viewer test: PowerCube cell");
  rec.set_stages({"first half", "second half"});
  coopkin::replay::Part box;
  box.name = "box";
  box.shape = "box";
  box.size = Eigen::Vector3d(0.04, 0.04, 0.04);
  rec.add_part(box);
  Eigen::Matrix<double, 6, 1> qm0, qs0, dm, ds;
  qm0 << -0.61, 1.82, -1.13, 0.83, -0.89, -0.61;
  qs0 << 0.33, 1.29, -0.59, -0.49, -0.76, 0.37;
  dm << 0.9, -0.5, 0.6, 0.4, 0.7, 0.3;
  ds << -0.8, 0.4, 0.5, -0.6, 0.5, 0.2;
  std::ostringstream o;
  o << "{\"frames\":[";
  for (int k = 0; k <= 60; ++k) {
    const double s = k / 60.0, t = 0.05 * k;
    const VectorXd qm = qm0 + s * dm, qs = qs0 + s * ds;
    coopkin::replay::Extras x;
    x.stage = k < 30 ? 0 : 1;
    x.has_grasp = true;
    x.grasp = coopkin::closing_grasp(pair, coopkin::ArmState<double, 6>(qm0), coopkin::ArmState<double, 6>(qs0)).pose();
    x.misalignment = 1e-3 * (1 + std::sin(k * 0.2));
    x.true_misalignment = 1e-3;
    const VectorXd qdm = dm / 3.0, qds = ds / 3.0;
    rec.record(t, qm, qdm, qs, qds, x);
    if (k % 20 == 0) {
      o << (k ? "," : "") << "{\"k\":" << k << ",\"t\":" << t << ",\"arms\":";
      arms_json(o, {{qm, joint_points(pair.master(), Pose<double>::Identity(), qm)},
                    {qs, joint_points(pair.slave(), pair.slave_base(), qs)}});
      o << '}';
    }
  }
  o << "]}";
  write(dir + "/cell_expected.json", o.str());
  const coopkin::replay::WriteResult w = rec.write_html(dir + "/cell.html", tpl);
  if (!w.ok) die(w.error);
  const coopkin::replay::WriteResult j = rec.write_json(dir + "/cell_recording.json");
  if (!j.ok) die(j.error);
  // Broken recordings: the same page with its recording cut in half, and one of a future format version.
  std::ifstream in(tpl, std::ios::binary);
  std::stringstream page;
  page << in.rdbuf();
  const std::string json = rec.json(), marker = coopkin::replay::template_marker;
  std::string p = page.str();
  const std::size_t at = p.find(marker);
  if (at == std::string::npos) die(tpl + " has no recording marker");
  std::string cut = p, future = p;
  cut.replace(at, marker.size(), json.substr(0, json.size() / 2));
  write(dir + "/truncated.html", cut);
  std::string v2 = json;
  v2.replace(v2.find("\"version\":1"), 11, "\"version\":2");
  future.replace(at, marker.size(), v2);
  write(dir + "/badversion.html", future);
  // A run that went wrong at frame 40 (a joint that is not a number, written by another program than Recorder):
  // the viewer shows frames 0-39. And a part on no arm (index 0.5): refused with a message.
  std::string bad = json;
  std::size_t f = bad.find("\"frames\":[");
  for (int k = 0; k <= 41; ++k) f = bad.find('[', f + 1);  // the frames' array, then frames 0 to 40
  const std::size_t c1 = bad.find(',', f), c2 = bad.find(',', c1 + 1), c3 = bad.find(',', c2 + 1);
  bad.replace(c2 + 1, c3 - c2 - 1, "null");  // [t, stage, q_master_1 = null, ...]
  std::string cut_page = p;
  cut_page.replace(at, marker.size(), bad);
  write(dir + "/cut_at_40.html", cut_page);
  std::string half_arm = json;
  half_arm.replace(half_arm.find("\"arm\":0"), 7, "\"arm\":0.5");
  write(dir + "/part_on_no_arm.json", half_arm);
  // Pose mode with a prismatic joint without limits (the slider shows +-1 m): a 3-joint arm, its expected points.
  using J = coopkin::Joint<double>;
  Pose<double> o1 = Pose<double>::Identity(), o2 = Pose<double>::Identity();
  o1.translation() = Eigen::Vector3d(0, 0, 0.3);
  o2.translation() = Eigen::Vector3d(0.25, 0, 0);
  o2.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()).toRotationMatrix();
  ChainXd::Joints js{J::revolute(Pose<double>::Identity(), Eigen::Vector3d::UnitZ(), {-3, 3, 1, 1}),
                     J::prismatic(o1, Eigen::Vector3d(1, 0, 1).normalized()),
                     J::revolute(o2, Eigen::Vector3d::UnitY(), {-2, 2, 1, 1})};
  Pose<double> tool = Pose<double>::Identity();
  tool.translation() = Eigen::Vector3d(0.1, 0, 0);
  const ChainXd unlimited(js, tool, {"turn", "slide", "tilt"});
  coopkin::replay::Recorder pose_rec({coopkin::replay::arm_of("unlimited slide", unlimited)}, 1);
  pose_rec.set_mode("pose");
  const VectorXd q0 = VectorXd::Zero(3);
  pose_rec.record(0.0, q0, VectorXd());
  const coopkin::replay::WriteResult pw = pose_rec.write_html(dir + "/pose_unlimited.html", tpl);
  if (!pw.ok) die(pw.error);
  VectorXd q1(3);
  q1 << 0.8, 0.6, -0.9;
  std::ostringstream po;
  po << "{\"start\":";
  arms_json(po, {{q0, joint_points(unlimited, Pose<double>::Identity(), q0)}});
  po << ",\"moved\":";
  arms_json(po, {{q1, joint_points(unlimited, Pose<double>::Identity(), q1)}});
  po << ",\"labels\":[\"turn\",\"slide\",\"tilt\",\"base\",\"tool\"]}";
  write(dir + "/pose_unlimited.json", po.str());
  std::printf(
      "viewer_fixture: %s/cell.html (%zu frames), truncated.html, badversion.html, cut_at_40.html, "
      "part_on_no_arm.json, pose_unlimited.html, cell_expected.json\n",
      dir.c_str(), rec.size());
  return 0;
}

/// coopkin-view's start values (0, or the nearer limit) and a test pose inside the limits.
VectorXd start_values(const ChainXd& c) {
  VectorXd q = VectorXd::Zero(c.size());
  for (int i = 0; i < c.size(); ++i) {
    const auto& l = c.joint(i).limits();
    if (0.0 < l.lower || 0.0 > l.upper) q(i) = 0.0 < l.lower ? l.lower : l.upper;
  }
  return q;
}
VectorXd test_values(const ChainXd& c) {
  VectorXd q(c.size());
  for (int i = 0; i < c.size(); ++i) {
    const auto& l = c.joint(i).limits();
    const double f = 0.25 + 0.5 * ((i * 7) % 10) / 10.0;  // spread over the range
    if (std::isfinite(l.lower) && std::isfinite(l.upper))
      q(i) = l.lower + f * (l.upper - l.lower);
    else
      q(i) = c.joint(i).type() == coopkin::JointType::revolute ? 0.9 * (f - 0.5) * 3.0 : 0.1;
  }
  return q;
}

int pose(const std::vector<std::string>& a) {
  const coopkin::UrdfModel m = coopkin::load_urdf_model(a[0]);
  std::vector<std::pair<ChainXd, Pose<double>>> arms;
  std::vector<std::string> labels;  // the links coopkin-view must name: each arm's base and tip, each joint's child
  std::string out;
  if (a.size() == 4) {
    arms.push_back({m.chain(a[1], a[2]), Pose<double>::Identity()});
    labels = {a[1], a[2]};
    out = a[3];
  } else {
    labels = {a[1], a[2], a[3], a[4]};
    const auto pair = m.pair({a[1], a[2], Pose<double>::Identity()}, {a[3], a[4], Pose<double>::Identity()});
    arms.push_back({pair.master(), Pose<double>::Identity()});
    arms.push_back({pair.slave(), pair.slave_base()});
    out = a[5];
  }
  std::vector<ArmPose> start, moved;
  for (const auto& [c, base] : arms) {
    for (int i = 0; i < c.size(); ++i) labels.push_back(m.urdfdom().getJoint(c.joint_name(i))->child_link_name);
    const VectorXd q0 = start_values(c), q1 = test_values(c);
    start.push_back({q0, joint_points(c, base, q0)});
    moved.push_back({q1, joint_points(c, base, q1)});
  }
  std::ostringstream o;
  o << "{\"start\":";
  arms_json(o, start);
  o << ",\"moved\":";
  arms_json(o, moved);
  o << ",\"labels\":[";
  for (std::size_t i = 0; i < labels.size(); ++i) o << (i ? ",\"" : "\"") << labels[i] << '"';
  o << "]}";
  write(out, o.str());
  return 0;
}

/// The frames of a bolt_nut recording ("frames":[[t, stage, qm(6), qdm(6), flags(6), qs(6), ...], ...]), read with
/// strtod: the middle frame of each stage 1-5, and the PowerCube cell's joint frames at their reported joints.
int replay(const std::string& path, const std::string& out) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string s = ss.str();
  const std::vector<std::vector<double>> frames = coopkin::test::recording_frames(s);
  if (frames.empty() || frames[0].size() != 2 + 36 + 9) die(path + ": not a recording of a 6+6 cell");
  const auto pair = coopkin::models::powercube_cell<double>();
  std::ostringstream o;
  o << "{\"frames\":[";
  bool first = true;
  for (int stage = 1; stage <= 5; ++stage) {
    std::vector<std::size_t> ks;
    for (std::size_t k = 0; k < frames.size(); ++k)
      if (frames[k][1] == stage) ks.push_back(k);
    if (ks.empty()) continue;
    const std::size_t k = ks[ks.size() / 2];
    VectorXd qm(6), qs(6);
    for (int j = 0; j < 6; ++j) {
      qm(j) = frames[k][2 + j];
      qs(j) = frames[k][2 + 18 + j];
    }
    o << (first ? "" : ",") << "{\"k\":" << k << ",\"stage\":" << stage << ",\"t\":";
    char b[32];
    std::snprintf(b, sizeof b, "%.9g", frames[k][0]);
    o << b << ",\"arms\":";
    arms_json(o, {{qm, joint_points(pair.master(), Pose<double>::Identity(), qm)},
                  {qs, joint_points(pair.slave(), pair.slave_base(), qs)}});
    o << '}';
    first = false;
  }
  o << "]}";
  write(out, o.str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> a(argv + 1, argv + argc);
  try {
    if (a.size() == 3 && a[0] == "cell") return cell(a[1], a[2]);
    if (a.size() == 5 && a[0] == "pose") return pose({a.begin() + 1, a.end()});
    if (a.size() == 7 && a[0] == "pose-cell") return pose({a.begin() + 1, a.end()});
    if (a.size() == 3 && a[0] == "replay") return replay(a[1], a[2]);
  } catch (const std::exception& e) {
    die(e.what());
  }
  die("usage: see the comment at the top of tests/viewer/viewer_fixture.cpp");
}
