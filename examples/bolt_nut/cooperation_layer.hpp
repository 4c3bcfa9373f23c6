// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file cooperation_layer.hpp
/// The cooperation layer (paper Section 3): it owns the controller's model of the cell (the nominal pair, with the
/// slave base as calibrated by the adjustment layer) and its gains, and solves the slave from the master every tick.
/// update(master sample, grasp, dt) is one call of slave_rates (eq 11 velocity and eqs 12-13 acceleration from one
/// factorisation, with residual feedback), then integrates the slave over the period.

#include <chrono>
#include <string>

#include "scenario.hpp"

namespace bolt_nut {

/// What the slave solve said this tick: the numerical status and the limits it flagged.
struct SolveReport {
  coopkin::Status status{coopkin::Status::ok};
  coopkin::Limit limits{coopkin::Limit::none};  ///< kinds flagged (speed, acceleration, position in the look-ahead)
  int joint{-1};                                ///< first flagged slave joint (0-based), -1 when none
  bool ok() const { return coopkin::usable(status) && limits == coopkin::Limit::none; }
  std::string text() const {
    std::string t = coopkin::to_string(status);
    if (joint >= 0)
      t +=
          std::string(", ") + coopkin::to_string(limits) + " limit flagged on slave joint " + std::to_string(joint + 1);
    return t;
  }
};

class CooperationLayer {
 public:
  using Pair = coopkin::CooperativePair<double, 6, 6>;
  CooperationLayer(const Pair& nominal, const coopkin::CooperationOptions<double>& gains)
      : pair_(nominal), gains_(gains) {}

  const Pair& pair() const { return pair_; }
  /// The slave at rest at q (a stage that starts the cooperation).
  void start(const Q& qs) {
    qs_ = qs;
    qds_.setZero();
  }
  /// One tick: the slave from the master's state at the start of the period (q, qdot, qddot) and the grasp there;
  /// the slave's state is integrated to the end of the period. When the solve is not ok the slave keeps its state.
  SolveReport update(const coopkin::ArmState<double, 6>& master, const coopkin::Grasp<double>& grasp, double dt) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = coopkin::slave_rates(pair_, master, coopkin::ArmState<double, 6>(qs_, qds_), grasp, gains_);
    solve_time_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    SolveReport st;
    st.status = r.status;
    st.joint = r.limits.first();
    st.limits = st.joint < 0 ? coopkin::Limit::none : r.limits[st.joint];
    if (st.ok()) {
      qs_ += r.qdot * dt + 0.5 * r.qddot * dt * dt;
      qds_ = r.qdot + r.qddot * dt;
    }
    return st;
  }
  /// The slave command for the end of the period [rad].
  const Q& slave() const { return qs_; }
  /// The last solve's time [s].
  double solve_time() const { return solve_time_; }
  /// A calibration update of the slave base (base frame of the master), from the adjustment layer.
  void set_slave_base(const Pose3& b) { pair_ = Pair(pair_.master(), pair_.slave(), b); }

 private:
  Pair pair_;
  coopkin::CooperationOptions<double> gains_;
  Q qs_ = Q::Zero(), qds_ = Q::Zero();
  double solve_time_ = 0;
};

}  // namespace bolt_nut
