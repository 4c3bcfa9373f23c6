// SPDX-License-Identifier: BSD-3-Clause
// A run-time controller shaped as ros2_control's (on_configure, then update(time, period) per tick), without ROS:
// one URDF holds both arms (ABB YuMi: two 7-joint arms on one body), loaded once at configure time, with the pair
// and the solver built there; then a 1 kHz loop of one call per tick. The right arm (master) follows its plan, the
// left arm (slave) is solved from it so that the part they hold stays held. Every tick's heap allocations are
// counted (a counting malloc, as a real-time checker does) and must be 0.
//   08_runtime_controller CELL.urdf       (the test suite passes tests/data/robots/abb_yumi.urdf)
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <exception>
#include <optional>
#include <string>

#include <coopkin/coopkin.hpp>
#include <coopkin/urdf.hpp>

// ---- the allocation counter: every malloc of the process while `counting` is set ---------------------------------
extern "C" void* __libc_malloc(std::size_t);
namespace {
std::atomic<long> allocations{0};
std::atomic<bool> counting{false};
}  // namespace
extern "C" void* malloc(std::size_t n) {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}

namespace {
using coopkin::ArmState;
using Pair = coopkin::CooperativePair<double, Eigen::Dynamic, Eigen::Dynamic>;
using Vec = Eigen::VectorXd;

/// The controller. on_configure allocates and may throw; update does neither.
class CooperativeController {
 public:
  /// Load the cell, map the joints by name, build the pair and the solver, size the state (configure time).
  void on_configure(const std::string& urdf) {
    const coopkin::UrdfModel cell = coopkin::load_urdf_model(urdf);
    // Master: the right arm; slave: the left arm. Both bases are the body; O2_T_O1 comes from the file.
    const Pair pair = cell.pair({"yumi_body", "gripper_r_base"}, {"yumi_body", "gripper_l_base"});
    solver_.emplace(pair);
    const auto& m = pair.master();
    const auto& s = pair.slave();
    std::printf("configured '%s': master %d joints (%s ... %s), slave %d joints; the slave's elbow is joint %d\n",
                cell.name().c_str(), m.size(), m.joint_name(0).c_str(), m.joint_name(m.size() - 1).c_str(), s.size(),
                s.joint_index("yumi_joint_4_l"));
    master_ = ArmState<double, Eigen::Dynamic>(m.size());
    slave_ = ArmState<double, Eigen::Dynamic>(s.size());
    q_master_start_.resize(m.size());
    q_master_start_ << 0.6, -1.2, -0.8, 0.5, 1.0, 0.4, 0.2;  // right arm in front of the body
    slave_.q << -0.6, -1.2, 0.8, 0.5, -1.0, 0.4, -0.2;       // left arm, roughly mirrored
    master_.q = q_master_start_;
    // The held part: the grasp that closes the chain here (left flange in right flange coordinates, rigid).
    grasp_ = coopkin::closing_grasp(pair, ArmState(master_.q), ArmState(slave_.q));
    options_.pose_gain = 20;  // [1/s] pulls integration drift back
  }

  /// One tick at `time` [s], `period` [s] after the last: sample the master's plan, solve the slave, integrate.
  coopkin::Status update(double time, double period) noexcept {
    // The master's plan: joint i moves by a_i (1 - cos(w t)), from rest, at 0.25 Hz (q, qdot, qddot).
    const double w = 2 * coopkin::pi<double> * 0.25;
    for (Eigen::Index i = 0; i < master_.q.size(); ++i) {
      const double a = (i % 2 == 0 ? 0.1 : 0.08);  // [rad]
      master_.q(i) = q_master_start_(i) + a * (1 - std::cos(w * time));
      master_.qdot(i) = a * w * std::sin(w * time);
      master_.qddot(i) = a * w * w * std::cos(w * time);
    }
    const auto& r = solver_->rates(master_, slave_, grasp_, options_);
    if (!coopkin::usable(r.status)) return r.status;
    // The slave's command: the velocity solution (eq 11 with pose feedback), integrated by a position-controlled
    // drive; qdot and qddot are this tick's rates (the state the next tick's acceleration is taken at).
    slave_.q += period * r.qdot;
    slave_.qdot = r.qdot;
    slave_.qddot = r.qddot;
    worst_closure_ = std::max(worst_closure_, r.diagnostics.closure_position);
    if (!r.limits.none() && limit_ticks_++ == 0) first_limit_ = r.limits.first();
    open_ticks_ += r.closed ? 0 : 1;
    return r.status;
  }

  double worst_closure() const { return worst_closure_; }
  int limit_ticks() const { return limit_ticks_; }
  int first_limit() const { return first_limit_; }
  int open_ticks() const { return open_ticks_; }

 private:
  // Built in on_configure; std::optional keeps the solver in the controller (its buffers are its own).
  std::optional<coopkin::SlaveSolver<double, Eigen::Dynamic, Eigen::Dynamic>> solver_;
  ArmState<double, Eigen::Dynamic> master_, slave_;
  Vec q_master_start_;
  coopkin::Grasp<double> grasp_;
  coopkin::CooperationOptions<double> options_;
  double worst_closure_ = 0;
  int limit_ticks_ = 0, open_ticks_ = 0, first_limit_ = -1;
};
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s CELL.urdf (e.g. tests/data/robots/abb_yumi.urdf)\n", argv[0]);
    return 2;
  }
  CooperativeController controller;
  try {
    controller.on_configure(argv[1]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "configure failed: %s\n", e.what());
    return 1;
  }
  const double period = 0.001;  // 1 kHz
  const int ticks = 4000;       // 4 s
  long worst_allocations = 0;
  for (int k = 0; k < ticks; ++k) {
    allocations = 0;
    counting = true;
    const coopkin::Status st = controller.update(k * period, period);
    counting = false;
    worst_allocations = std::max(worst_allocations, allocations.load());
    if (!coopkin::usable(st)) {
      std::fprintf(stderr, "tick %d: %s\n", k, coopkin::to_string(st));
      return 1;
    }
  }
  std::printf(
      "%d ticks at 1 kHz: at most %ld heap allocations per tick; worst closure %.2e m; %d ticks over a "
      "limit, %d open\n",
      ticks, worst_allocations, controller.worst_closure(), controller.limit_ticks(), controller.open_ticks());
  if (controller.limit_ticks() > 0) std::printf("the first flagged joint: %d\n", controller.first_limit());
  return worst_allocations == 0 && controller.open_ticks() == 0 && controller.limit_ticks() == 0 ? 0 : 1;
}
