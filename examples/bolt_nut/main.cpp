// SPDX-License-Identifier: BSD-3-Clause
// bolt_nut: the paper's five-stage bolt-and-nut assembly (Section 4), end to end, through the tri-layered controller
// of Section 3, on a simulated plant (or on real PowerCube modules with --can). Where things are:
//   scenario.hpp     every constant, gain and tolerance       options.hpp           the flags and their ranges
//   plant.hpp        the simulated truth (arms, bus, tracker)  controller.hpp        update(measurement) -> command
//   runner.hpp       the loop: read, update, write, log, wait  tick_log.hpp          the preallocated log
//   master_plan.hpp  the master's plan, IK and rates           cooperation_layer.hpp the slave solve (eqs 11-13)
//   servo_layer.hpp  12 PowerCube modules over CanBus          adjustment_layer.hpp  tracker, RMRC (eqs 14-15, 19)
//   stages.hpp       the five stages                           report.hpp            summary, CSV, plots, trials
// Run with --help for the flags. Exit status 0 only when the assembly completes within the clearance.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include "../adapters/socketcan.hpp"
#include "report.hpp"
#include "viewer_output.hpp"

using namespace bolt_nut;

namespace {

/// One run of the experiment: the simulated plant, the bus (the plant's, or SocketCAN with --can), the stages.
RunResult run_once(const Options& o, const Scenario& s, bool verbose) {
  SimulatedPlant plant(s, cell_with_continuous_nut_wrist());
  pc::SocketCanBus socket;
  if (!o.can.empty() && !socket.open(o.can)) {
    RunResult r;
    r.failure = "--can " + o.can + ": " + socket.error();
    return r;
  }
  return BoltNutRun(o, s, plant, o.can.empty() ? nullptr : &socket, verbose).run();
}

/// The feed must be one the nut's wrist can follow: the spin rate of eq 18 within the slave j6 speed limit, and
/// reached within the ramp under its acceleration limit. Otherwise the flags ask for an impossible feed: exit 2.
void check_feed(const Options& o, const Scenario& s) {
  const coopkin::JointLimits<double> l = cell_with_continuous_nut_wrist().slave().joint(5).limits();
  const double w = coopkin::ScrewCoupling<double>(s.pitch).spin_rate(s.feed_speed);
  char b[320];
  if (!(std::fabs(w) <= l.velocity)) {
    std::snprintf(b, sizeof b,
                  "--feed-speed %g mm/s on a --pitch %g mm spins the nut at %.3g rad/s (eq 18), beyond "
                  "the slave wrist's %.3g rad/s",
                  o.feed_speed_mm, o.pitch_mm, std::fabs(w), l.velocity);
    usage_error(b);
  }
  const double ramp_min = std::fabs(w) / l.acceleration;
  if (!(s.ramp >= ramp_min)) {
    std::snprintf(b, sizeof b,
                  "--ramp %g s: reaching %.3g rad/s of spin needs at least %.3g s under the slave "
                  "wrist's %.3g rad/s^2 (the paper's velocity steps, --ramp 0, no joint with an acceleration limit "
                  "can follow)",
                  o.ramp_s, std::fabs(w), ramp_min, l.acceleration);
    usage_error(b);
  }
}

int fail_output(const std::string& what) {
  std::fprintf(stderr, "bolt_nut: writing %s failed: %s\n", what.c_str(), std::strerror(errno));
  return 1;
}

/// The report itself is an output: a stdout that cannot be written (bolt_nut > /dev/full) fails the program.
int finish(int code) {
  if (std::fflush(stdout) != 0 || std::ferror(stdout)) return fail_output("the report to stdout");
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (!parse(argc, argv, o)) return 2;

  check_feed(o, make_scenario(o));
  if (!o.html.empty()) {  // before the run: the page needs the built viewer
    const std::string tpl = viewer_template();
    if (tpl.empty())
      usage_error(
          "--html: this build has no viewer page (configure with -DCOOPKIN_BUILD_VIEWER=ON, which needs "
          "nodejs and npm; or set COOPKIN_VIEWER_TEMPLATE to a built coopkin-viewer.html)");
    std::FILE* f = std::fopen(tpl.c_str(), "rb");
    if (!f) usage_error("--html: the viewer page " + tpl + " cannot be read: " + std::strerror(errno));
    std::string page;
    char b[65536];
    for (std::size_t n; (n = std::fread(b, 1, sizeof b, f)) > 0;) page.append(b, n);
    std::fclose(f);
    const std::size_t at = page.find(coopkin::replay::template_marker);
    if (at == std::string::npos || page.find(coopkin::replay::template_marker, at + 1) != std::string::npos)
      usage_error("--html: " + tpl + " is not a coopkin viewer page (it must hold " + coopkin::replay::template_marker +
                  " once)");
  }
  if (o.trials > 0) {  // many seeds, one table
    TrialStats stats;
    int worst = 0;  // 1 (hardware, registration, stages 1-2) outranks 3 (not assembled)
    for (int k = 0; k < o.trials; ++k) {
      Options ok = o;
      ok.seed = o.seed + unsigned(k);
      const Scenario s = make_scenario(ok);
      const RunResult r = run_once(ok, s, false);
      add_trial(stats, r);
      if (!r.assembled())
        std::printf("seed %u: NOT ASSEMBLED (exit %d): %s\n", ok.seed, r.exit_code, r.failure.c_str());
      if (r.exit_code == 1 || (r.exit_code == 3 && worst == 0)) worst = r.exit_code;
    }
    print_trials(stats, o);
    if (!o.svg.empty()) {
      if (!write_trials_svg(o.svg + "/trials.svg", stats, make_scenario(o))) return fail_output(o.svg + "/trials.svg");
      std::printf("wrote %s/trials.svg\n", o.svg.c_str());
    }
    return finish(worst);
  }

  const Scenario s = make_scenario(o);
  std::printf(
      "coopkin bolt_nut: seed %u, control period %.0f ms, Optotrak noise %.2f mm RMS, pitch %.2f mm, "
      "feed %.2f mm at %.2f mm/s, clearance %.2f mm, %s feed%s\n",
      o.seed, o.period_ms, o.noise_mm, o.pitch_mm, o.feed_mm, o.feed_speed_mm, o.clearance_mm,
      s.closed_loop_feed ? "closed-loop" : "open-loop", o.can.empty() ? "" : (", CAN " + o.can).c_str());
  const RunResult r = run_once(o, s, true);
  if (r.exit_code == 1 && r.stages.size() < 2) {  // registration, the CAN bus or stages 1-2: no summary to give
    std::printf("FAILED: %s\n", r.failure.c_str());
    return finish(1);
  }
  print_summary(r, o, s);

  if (!o.csv.empty()) {
    if (!write_csv(o.csv, r)) return fail_output(o.csv);
    std::printf("wrote %s (%zu ticks)\n", o.csv.c_str(), r.log.size());
  }
  if (!o.svg.empty()) {
    std::string failed;
    if (!write_plots(o.svg, r, s, failed)) return fail_output(failed);
    std::printf("wrote %s/{fig6_master,fig7_slave,rmrc,misalignment,joint_speeds_master,joint_speeds_slave}.svg\n",
                o.svg.c_str());
  }
  if (!o.replay.empty() || !o.html.empty()) {
    const coopkin::replay::Recorder rec = make_recording(r, s, o, replay_every(o.replay_hz, s.dt));
    for (const std::string& path : {o.replay, o.html}) {
      if (path.empty()) continue;
      const coopkin::replay::WriteResult w =
          path == o.replay ? rec.write_json(path) : rec.write_html(path, viewer_template());
      if (!w.ok) {
        std::fprintf(stderr, "bolt_nut: writing %s failed: %s\n", path.c_str(), w.error.c_str());
        return 1;
      }
      std::printf("wrote %s (%s, %zu frames, %.2f MB)\n", path.c_str(), path == o.replay ? "recording" : "viewer page",
                  rec.size(), w.bytes / 1e6);
    }
  }
  return finish(r.exit_code);
}
