// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file viewer_output.hpp
/// The run as a recording for coopkin's viewer (--replay FILE, --html FILE; docs/viewer.md): the controller's cell
/// model, the joint positions the modules reported, the stage, the grasp the cooperation layer held, the measured
/// and true misalignment; the bolt in the master's tool, the nut in the slave's.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <coopkin/replay.hpp>

#include "../viewer_page.hpp"
#include "stages.hpp"

namespace bolt_nut {

using coopkin::examples::viewer_template;

/// The recording of run r, one frame every `every` ticks (and the last tick).
inline coopkin::replay::Recorder make_recording(const RunResult& r, const Scenario& s, const Options& o, int every) {
  namespace rp = coopkin::replay;
  const std::size_t n = r.log.size();
  const std::size_t step = static_cast<std::size_t>(every < 1 ? 1 : every);
  rp::Recorder rec(cell_with_continuous_nut_wrist(), n / step + 2);
  char title[160];
  std::snprintf(title, sizeof title, "bolt_nut seed %u: pitch %g mm, feed %g mm, %g ms%s", o.seed, o.pitch_mm,
                o.feed_mm, o.period_ms, r.assembled() ? ", assembled" : ", NOT assembled");
  rec.set_title(title);
  rec.set_stages({"registration", "1 start positions", "2 cooperative approach", "3 RMRC adjustment", "4 screw-in",
                  "5 release and home"});
  rp::Part bolt;  // along the master tool's z axis, from the tool origin to the nut face at the engage gap
  bolt.name = "bolt";
  bolt.shape = "cylinder";
  bolt.arm = 0;
  bolt.size = Vec3(0.005, s.engage_gap, 0.0);
  bolt.in_tool.translation() = Vec3(0, 0, s.engage_gap / 2);
  bolt.color = "#b8b8c0";
  rec.add_part(bolt);
  rp::Part nut;  // at the slave tool's origin, its axis the slave tool's z (opposite the bolt's: eq 7)
  nut.name = "nut";
  nut.shape = "hexagon";
  nut.arm = 1;
  nut.size = Vec3(0.017, 0.008, 0.0);
  nut.in_tool.translation() = Vec3(0, 0, 0.004);
  nut.color = "#c8a040";
  rec.add_part(nut);
  auto frame = [&](std::size_t k) {
    const TickRecord& t = r.log[k];
    const TickRecord& prev = r.log[k > 0 ? k - 1 : 0];
    const double dt = k > 0 ? t.t - prev.t : s.dt;
    const Q qdm = (t.qm_read - prev.qm_read) / dt, qds = (t.qs_read - prev.qs_read) / dt;
    rp::Extras x;
    x.stage = t.stage;
    x.has_grasp = t.cooperative;
    x.grasp = t.grasp;
    x.misalignment = t.misalignment;
    x.true_misalignment = t.true_misalignment;
    rec.record(t.t, t.qm_read, qdm, t.qs_read, qds, x);
  };
  for (std::size_t k = 0; k < n; k += step) frame(k);
  if (n > 0 && (n - 1) % step != 0) frame(n - 1);  // the last tick
  return rec;
}

/// Ticks per frame for a replay at `rate_hz` frames per second of simulated time: round(1 / (rate_hz dt)), at
/// least 1 (one frame per tick). A rate so low that no second frame falls in the longest run gives its first and
/// last tick only.
inline int replay_every(double rate_hz, double dt) {
  const double every = std::round(1.0 / (rate_hz * dt));
  const double most = kMaxStageSeconds * 8 / dt;  // more ticks than any run has
  return !(every >= 1) ? 1 : every >= most ? static_cast<int>(std::min(most, 2e9)) : static_cast<int>(every);
}

}  // namespace bolt_nut
