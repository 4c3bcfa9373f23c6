// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file solvers.hpp
/// Solver objects: the per-tick solves with every buffer sized once, at configure time, so that chains of run-time
/// size (load_urdf, Eigen::Dynamic) allocate nothing per call (ros2_control's on_configure / update split; KDL's
/// solver objects). Each holds its own copy of the model and the last result; it answers exactly what the free
/// function of the same name answers, bit for bit. One solver per thread: a call writes its buffers.

#include "cooperation.hpp"
#include "dual_task.hpp"
#include "ik.hpp"
#include "rmrc.hpp"

namespace coopkin {

/// slave_rates, slave_velocity and slave_acceleration (eqs 8-13) on one pair, allocation-free after construction.
/// Frames, units, statuses and `closed` as the free functions (states of the wrong size: invalid_input, zero
/// outputs); the result is held by the solver until its next call of the same kind.
template <typename Scalar, int NM, int NS>
class SlaveSolver {
 public:
  using Pair = CooperativePair<Scalar, NM, NS>;  ///< the model

  /// Copies the pair and sizes every buffer for its chains (allocates; configure time).
  explicit SlaveSolver(const Pair& pair) : pair_(pair) {
    const Eigen::Index nm = pair_.master().size(), ns = pair_.slave().size();
    ws_.reserve(nm, ns);
    rates_.qdot.setZero(ns);
    rates_.qddot.setZero(ns);
    rates_.limits.reset(static_cast<int>(ns));
    velocity_.qdot.setZero(ns);
    velocity_.limits.reset(static_cast<int>(ns));
    acceleration_.qddot.setZero(ns);
    acceleration_.limits.reset(static_cast<int>(ns));
    unused_.setZero(ns);
  }

  /// The pair the solver was built for.
  const Pair& pair() const noexcept { return pair_; }

  /// slave_rates(pair(), master, slave, grasp, options): eq 11's qdot and eqs 12-13's qddot from one factorisation.
  /// \param master master state (q, qdot, qddot), pair().master().size() entries each
  /// \param slave slave state (q, qdot; qddot is not read), pair().slave().size() entries each
  /// \param grasp slave tool in master tool coordinates and its derivatives, in T2
  /// \param options damping, feedback gains, limit checks, closure tolerance
  /// \return the result, valid until the next rates() call
  const SlaveRatesResult<Scalar, NS>& rates(const ArmState<Scalar, NM>& master, const ArmState<Scalar, NS>& slave,
                                            const Grasp<Scalar>& grasp,
                                            const CooperationOptions<Scalar>& options = {}) noexcept {
    return solve_rates(master, slave, grasp, options, detail::NullSpaceInput<Scalar, NS>{});
  }

  /// slave_rates(pair(), master, slave, grasp, z, z_dot, options): as rates(), with a secondary joint velocity z and
  /// its rate z_dot in the null space of a redundant slave's J_s (no effect for a 6-joint slave).
  /// \param z secondary joint velocity [rad/s or m/s], pair().slave().size() entries
  /// \param z_dot its time derivative [rad/s^2 or m/s^2], pair().slave().size() entries
  /// \return the result, valid until the next rates() call
  const SlaveRatesResult<Scalar, NS>& rates(const ArmState<Scalar, NM>& master, const ArmState<Scalar, NS>& slave,
                                            const Grasp<Scalar>& grasp, const JointVector<Scalar, NS>& z,
                                            const JointVector<Scalar, NS>& z_dot,
                                            const CooperationOptions<Scalar>& options = {}) noexcept {
    return solve_rates(master, slave, grasp, options, detail::NullSpaceInput<Scalar, NS>{&z, &z_dot});
  }

  /// slave_velocity(pair(), master, slave, grasp, options): eq 11 (slave.qdot and qddot are not read).
  /// \return the result, valid until the next velocity() call
  const VelocityResult<Scalar, NS>& velocity(const ArmState<Scalar, NM>& master, const ArmState<Scalar, NS>& slave,
                                             const Grasp<Scalar>& grasp,
                                             const CooperationOptions<Scalar>& options = {}) noexcept {
    return solve_velocity(master, slave, grasp, options, nullptr);
  }

  /// slave_velocity(pair(), master, slave, grasp, z, options): as velocity(), with a secondary joint velocity z in
  /// the null space of a redundant slave's J_s (options without a default: `velocity(m, s, g, {})` means them).
  /// \param z secondary joint velocity [rad/s or m/s], pair().slave().size() entries
  /// \return the result, valid until the next velocity() call
  const VelocityResult<Scalar, NS>& velocity(const ArmState<Scalar, NM>& master, const ArmState<Scalar, NS>& slave,
                                             const Grasp<Scalar>& grasp, const JointVector<Scalar, NS>& z,
                                             const CooperationOptions<Scalar>& options) noexcept {
    return solve_velocity(master, slave, grasp, options, &z);
  }

  /// slave_acceleration(pair(), master, slave, grasp, options): eqs 12-13 at the slave state (q, qdot).
  /// \return the result, valid until the next acceleration() call
  const AccelerationResult<Scalar, NS>& acceleration(const ArmState<Scalar, NM>& master,
                                                     const ArmState<Scalar, NS>& slave, const Grasp<Scalar>& grasp,
                                                     const CooperationOptions<Scalar>& options = {}) noexcept {
    acceleration_.diagnostics = Diagnostics<Scalar>{};
    Scalar unused_residual{0};
    acceleration_.status = detail::solve_slave<detail::kAccelerationLevel, Scalar, NM, NS>(
        pair_, master.q, master.qdot, master.qddot, slave.q, slave.qdot, grasp, options,
        detail::SlaveOutputs<Scalar, NS>{unused_, acceleration_.qddot, acceleration_.limits,
                                         acceleration_.diagnostics, unused_residual, acceleration_.closed},
        ws_);
    return acceleration_;
  }

 private:
  Pair pair_;
  detail::SlaveScratch<Scalar, NM, NS> ws_;
  SlaveRatesResult<Scalar, NS> rates_;
  VelocityResult<Scalar, NS> velocity_;
  AccelerationResult<Scalar, NS> acceleration_;
  JointVector<Scalar, NS> unused_;  ///< the level a call does not solve

  const SlaveRatesResult<Scalar, NS>& solve_rates(const ArmState<Scalar, NM>& master,
                                                  const ArmState<Scalar, NS>& slave, const Grasp<Scalar>& grasp,
                                                  const CooperationOptions<Scalar>& options,
                                                  detail::NullSpaceInput<Scalar, NS> null_in) noexcept {
    rates_.diagnostics = Diagnostics<Scalar>{};
    rates_.status = detail::solve_slave<detail::kVelocityLevel | detail::kAccelerationLevel, Scalar, NM, NS>(
        pair_, master.q, master.qdot, master.qddot, slave.q, slave.qdot, grasp, options,
        detail::SlaveOutputs<Scalar, NS>{rates_.qdot, rates_.qddot, rates_.limits, rates_.diagnostics,
                                         rates_.diagnostics.acceleration_residual_norm, rates_.closed},
        ws_, null_in);
    return rates_;
  }

  const VelocityResult<Scalar, NS>& solve_velocity(const ArmState<Scalar, NM>& master,
                                                   const ArmState<Scalar, NS>& slave, const Grasp<Scalar>& grasp,
                                                   const CooperationOptions<Scalar>& options,
                                                   const JointVector<Scalar, NS>* z) noexcept {
    velocity_.diagnostics = Diagnostics<Scalar>{};
    Scalar unused_residual{0};
    velocity_.status = detail::solve_slave<detail::kVelocityLevel, Scalar, NM, NS>(
        pair_, master.q, master.qdot, master.qdot, slave.q, slave.q, grasp, options,
        detail::SlaveOutputs<Scalar, NS>{velocity_.qdot, unused_, velocity_.limits, velocity_.diagnostics,
                                         unused_residual, velocity_.closed},
        ws_, detail::NullSpaceInput<Scalar, NS>{z, nullptr});
    return velocity_;
  }
};

/// dual_task_rates (the symmetric formulation) on one pair, allocation-free after construction. Frames, units,
/// statuses and `closed` as dual_task_rates; the result is held by the solver until its next call.
template <typename Scalar, int NM, int NS>
class DualTaskSolver {
 public:
  using Pair = CooperativePair<Scalar, NM, NS>;  ///< the model

  /// Copies the pair and sizes every buffer for its chains (allocates; configure time).
  explicit DualTaskSolver(const Pair& pair) : pair_(pair) {
    const Eigen::Index nm = pair_.master().size(), ns = pair_.slave().size();
    ws_.reserve(nm, ns);
    rates_.master.qdot.setZero(nm);
    rates_.master.qddot.setZero(nm);
    rates_.master.limits.reset(static_cast<int>(nm));
    rates_.slave.qdot.setZero(ns);
    rates_.slave.qddot.setZero(ns);
    rates_.slave.limits.reset(static_cast<int>(ns));
  }

  /// The pair the solver was built for.
  const Pair& pair() const noexcept { return pair_; }

  /// dual_task_rates(pair(), master, slave, command, options): both arms' rates from one factorisation.
  /// \param master master state (q, qdot; qddot is not read), pair().master().size() entries each
  /// \param slave slave state (q, qdot; qddot is not read), pair().slave().size() entries each
  /// \param command commanded absolute (O2) and relative (T2) motion
  /// \param options damping, gains, limit checks, null-space objective, weights, alignment, closure tolerance
  /// \return the result, valid until the next rates() call
  const DualTaskRatesResult<Scalar, NM, NS>& rates(const ArmState<Scalar, NM>& master, const ArmState<Scalar, NS>& slave,
                                             const DualTaskMotion<Scalar>& command,
                                             const DualTaskOptions<Scalar>& options = {}) noexcept {
    rates_.status = detail::dual_task_solve(pair_, master, slave, command, options, rates_, ws_);
    return rates_;
  }

 private:
  Pair pair_;
  detail::DualScratch<Scalar, NM, NS> ws_;
  DualTaskRatesResult<Scalar, NM, NS> rates_;
};

/// rmrc_step (eq 15) on one chain, allocation-free after construction. Frames, units and statuses as rmrc_step;
/// the result is held by the solver until its next call.
template <typename Scalar, int N>
class RmrcSolver {
 public:
  /// Copies the chain and sizes every buffer for it (allocates; configure time).
  explicit RmrcSolver(const Chain<Scalar, N>& chain) : chain_(chain) {
    const Eigen::Index n = chain_.size();
    ws_.reserve(n);
    step_.dq.setZero(n);
    step_.q_next.setZero(n);
    step_.limits.reset(static_cast<int>(n));
  }

  /// The chain the solver was built for.
  const Chain<Scalar, N>& chain() const noexcept { return chain_; }

  /// rmrc_step(chain(), q, error, options): one damped, bounded increment towards the error.
  /// \param q joint values, chain().size() entries
  /// \param error [dp; dphi] in the chain's base frame (m, rad)
  /// \param options gain, damping, step bounds, clamps
  /// \return the step, valid until the next step() call
  template <typename DQ>
  const RmrcStepResult<Scalar, N>& step(const Eigen::MatrixBase<DQ>& q, const Vector6<Scalar>& error,
                                  const RmrcOptions<Scalar>& options = {}) noexcept {
    step_.status = detail::rmrc_solve(chain_, q, error, options, step_, ws_);
    return step_;
  }

 private:
  Chain<Scalar, N> chain_;
  detail::RmrcScratch<Scalar, N> ws_;
  RmrcStepResult<Scalar, N> step_;
};

/// inverse_kinematics on one chain, allocation-free after construction (restarts included). Frames, units and
/// statuses as inverse_kinematics; the result is held by the solver until its next call. In a control tick pass
/// options.max_restarts = 0 (a restart's answer may lie far from the seed) and bound max_total_iterations.
template <typename Scalar, int N>
class IkSolver {
 public:
  /// Copies the chain and sizes every buffer for it (allocates; configure time).
  explicit IkSolver(const Chain<Scalar, N>& chain) : chain_(chain) {
    const Eigen::Index n = chain_.size();
    ws_.reserve(n);
    result_.q.setZero(n);
    result_.limits.reset(static_cast<int>(n));
    result_.at_limit.reset(static_cast<int>(n));
  }

  /// The chain the solver was built for.
  const Chain<Scalar, N>& chain() const noexcept { return chain_; }

  /// inverse_kinematics(chain(), seed, target_pose, options).
  /// \param seed joint values to start from, chain().size() entries
  /// \param target_pose the tool frame wanted, in the chain's base frame
  /// \param options tolerances, iteration and restart bounds, limits
  /// \return the result, valid until the next solve() call
  template <typename DSeed>
  const IkResult<Scalar, N>& solve(const Eigen::MatrixBase<DSeed>& seed, const Pose<Scalar>& target_pose,
                                   const IkOptions<Scalar>& options = {}) noexcept {
    result_.status = detail::ik_solve(chain_, target_pose, seed, options, result_, ws_);
    return result_;
  }

 private:
  Chain<Scalar, N> chain_;
  detail::IkScratch<Scalar, N> ws_;
  IkResult<Scalar, N> result_;
};

}  // namespace coopkin
