// SPDX-License-Identifier: BSD-3-Clause
// 07: two arms carry a box together in the symmetric formulation (dual_task.hpp). A UR5e-like 6R and an iiwa14-like
// 7R, loaded from URDF, hold a 0.3 m box between their tools; the plan lifts it (too fast for the arms), carries it
// 0.3 m sideways while it turns 40 degrees, and lowers it; the grasp stays rigid. The cell, the plan and the tick are
// in dual_arm_carry.hpp; this program runs the tick every 1 ms with joint-limit avoidance in the iiwa's null space:
//
//     dual_task_time_scaling (how fast may the plan run here?) -> the plan clock's scale s steered toward it
//     -> dual_task_rates (both arms' joint rates for the plan at that pace) -> both arms integrated
//
// It prints the time the plan took, the slowest scale, the iiwa's worst joint-limit margin and the grasp's drift;
// with --replay FILE and --html FILE it writes the run for coopkin's viewer (docs/viewer.md). The checks (every limit
// held, the grasp within 1e-6, avoidance against the minimum-norm solution) are tests/test_dual_arm_carry.cpp.
// Exits non-zero when a URDF does not load, the start is not found, a solve fails, the plan has not finished after
// 20 s, or an output cannot be written.
// Usage: 07_dual_arm_carry MASTER.urdf SLAVE.urdf [--replay FILE] [--html FILE]
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "coopkin/replay.hpp"
#include "dual_arm_carry.hpp"
#include "viewer_page.hpp"

using namespace carry;

int main(int argc, char** argv) {
  std::vector<std::string> files;
  std::string replay_path, html_path;
  bool bad_flag = false;  // an unknown flag, or one without its value
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc && argv[i + 1][0] != '\0' && std::string(argv[i + 1]).rfind("--", 0) != 0;
    if ((a == "--replay" || a == "--html") && has_value)
      (a == "--replay" ? replay_path : html_path) = argv[++i];
    else if (a.rfind("--", 0) == 0)
      bad_flag = true;  // unknown, or without its file name
    else
      files.push_back(a);
  }
  if (bad_flag || files.size() != 2) {
    std::fprintf(stderr, "usage: %s MASTER.urdf SLAVE.urdf [--replay FILE] [--html FILE]\n", argv[0]);
    return bad_flag ? 2 : 1;
  }
  const std::string page = coopkin::examples::viewer_template();
  if (!html_path.empty() && page.empty()) {
    std::fprintf(stderr,
                 "--html: this build has no viewer page (configure with -DCOOPKIN_BUILD_VIEWER=ON, or set "
                 "COOPKIN_VIEWER_TEMPLATE)\n");
    return 2;
  }
  Cell cell;
  if (!make_cell(files[0].c_str(), files[1].c_str(), cell)) return 1;
  const Plan plan = plan_from_start(cell);  // it starts where the arms are
  const Leg &lift = plan.legs[0], &turn = plan.legs[1], &lower = plan.legs[2];
  std::printf(
      "plan: %.2f s nominal: lift %.2f m in %.2f s; carry %.2f m and turn %.0f deg in %.2f s; lower %.2f m "
      "in %.2f s\n",
      plan.duration(), lift.move.norm(), lift.duration, turn.move.norm(), turn.turn * 180 / pi<double>, turn.duration,
      lower.move.norm(), lower.duration);

  // The recording for the viewer: a frame every kRecordEvery ticks, preallocated (no allocation in the loop).
  replay::Recorder recording(cell.pair, kMaxTicks / kRecordEvery + 1);
  recording.set_title("07 dual-arm carry: joint-limit avoidance");
  recording.set_stages({"lift", "carry and turn", "lower"});
  replay::Part box;  // between the tools, which face each other along the master tool's z axis
  box.name = "box";
  box.shape = "box";
  box.in_tool.translation() = plan.relative.translation() / 2;
  box.size = V3(0.2, 0.2, std::max(0.02, plan.relative.translation().norm() - 0.02));
  box.color = "#a0783c";
  recording.add_part(box);
  const bool record = !replay_path.empty() || !html_path.empty();

  const DualTaskOptions<double> opts = carry_options(cell, NullSpaceObjective::joint_limit_avoidance);
  CarryState x;
  x.master = ArmState<double, 6>(cell.q_master0, V6::Zero());
  x.slave = ArmState<double, 7>(cell.q_slave0, V7::Zero());
  double slowest = 1, margin = 1, drift_p = 0, drift_r = 0;
  int margin_joint = -1, tick = 0;
  // What the run watches, at each tick's state: the slowest scale, the iiwa's worst margin, the grasp's drift.
  const auto watch = [&] {
    slowest = std::min(slowest, x.s);
    for (int i = 0; i < 7; ++i) {
      const double m = joint_margin(cell.pair.slave().joint(i).limits(), x.slave.q(i));
      if (!(m >= margin)) margin = m, margin_joint = i;  // NaN counts as the worst
    }
    double dp, dr;
    grasp_drift(cell, plan, x, dp, dr);
    drift_p = std::isnan(dp) ? HUGE_VAL : std::max(drift_p, dp);
    drift_r = std::isnan(dr) ? HUGE_VAL : std::max(drift_r, dr);
  };
  for (; x.tau < plan.duration() && tick < kMaxTicks; ++tick) {
    watch();
    if (record && tick % kRecordEvery == 0) {
      replay::Extras e;
      e.stage = x.tau < lift.duration ? 0 : x.tau < lift.duration + turn.duration ? 1 : 2;
      e.has_grasp = true;
      e.grasp = plan.relative;
      recording.record(tick * kDt, x.master.q, x.master.qdot, x.slave.q, x.slave.qdot, e);
    }
    CarryTick t;
    if (!carry_tick(cell, plan, opts, x, t)) {
      std::printf("tick %d: %s %s\n", tick, t.failed, to_string(t.failed_status));
      return 1;
    }
  }
  watch();  // the state the last tick reached
  const bool finished = x.tau >= plan.duration();
  std::printf(
      "joint-limit avoidance: %.3f s (%.2fx the nominal %.2f s), slowest scale %.3f%s; iiwa worst margin %.3f "
      "(joint %d); grasp drift %.1e m, %.1e rad\n",
      tick * kDt, tick * kDt / plan.duration(), plan.duration(), slowest, finished ? "" : ", NOT FINISHED", margin,
      margin_joint + 1, drift_p, drift_r);
  for (const std::string& path : {replay_path, html_path}) {
    if (path.empty()) continue;
    const replay::WriteResult w = path == replay_path ? recording.write_json(path) : recording.write_html(path, page);
    if (!w.ok) {
      std::fprintf(stderr, "cannot write %s\n", w.error.c_str());
      return 1;
    }
    std::printf("%s: %s (%zu frames, %.2f MB)\n", path == replay_path ? "recording" : "viewer page", path.c_str(),
                recording.size(), w.bytes / 1e6);
  }
  return finished ? 0 : 1;
}
