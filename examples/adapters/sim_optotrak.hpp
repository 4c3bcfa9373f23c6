// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file sim_optotrak.hpp
/// A simulated Optotrak: frames at a fixed rate, a latency, Gaussian noise (default 0.1 mm RMS, the paper's
/// stated precision, as the 3D RMS of the error vector), random dropouts (reported exactly as NDI's BAD_FLOAT
/// would be, through from_ndi), and a camera frame that is not the robot's (camera_T_world), so a program must
/// register it before use.

#include <cmath>
#include <functional>
#include <random>

#include <Eigen/Geometry>

#include "optotrak.hpp"

namespace coopkin {
namespace adapters {
namespace optotrak {

struct SimulatorOptions {
  double noise_rms{1e-4};                                           ///< [m] 3D RMS of the position error of each marker
  double frame_rate{100.0};                                         ///< [Hz]
  double latency{0.01};                                             ///< [s] from capture to availability
  double dropout{0.0};                                              ///< probability that a marker is missing in a frame
  Eigen::Isometry3d camera_T_world{Eigen::Isometry3d::Identity()};  ///< where the camera really is
  unsigned seed{1u};
};

class SimulatedOptotrak : public MarkerSource {
 public:
  /// scene(t, out) writes the true world positions of the markers at time t and returns their number.
  using Scene = std::function<int(double t, std::array<Eigen::Vector3d, kMaxMarkers>& out)>;
  /// The largest frame number (the frame counter is 32 bits).
  static constexpr std::uint32_t kMaxFrame = 0xFFFFFFFFu;

  SimulatedOptotrak(Scene scene, const SimulatorOptions& o = {}) : scene_(std::move(scene)), o_(o), rng_(o.seed) {}

  /// The newest frame captured at or before now - latency; the scene is asked for the markers at the capture time,
  /// and a frame read again is the same frame (its noise and dropouts are drawn once). False, with `out` untouched,
  /// when there is none: before the first frame is available, for a `now` that is NaN or infinite, when the frame
  /// number would not fit the 32-bit frame counter (frames are numbered 0 .. kMaxFrame = 2^32 - 1; at 100 Hz that is
  /// 497 days, so the simulated run ends there and `now` beyond it has no frame), and for a frame_rate or latency that
  /// is not a finite number (frame_rate > 0, latency >= 0). Every conversion is range-checked first: no input reaches
  /// an undefined float -> integer cast.
  bool latest(double now, MarkerFrame& out) override {
    if (!std::isfinite(now) || !std::isfinite(o_.frame_rate) || !(o_.frame_rate > 0) || !std::isfinite(o_.latency) ||
        !(o_.latency >= 0))
      return false;
    const double t_avail = now - o_.latency;
    if (!(t_avail >= 0)) return false;
    const double index = std::floor(t_avail * o_.frame_rate);
    if (!(index <= double(kMaxFrame))) return false;  // also false for an overflow to +inf
    const auto frame = static_cast<std::uint32_t>(index);
    if (have_last_ && last_.frame_number == frame) {  // the same frame again: the same noise and dropouts
      out = last_;
      return true;
    }
    const double t_capture = double(frame) / o_.frame_rate;
    std::array<Eigen::Vector3d, kMaxMarkers> truth;
    const int n = scene_(t_capture, truth);
    float raw[3 * kMaxMarkers];
    std::normal_distribution<double> g(0.0, o_.noise_rms / std::sqrt(3.0));
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < n && i < kMaxMarkers; ++i) {
      const Eigen::Vector3d c = o_.camera_T_world * truth[static_cast<std::size_t>(i)];
      const bool drop = o_.dropout > 0 && u(rng_) < o_.dropout;
      for (int k = 0; k < 3; ++k) raw[3 * i + k] = drop ? kBadFloat : float((c(k) + g(rng_)) * 1e3);
    }
    out = last_ = from_ndi(raw, n, frame, t_capture);
    have_last_ = true;
    return true;
  }
  const SimulatorOptions& options() const noexcept { return o_; }

 private:
  Scene scene_;
  SimulatorOptions o_;
  std::mt19937 rng_;
  MarkerFrame last_{};
  bool have_last_{false};
};

}  // namespace optotrak
}  // namespace adapters
}  // namespace coopkin
