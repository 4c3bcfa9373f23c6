// SPDX-License-Identifier: BSD-3-Clause
// bolt_nut: the paper's five-stage bolt-and-nut assembly (Section 4), end to end, through the tri-layered controller
// of Section 3, on a simulated plant (or on real PowerCube modules with --can). Where things are:
//   scenario.hpp     every constant, gain and tolerance      options.hpp    the flags and their ranges
//   plant.hpp        the simulated truth (arms, bus, tracker) controller.hpp the layers and the one tick()
//   master_plan.hpp  the master's plan, IK and rates          cooperation.hpp the slave solve (eqs 11-13)
//   servo.hpp        12 PowerCube modules over CanBus         adjustment.hpp tracker, RMRC (eqs 14-15, 19)
//   stages.hpp       the five stages                          report.hpp     summary, CSV, plots, trials
// Run with --help for the flags. Exit status 0 only when the assembly completes within the clearance.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include "../adapters/socketcan.hpp"
#include "report.hpp"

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

  if (o.trials > 0) {  // many seeds, one table
    TrialStats stats;
    for (int k = 0; k < o.trials; ++k) {
      Options ok = o;
      ok.seed = o.seed + unsigned(k);
      const Scenario s = make_scenario(ok);
      const RunResult r = run_once(ok, s, false);
      add_trial(stats, r);
      if (!r.assembled()) std::printf("seed %u: NOT ASSEMBLED: %s\n", ok.seed, r.failure.c_str());
    }
    print_trials(stats, o);
    if (!o.svg.empty()) {
      if (!write_trials_svg(o.svg + "/trials.svg", stats, make_scenario(o))) return fail_output(o.svg + "/trials.svg");
      std::printf("wrote %s/trials.svg\n", o.svg.c_str());
    }
    return finish(stats.assembled == stats.n ? 0 : 3);
  }

  const Scenario s = make_scenario(o);
  std::printf("coopkin bolt_nut: seed %u, control period %.0f ms, Optotrak noise %.2f mm RMS, pitch %.2f mm, "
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
  return finish(r.exit_code);
}
