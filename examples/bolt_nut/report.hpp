// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file report.hpp
/// What a run prints and writes: the summary, the per-tick CSV, the plots (Figs 6-7, RMRC, misalignment vs time,
/// joint speeds), and for --trials the table and the histogram of the misalignments. A file that cannot be written
/// fails the program (the functions return false with errno set).

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <string>
#include <vector>

#include "../svg_plot.hpp"
#include "stages.hpp"

namespace bolt_nut {

namespace ex = coopkin::examples;

/// Peak joint speed of each joint [rad/s], from the positions the modules reported (successive acknowledgements).
inline void peak_speeds(const RunResult& r, double dt, Q& master, Q& slave) {
  master.setZero();
  slave.setZero();
  for (std::size_t i = 1; i < r.log.size(); ++i) {
    const Q vm = (r.log[i].qm_read - r.log[i - 1].qm_read) / dt, vs = (r.log[i].qs_read - r.log[i - 1].qs_read) / dt;
    if (vm.allFinite()) master = master.cwiseMax(vm.cwiseAbs());
    if (vs.allFinite()) slave = slave.cwiseMax(vs.cwiseAbs());
  }
}

/// Smallest distance of the commanded joints from their limits [rad].
inline double limit_margin(const RunResult& r, const coopkin::Chain<double, 6>& arm, bool master) {
  double m = 1e9;
  for (const auto& k : r.log)
    for (int i = 0; i < 6; ++i) {
      const auto& l = arm.joint(i).limits();
      const double q = master ? k.qm(i) : k.qs(i);
      m = std::min(m, std::min(q - l.lower, l.upper - q));
    }
  return m;
}

inline std::vector<double> solve_times(const RunResult& r) {
  std::vector<double> v;
  for (const auto& k : r.log)
    if (std::isfinite(k.solve_time)) v.push_back(k.solve_time);
  return v;
}
/// The q-quantile (nearest rank) of v; 0 for an empty v.
inline double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::clamp(std::ceil(q * double(v.size())) - 1, 0.0, double(v.size() - 1)));
  return v[i];
}

/// "X mm (true Y mm)", or "not measured".
inline std::string mm_pair(double measured, double truth) {
  if (!std::isfinite(measured)) return "not measured";
  return fmt("%.3f mm", 1e3 * measured) + fmt(" (true %.4f mm)", 1e3 * truth);
}

inline void print_summary(const RunResult& r, const Options& o, const Scenario& s) {
  const auto cell = cell_with_continuous_nut_wrist();
  std::printf("\n%-44s %s\n", "summary", r.assembled() ? "ASSEMBLED" : "NOT ASSEMBLED");
  std::printf("%-44s %s\n", "open-loop misalignment (paper: 6.7 mm)", mm_pair(r.open_loop, r.open_loop_true).c_str());
  for (std::size_t i = 1; i < r.rmrc_history.size(); ++i)
    std::printf("%-44s %s\n", fmt("  after RMRC iteration %.0f", double(i)).c_str(),
                mm_pair(r.rmrc_history[i], r.rmrc_true_history[i]).c_str());
  if (r.fed) {
    std::printf("%-44s %s; %s feed, clearance %.2f mm, paper: 0.22 mm after adjustment\n",
                "max misalignment during the feed", mm_pair(r.max_feed, r.max_feed_true).c_str(),
                s.closed_loop_feed ? "closed-loop" : "open-loop", o.clearance_mm);
    std::printf("%-44s %.3f (feed %.2f mm / pitch %.2f mm)\n", "turns made", r.turns, o.feed_mm, o.pitch_mm);
    std::printf("%-44s %.3f mm in %.2f s\n", "feed distance", 1e3 * r.moved, r.feed_time);
  } else {
    std::printf("%-44s not completed\n", "the feed (stage 4)");
  }
  std::printf("%-44s master %.3f rad, slave %.3f rad\n", "smallest joint-limit margin",
              limit_margin(r, cell.master(), true), limit_margin(r, cell.slave(), false));
  Q vm, vs;
  peak_speeds(r, s.dt, vm, vs);
  std::printf("%-44s", "peak joint speed / limit, master");
  for (int i = 0; i < 6; ++i) std::printf(" %.3f/%.1f", vm(i), cell.master().joint(i).limits().velocity);
  std::printf("\n%-44s", "peak joint speed / limit, slave");
  for (int i = 0; i < 6; ++i) std::printf(" %.3f/%.1f", vs(i), cell.slave().joint(i).limits().velocity);
  std::printf("\n");
  for (const auto& st : r.stages)
    if (st.max_residual > 0)
      std::printf("%-44s %.2e\n", ("max closed-chain residual, stage " + st.name).c_str(), st.max_residual);
  const auto times = solve_times(r);
  std::printf("%-44s %.2f us median, %.2f us max over %zu ticks\n", "cooperation-layer solve time per tick",
              1e6 * quantile(times, 0.5), times.empty() ? 0.0 : 1e6 * *std::max_element(times.begin(), times.end()),
              times.size());
  std::printf("%-44s %ld frames, %.0f%% of a 500 kbit/s bus\n", "CAN traffic", r.can_frames,
              r.time > 0 ? 100.0 * double(r.can_frames) * 130.0 / (r.time * 500e3) : 0.0);
  if (!o.can.empty()) std::printf("%-44s %ld\n", "ticks that overran their period", r.overruns);
  if (!r.assembled()) std::printf("%-44s %s\n", "failure", r.failure.c_str());
}

/// Every tick as CSV. False (errno set) when the file could not be opened, written or closed.
inline bool write_csv(const std::string& path, const RunResult& r) {
  FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return false;
  std::fprintf(f, "t,stage");
  for (int i = 1; i <= 6; ++i) std::fprintf(f, ",qm%d", i);
  for (int i = 1; i <= 6; ++i) std::fprintf(f, ",qs%d", i);
  std::fprintf(f, ",master_x,master_y,master_z,slave_x,slave_y,slave_z,misalignment,true_misalignment,residual\n");
  for (const auto& k : r.log) {
    std::fprintf(f, "%.4f,%d", k.t, k.stage);
    for (int i = 0; i < 6; ++i) std::fprintf(f, ",%.9f", k.qm(i));
    for (int i = 0; i < 6; ++i) std::fprintf(f, ",%.9f", k.qs(i));
    std::fprintf(f, ",%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6e,%.6e,%.3e\n", k.master_marker.x(), k.master_marker.y(),
                 k.master_marker.z(), k.slave_marker.x(), k.slave_marker.y(), k.slave_marker.z(), k.misalignment,
                 k.true_misalignment, k.residual);
  }
  // Every write is checked (the stream's error flag) and so is the close, which flushes (/dev/full fails here).
  const bool written = !std::ferror(f);
  const int e = errno;
  if (std::fclose(f) != 0 || !written) {
    if (!written) errno = e;
    return false;
  }
  return true;
}

/// The plots of one run into dir. False (errno set, `failed` names the file) when one could not be written.
inline bool write_plots(const std::string& dir, const RunResult& r, const Scenario& s, std::string& failed) {
  std::vector<ex::Band> bands;
  const char* colors[] = {"#e8e8e8", "#d6ecff", "#ffe9c7", "#dff5d8", "#f0dcf5"};
  const char* labels[] = {"1 (L1)", "2 (L2)", "3 (L3)", "4 screw", "5"};
  const double t0 = r.stages.empty() ? 0.0 : r.stages[0].t0;  // plots start with stage 1 (after registration)
  for (std::size_t i = 0; i < r.stages.size() && i < 5; ++i)
    bands.push_back({r.stages[i].t0 - t0, r.stages[i].t1 - t0, labels[i], colors[i]});
  auto out = [&](const std::string& name) { return failed = dir + "/" + name; };
  for (int arm = 0; arm < 2; ++arm) {
    ex::Series sx{"X", "#c0392b", {}, {}}, sy{"Y", "#27ae60", {}, {}}, sz{"Z", "#2c3e80", {}, {}};
    for (const auto& k : r.log) {
      if (k.stage < 1) continue;
      const Vec3& p = arm == 0 ? k.master_marker : k.slave_marker;
      for (auto* sr : {&sx, &sy, &sz}) sr->x.push_back(k.t - t0);
      sx.y.push_back(1e3 * p.x());
      sy.y.push_back(1e3 * p.y());
      sz.y.push_back(1e3 * p.z());
    }
    if (!ex::write_svg_plot(out(arm == 0 ? "fig6_master.svg" : "fig7_slave.svg"),
                            arm == 0 ? "Master (bolt) marker position, Optotrak (cf. paper Fig. 6)"
                                     : "Slave (nut) marker position, Optotrak (cf. paper Fig. 7)",
                            "time since stage 1 started [s]", "position [mm]", {sx, sy, sz}, bands))
      return false;
  }
  ex::Series m{"misalignment", "#8e44ad", {}, {}, true};
  for (std::size_t i = 0; i < r.rmrc_history.size(); ++i) {
    m.x.push_back(double(i));
    m.y.push_back(1e3 * r.rmrc_history[i]);
  }
  const std::vector<ex::HLine> lines{ex::HLine{1e3 * s.clearance, "clearance (eq 20)", "#c0392b"},
                                     ex::HLine{1e3 * s.target, "target", "#27ae60"}};
  if (!ex::write_svg_plot(out("rmrc.svg"), "Bolt/nut axis misalignment per RMRC iteration (eq 19)", "RMRC iteration",
                          "misalignment [mm]", {m}, std::vector<ex::Band>{}, lines, true))
    return false;
  // Misalignment vs time over stages 2-4, measured per tick and true, clipped at twice the clearance (the approach
  // starts millimetres off; the tenths of a millimetre of the feed must stay readable).
  const double clip = 2e3 * s.clearance;
  ex::Series meas{"measured (per frame)", "#8e44ad", {}, {}}, truth{"true", "#2c3e80", {}, {}};
  double t2 = 0;
  for (const auto& st : r.stages)
    if (st.name.rfind("2", 0) == 0) t2 = st.t0;
  std::vector<ex::Band> b234;
  for (std::size_t i = 1; i < r.stages.size() && i < 4; ++i)
    b234.push_back({r.stages[i].t0 - t2, r.stages[i].t1 - t2, labels[i], colors[i]});
  for (const auto& k : r.log) {
    if (k.stage < 2 || k.stage > 4) continue;
    meas.x.push_back(k.t - t2);
    meas.y.push_back(std::isfinite(k.misalignment) ? std::min(clip, 1e3 * k.misalignment) : k.misalignment);
    truth.x.push_back(k.t - t2);
    truth.y.push_back(std::min(clip, 1e3 * k.true_misalignment));
  }
  if (!ex::write_svg_plot(out("misalignment.svg"),
                          std::string("Bolt/nut misalignment (eq 19), ") +
                              (s.closed_loop_feed ? "closed-loop feed" : "open-loop feed") +
                              fmt(", clipped at %.1f mm", clip),
                          "time since stage 2 started [s]", "misalignment [mm]", {meas, truth}, b234, lines))
    return false;
  // Joint speeds as a fraction of their limits (the modules' reported positions, differenced).
  const auto cell = cell_with_continuous_nut_wrist();
  const char* jc[] = {"#c0392b", "#e67e22", "#27ae60", "#16a085", "#2c3e80", "#8e44ad"};
  for (int arm = 0; arm < 2; ++arm) {
    std::vector<ex::Series> js;
    for (int i = 0; i < 6; ++i) js.push_back({"joint " + std::to_string(i + 1), jc[i], {}, {}});
    for (std::size_t n = 1; n < r.log.size(); ++n) {
      if (r.log[n].stage < 1) continue;
      const Q& a = arm == 0 ? r.log[n].qm_read : r.log[n].qs_read;
      const Q& b = arm == 0 ? r.log[n - 1].qm_read : r.log[n - 1].qs_read;
      for (int i = 0; i < 6; ++i) {
        js[static_cast<std::size_t>(i)].x.push_back(r.log[n].t - t0);
        js[static_cast<std::size_t>(i)].y.push_back(
            std::fabs(a(i) - b(i)) / s.dt / (arm == 0 ? cell.master() : cell.slave()).joint(i).limits().velocity);
      }
    }
    if (!ex::write_svg_plot(out(arm == 0 ? "joint_speeds_master.svg" : "joint_speeds_slave.svg"),
                            arm == 0 ? "Master joint speeds / speed limits" : "Slave joint speeds / speed limits",
                            "time since stage 1 started [s]", "|qdot| / limit", js, bands,
                            {ex::HLine{1.0, "limit", "#c0392b"}}))
      return false;
  }
  failed.clear();
  return true;
}

// ---- trials
// -------------------------------------------------------------------------------------------------------------

/// One row of the trials table: statistics over the trials.
struct TrialStats {
  int n = 0, assembled = 0;
  std::vector<double> open_loop, adjusted, adjusted_true, feed, feed_true, iterations, solve_median;
};

inline void add_trial(TrialStats& t, const RunResult& r) {
  ++t.n;
  if (r.assembled()) ++t.assembled;
  if (std::isfinite(r.open_loop)) {
    t.open_loop.push_back(r.open_loop);
    // A trial that needed no RMRC step is "after adjustment" at its open-loop value.
    t.adjusted.push_back(r.rmrc_history.back());
    t.adjusted_true.push_back(r.rmrc_true_history.back());
    t.iterations.push_back(r.rmrc_iterations);
  }
  if (r.fed) {  // the feed statistics only over trials that fed
    t.feed.push_back(r.max_feed);
    t.feed_true.push_back(r.max_feed_true);
  }
  const auto times = solve_times(r);
  if (!times.empty()) t.solve_median.push_back(quantile(times, 0.5));
}

inline void print_trials(const TrialStats& t, const Options& o) {
  std::printf("\n%d trials, seeds %u .. %u, %s feed, noise %.2f mm RMS\n", t.n, o.seed, o.seed + unsigned(t.n - 1),
              o.closed_loop_feed ? "closed-loop" : "open-loop", o.noise_mm);
  std::printf("%-46s %d / %d (%.1f %%)\n", "assembled", t.assembled, t.n, 100.0 * t.assembled / std::max(1, t.n));
  std::printf("%-46s %10s %10s %10s\n", "", "median", "95th pct", "max");
  auto row = [](const char* name, const std::vector<double>& v, double scale, const char* unit) {
    if (v.empty()) return (void)std::printf("%-46s %10s\n", name, "none");
    std::printf("%-46s %10.3f %10.3f %10.3f %s\n", name, scale * quantile(v, 0.5), scale * quantile(v, 0.95),
                scale * *std::max_element(v.begin(), v.end()), unit);
  };
  row("open-loop misalignment, measured", t.open_loop, 1e3, "mm");
  row("after adjustment, measured", t.adjusted, 1e3, "mm");
  row("after adjustment, true", t.adjusted_true, 1e3, "mm");
  row("max during the feed, measured (10-frame mean)", t.feed, 1e3, "mm");
  row("max during the feed, true", t.feed_true, 1e3, "mm");
  row("RMRC iterations", t.iterations, 1, "");
  row("solve time per tick (median of each trial)", t.solve_median, 1e6, "us");
}

/// Histogram of the misalignments over the trials [mm, log bins]: open loop (measured), after adjustment (true), the
/// maximum during the feed (true); the target and the clearance marked.
inline bool write_trials_svg(const std::string& path, const TrialStats& t, const Scenario& s) {
  auto mm = [](const std::vector<double>& v) {
    std::vector<double> o;
    for (double x : v) o.push_back(1e3 * x);
    return o;
  };
  return ex::write_svg_histogram(
      path,
      "Misalignment over " + std::to_string(t.n) + " trials (" + (s.closed_loop_feed ? "closed" : "open") +
          "-loop feed)",
      "misalignment [mm], log scale",
      {{"open loop, measured", "#c0392b", mm(t.open_loop)},
       {"after adjustment, true", "#27ae60", mm(t.adjusted_true)},
       {"max during the feed, true", "#2c3e80", mm(t.feed_true)}},
      0.005, 50.0, 40,
      {ex::HLine{1e3 * s.target, "target", "#27ae60"}, ex::HLine{1e3 * s.clearance, "clearance", "#c0392b"}});
}

}  // namespace bolt_nut
