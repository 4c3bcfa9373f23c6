// SPDX-License-Identifier: BSD-3-Clause
// 03: screwing the nut on (Stage 4 of the bolt-nut assembly). The nut must turn once while it advances one thread
// pitch: eq 16 P = v T and eq 17 w = 2 pi / T give eq 18 w = 2 pi v / P (ScrewCoupling). ScrewFeedProfile turns a
// feed of 10 mm at 1 mm/s on a 2 mm thread into the grasp r(t), theta(t) (and their derivatives) that
// slave_velocity / slave_acceleration take, here with 0.5 s speed ramps at both ends instead of the paper's
// velocity steps.
#include <cmath>
#include <cstdio>

#include "coopkin/coopkin.hpp"

int main() {
  using namespace coopkin;
  const double pitch = 0.002, feed = 0.010, speed = 0.001, ramp = 0.5;  // m, m, m/s, s
  const ScrewCoupling<double> coupling(pitch);                          // right-hand thread
  Graspd start;                                                         // nut 12 mm along the bolt axis z_T2
  start.r = Eigen::Vector3d(0, 0, 0.012);
  const ScrewFeedProfile<double> profile(coupling, start, feed, speed, ramp);
  if (!profile.valid()) {
    std::printf("profile: %s\n", to_string(profile.status()));
    return 1;
  }
  std::printf("eq 18: %.1f mm/s on a %.1f mm pitch -> %.4f rad/s; duration %.2f s\n", speed * 1e3, pitch * 1e3,
              coupling.spin_rate(speed), profile.duration());

  // The profile at a few times: fed distance, feed speed, spin rate (theta_dot < 0: a right-hand thread turns the
  // nut clockwise about z_T2 as it approaches) and turns so far. r_z = 12 mm - fed.
  std::printf("   t [s]   fed [mm]  v [mm/s]  theta_dot [rad/s]  turns   r_z [mm]\n");
  const double times[] = {0.0, 0.25, 0.5, 1.0, 2.5, 5.0, 7.5, 10.0, 10.25, 10.5, 11.0};
  for (const double t : times) {
    const Graspd g = profile.grasp(t);
    const double turns = (start.theta - g.theta) / (2 * pi<double>);
    std::printf("  %6.2f   %8.4f  %8.4f  %17.4f  %6.3f   %7.4f\n", t, profile.fed(t) * 1e3,
                profile.master_feed_speed(t) * 1e3, g.theta_dot + 0.0 /* -0 -> 0 */, turns, g.r.z() * 1e3);
  }

  // Checks: the whole feed is fed, the nut turned feed / pitch = 5 times, and eq 18 holds while cruising.
  const Graspd end = profile.grasp(profile.duration());
  const double fed_end = profile.fed(profile.duration());
  const double turns_end = (start.theta - end.theta) / (2 * pi<double>);
  const Graspd cruise = profile.grasp(5.0);
  const bool ok = std::abs(fed_end - feed) < 1e-12 && std::abs(turns_end - feed / pitch) < 1e-9 &&
                  std::abs(coupling.turns(fed_end) - feed / pitch) < 1e-9 &&
                  std::abs(-cruise.theta_dot - 2 * pi<double> * speed / pitch) < 1e-9 && end.theta_dot == 0;
  std::printf("end: fed %.6f mm (feed %.1f mm), %.6f turns (feed / pitch = %.1f): %s\n", fed_end * 1e3, feed * 1e3,
              turns_end, feed / pitch, ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
