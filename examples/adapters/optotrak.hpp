// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file optotrak.hpp
/// A thin interface to an optical tracker returning timestamped 3D marker positions (metres, tracker frame), with
/// missing markers flagged, plus the NDI Optotrak binding (compiled only with COOPKIN_WITH_NDI_OAPI and NDI's SDK)
/// and a simulator (sim_optotrak.hpp). Facts: the project's research/powercube.md section 3.

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include <Eigen/Core>

namespace coopkin {
namespace adapters {
namespace optotrak {

constexpr int kMaxMarkers = 16;

/// NDI's OAPI reports a missing marker with every coordinate = BAD_FLOAT (-3.697314e28); a coordinate is valid iff
/// it is greater than MAX_NEGATIVE (-3.0e28).
constexpr float kBadFloat = -3.697314E28f;
constexpr float kMaxNegative = -3.0E28f;
inline bool ndi_coordinate_valid(float x) noexcept { return x > kMaxNegative && std::isfinite(x); }

/// Every marker missing: NaN coordinates (Eigen leaves a vector uninitialised otherwise).
inline std::array<Eigen::Vector3d, kMaxMarkers> missing_markers() noexcept {
  std::array<Eigen::Vector3d, kMaxMarkers> p;
  for (auto& v : p) v.setConstant(std::numeric_limits<double>::quiet_NaN());
  return p;
}

/// One tracker frame. positions are in metres in the tracker (camera) frame; a missing marker has its bit clear in
/// `valid` and NaN coordinates.
struct MarkerFrame {
  std::uint32_t frame_number{0};
  double timestamp{0};  ///< [s] time the frame was captured (tracker clock mapped to the host clock)
  int count{0};         ///< markers in the frame
  std::uint32_t valid{0};
  std::array<Eigen::Vector3d, kMaxMarkers> positions = missing_markers();
  bool has(int i) const noexcept { return i >= 0 && i < count && (valid & (1u << i)); }
};

/// Map a raw NDI Position3d array (x, y, z in mm, BAD_FLOAT when missing) to a MarkerFrame.
inline MarkerFrame from_ndi(const float* xyz_mm, int n_markers, std::uint32_t frame_number, double timestamp) noexcept {
  MarkerFrame f;
  f.frame_number = frame_number;
  f.timestamp = timestamp;
  f.count = n_markers < kMaxMarkers ? n_markers : kMaxMarkers;
  for (int i = 0; i < f.count; ++i) {
    const float x = xyz_mm[3 * i], y = xyz_mm[3 * i + 1], z = xyz_mm[3 * i + 2];
    if (ndi_coordinate_valid(x) && ndi_coordinate_valid(y) && ndi_coordinate_valid(z)) {
      f.valid |= (1u << i);
      f.positions[static_cast<std::size_t>(i)] = Eigen::Vector3d(x, y, z) * 1e-3;
    } else {
      f.positions[static_cast<std::size_t>(i)].setConstant(std::numeric_limits<double>::quiet_NaN());
    }
  }
  return f;
}

/// What the controller needs from a tracker.
class MarkerSource {
 public:
  virtual ~MarkerSource() = default;
  /// The newest frame available at host time `now` [s]; false when none is available yet, and false (never undefined
  /// behaviour) for a `now` the source has no frame for (NaN, infinite, beyond its frame counter).
  virtual bool latest(double now, MarkerFrame& out) = 0;
};

#ifdef COOPKIN_WITH_NDI_OAPI
}  // namespace optotrak
}  // namespace adapters
}  // namespace coopkin
#include <ndopto.h>
#include <thread>
#include <chrono>
namespace coopkin {
namespace adapters {
namespace optotrak {

/// The real Optotrak 3020 through NDI's OAPI, in the order of NDI's sample2.c:
/// TransputerLoadSystem("system") -> (1 s) -> TransputerInitializeSystem(OPTO_LOG_ERRORS_FLAG) ->
/// OptotrakSetProcessingFlags(OPTO_LIB_POLL_REAL_DATA | OPTO_CONVERT_ON_HOST | OPTO_RIGID_ON_HOST) ->
/// OptotrakLoadCameraParameters("standard") -> OptotrakSetupCollection(...) -> OptotrakActivateMarkers() ->
/// DataGetLatest3D(...) per frame -> OptotrakDeActivateMarkers() -> TransputerShutdownSystem().
class OptotrakOapi : public MarkerSource {
 public:
  OptotrakOapi(int markers, float frame_rate_hz = 100.0f, float marker_rate_hz = 2500.0f) : markers_(markers) {
    ok_ = TransputerLoadSystem(const_cast<char*>("system")) == OPTO_NO_ERROR_CODE;
    std::this_thread::sleep_for(std::chrono::seconds(1));
    ok_ = ok_ && TransputerInitializeSystem(OPTO_LOG_ERRORS_FLAG) == OPTO_NO_ERROR_CODE;
    ok_ = ok_ && OptotrakSetProcessingFlags(OPTO_LIB_POLL_REAL_DATA | OPTO_CONVERT_ON_HOST | OPTO_RIGID_ON_HOST) ==
                     OPTO_NO_ERROR_CODE;
    ok_ = ok_ && OptotrakLoadCameraParameters(const_cast<char*>("standard")) == OPTO_NO_ERROR_CODE;
    ok_ = ok_ && OptotrakSetupCollection(markers, frame_rate_hz, marker_rate_hz, 30, 160, 0, 0.35f, 7.0f, 1.0f, 0.0f,
                                         OPTOTRAK_BUFFER_RAW_FLAG) == OPTO_NO_ERROR_CODE;
    ok_ = ok_ && OptotrakActivateMarkers() == OPTO_NO_ERROR_CODE;
  }
  ~OptotrakOapi() override {
    OptotrakDeActivateMarkers();
    TransputerShutdownSystem();
  }
  bool ok() const noexcept { return ok_; }
  bool latest(double now, MarkerFrame& out) override {
    unsigned int frame = 0, elements = 0, flags = 0;
    Position3d buf[kMaxMarkers];
    if (!ok_ || DataGetLatest3D(&frame, &elements, &flags, buf) != OPTO_NO_ERROR_CODE) return false;
    float raw[3 * kMaxMarkers];
    for (int i = 0; i < markers_ && i < kMaxMarkers; ++i) {
      raw[3 * i] = buf[i].x;
      raw[3 * i + 1] = buf[i].y;
      raw[3 * i + 2] = buf[i].z;
    }
    out = from_ndi(raw, markers_, frame, now);
    return true;
  }

 private:
  int markers_;
  bool ok_{false};
};
#endif  // COOPKIN_WITH_NDI_OAPI

}  // namespace optotrak
}  // namespace adapters
}  // namespace coopkin
