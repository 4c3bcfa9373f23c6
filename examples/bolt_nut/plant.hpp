// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file plant.hpp
/// The simulated plant: the "real" arms (link lengths, joint zeros and the slave base perturbed from the nominal
/// model, seeded), twelve simulated PowerCube modules on a simulated CAN bus, and a simulated Optotrak looking at
/// marker bodies on both tools from a camera pose the controller does not know. This is the only file that knows
/// the truth: the controller sees the plant through the CanBus and MarkerSource interfaces alone, exactly as it
/// sees real hardware (and the World interface, to be told that a period passed). true_misalignment() is the
/// simulation's oracle, used to log and judge, never to control. The tracker sees the arms where they were at each
/// frame's capture time (its latency is real), and a module can be made to stop answering (--fail-module) to show
/// what the servo layer does then.

#include <array>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "../adapters/sim_optotrak.hpp"
#include "../adapters/sim_powercube.hpp"
#include "scenario.hpp"
#include "world.hpp"

namespace bolt_nut {

namespace pc = coopkin::adapters::powercube;
namespace ot = coopkin::adapters::optotrak;

/// A real arm: the nominal chain with perturbed link lengths and tool, and joint zero offsets.
struct RealArm {
  coopkin::Chain<double, 6> chain;
  Q zero_offset = Q::Zero();
  Pose3 fk(const Q& q) const { return coopkin::forward_kinematics(chain, Q(q + zero_offset)); }
};

inline RealArm perturbed_arm(const coopkin::Chain<double, 6>& nominal, std::mt19937& rng, const Scenario& s) {
  std::normal_distribution<double> len(0.0, s.link_error * s.error_scale);
  std::normal_distribution<double> zero(0.0, s.zero_error * s.error_scale);
  auto js = nominal.joints();
  for (std::size_t i : {std::size_t(2), std::size_t(3)}) {
    Pose3 o = js[i].origin();
    o.translation().y() += len(rng);
    js[i] = coopkin::Joint<double>::revolute(o, js[i].axis(), js[i].limits());
  }
  Pose3 tool = nominal.tool();
  tool.translation().y() += len(rng);
  RealArm r{coopkin::Chain<double, 6>(js, tool)};
  for (int i = 0; i < 6; ++i) r.zero_offset(i) = zero(rng);
  return r;
}

/// The simulated bus as the controller sees it: the modules' bus, except that one module can stop answering from a
/// given time on (a broken cable, a module that resets), to exercise the servo layer's reply checks.
class FaultInjectingBus : public pc::CanBus {
 public:
  using pc::CanBus::send;
  explicit FaultInjectingBus(pc::SimulatedBus& bus) : bus_(bus) {}
  void fail_module(int id, double from) { fail_id_ = id, fail_from_ = from; }
  void set_time(double t) { t_ = t; }
  bool send(const pc::CanFrame& f) override {
    error_.clear();
    return bus_.send(f);
  }
  bool receive(pc::CanFrame& f, int timeout_ms) override {
    error_.clear();
    while (bus_.receive(f, timeout_ms))
      if (!(fail_id_ > 0 && t_ >= fail_from_ && pc::reply_module(f) == fail_id_)) return true;
    return false;
  }

 private:
  pc::SimulatedBus& bus_;
  int fail_id_ = 0;
  double fail_from_ = 0, t_ = 0;
};

class SimulatedPlant : public World {
 public:
  /// Modules 1-6 are the master's joints, 7-12 the slave's, at `s.home`, with the nominal joint limits.
  SimulatedPlant(const Scenario& s, const coopkin::CooperativePair<double, 6, 6>& nominal)
      : rng_(s.seed), fault_bus_(bus_) {
    real_m_ = perturbed_arm(nominal.master(), rng_, s);
    real_s_ = perturbed_arm(nominal.slave(), rng_, s);
    std::normal_distribution<double> bp(0.0, s.base_position_error * s.error_scale),
        br(0.0, s.base_rotation_error * s.error_scale);
    real_base_ = nominal.slave_base();
    // One draw per statement: the order in which a compiler evaluates function arguments is unspecified, and the
    // seeds must give the same arms with every compiler (z, y, x: the order the numbers in the docs were drawn in).
    Vec3 dp, dr;
    for (int i = 2; i >= 0; --i) dp(i) = bp(rng_);
    for (int i = 2; i >= 0; --i) dr(i) = br(rng_);
    real_base_.translation() += dp;
    real_base_.linear() = (Eigen::AngleAxisd(dr.x(), Vec3::UnitX()) * Eigen::AngleAxisd(dr.y(), Vec3::UnitY()) *
                           Eigen::AngleAxisd(dr.z(), Vec3::UnitZ()))
                              .toRotationMatrix() *
                          real_base_.linear();
    for (int arm = 0; arm < 2; ++arm)
      for (int i = 0; i < 6; ++i) {
        const auto& l = (arm == 0 ? nominal.master() : nominal.slave()).joint(i).limits();
        const float lo = std::isfinite(l.lower) ? float(l.lower) : -1e6f;
        const float hi = std::isfinite(l.upper) ? float(l.upper) : 1e6f;
        bus_.add(
            pc::SimulatedModule(1 + 6 * arm + i, lo, hi, float(l.velocity), float(l.acceleration), float(s.home(i))));
      }
    qm_ = qs_ = s.home;
    // Two seconds of history at most (pruned to the last second when it reaches two): allocated once, here.
    history_.reserve(static_cast<std::size_t>(std::ceil(2.0 / s.dt)) + 8);
    history_.push_back({0.0, qm_, qs_});
    if (s.fail_module > 0) fault_bus_.fail_module(s.fail_module, s.fail_at);
    ot::SimulatorOptions so;
    so.noise_rms = s.noise_rms;
    so.dropout = s.dropout;
    so.frame_rate = s.tracker_rate;
    so.latency = s.tracker_latency;
    so.seed = s.seed * 7919u + 1u;
    so.camera_T_world = s.camera_T_world;
    tracker_ = std::make_unique<ot::SimulatedOptotrak>(
        [this](double t_capture, std::array<Vec3, ot::kMaxMarkers>& out) {
          const Joints& j = at(t_capture);
          const Pose3 Tm = real_m_.fk(j.qm), Ts = real_base_ * real_s_.fk(j.qs);
          const auto body = marker_body();
          for (int i = 0; i < 4; ++i) {
            out[static_cast<std::size_t>(i)] = Tm * Vec3(body.col(i));
            out[static_cast<std::size_t>(4 + i)] = Ts * Vec3(body.col(i));
          }
          return 8;
        },
        so);
  }

  /// The bus the controller is given (the simulated modules, with the injected fault if any).
  pc::CanBus& bus() { return fault_bus_; }
  ot::MarkerSource& tracker() { return *tracker_; }
  /// With real modules (--can) the simulated tracker follows the joint positions they report instead.
  void follow_reported_joints(bool on) { follow_ = on; }

  /// One period: the modules move (10 substeps) and the tracker will see where they are; with --can the arms are
  /// where the real modules reported them.
  void period_elapsed(double dt, const Q& qm_reported, const Q& qs_reported) override {
    if (follow_) {
      if (qm_reported.allFinite()) qm_ = qm_reported;
      if (qs_reported.allFinite()) qs_ = qs_reported;
    } else {
      constexpr int substeps = 10;
      for (int k = 0; k < substeps; ++k) bus_.step(float(dt / substeps));
      for (int i = 0; i < 6; ++i) {
        qm_(i) = bus_.module(1 + i)->position();
        qs_(i) = bus_.module(7 + i)->position();
      }
    }
    t_ += dt;
    fault_bus_.set_time(t_);
    if (history_.front().t <= t_ - 2.0) {  // one second is plenty: drop what is older, keep the sample at its start
      std::size_t keep = 0;
      while (keep + 2 < history_.size() && history_[keep + 1].t <= t_ - 1.0) ++keep;
      history_.erase(history_.begin(), history_.begin() + static_cast<std::ptrdiff_t>(keep));
    }
    history_.push_back({t_, qm_, qs_});
  }

  /// The oracle: the true bolt/nut axis misalignment (eq 19) of the real arms now [m].
  double true_misalignment() const override {
    return coopkin::axis_misalignment(real_m_.fk(qm_), Pose3(real_base_ * real_s_.fk(qs_))).offset;
  }

 private:
  struct Joints {
    double t;
    Q qm, qs;
  };
  /// Where the arms were at time t (the newest sample at or before t).
  const Joints& at(double t) const {
    for (auto it = history_.rbegin(); it != history_.rend(); ++it)
      if (it->t <= t + 1e-12) return *it;
    return history_.front();
  }

  std::mt19937 rng_;
  RealArm real_m_, real_s_;
  Pose3 real_base_;
  Q qm_, qs_;
  pc::SimulatedBus bus_;
  FaultInjectingBus fault_bus_;
  std::unique_ptr<ot::SimulatedOptotrak> tracker_;
  std::vector<Joints> history_;
  double t_ = 0;
  bool follow_ = false;
};

}  // namespace bolt_nut
