// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file solvers.hpp
/// Solver objects: the per-tick solves with every buffer sized once, at configure time, so that chains of run-time
/// size (load_urdf, Eigen::Dynamic) allocate nothing per call (ros2_control's on_configure / update split; KDL's
/// solver objects). Each holds its own copy of the model and the last result; it answers exactly what the free
/// function of the same name answers, bit for bit. One solver per thread: a call writes its buffers.

#include <cstddef>
#include <type_traits>

#include "cooperation.hpp"
#include "dual_task.hpp"
#include "ik.hpp"
#include "rmrc.hpp"

namespace coopkin {

namespace detail {

/// Fixed-size copy of a run-time-sized chain when it has K joints (the bool says whether it had).
template <typename Scalar, int K, int N>
bool fixed_copy(const Chain<Scalar, N>& chain, Chain<Scalar, K>& out) noexcept {
  if (chain.size() != K) return false;
  typename Chain<Scalar, K>::Joints js{};
  for (int i = 0; i < K; ++i) js[static_cast<std::size_t>(i)] = chain.joint(i);
  out = Chain<Scalar, K>(js, chain.tool());
  return true;
}

/// Fixed-size copy of a run-time-sized pair when its chains have KM and KS joints (the bool says whether they had).
template <typename Scalar, int KM, int KS, int NM, int NS>
bool fixed_pair_copy(const CooperativePair<Scalar, NM, NS>& p, CooperativePair<Scalar, KM, KS>& out) {
  Chain<Scalar, KM> m;
  Chain<Scalar, KS> s;
  if (!fixed_copy(p.master(), m) || !fixed_copy(p.slave(), s)) return false;
  out = CooperativePair<Scalar, KM, KS>(m, s, p.slave_base());
  return true;
}

/// SlaveSolver's fixed-size twin for a run-time-sized pair of KM and KS joints: the fixed-size solve (unrolled, no
/// run-time bounds) on copies of the states, its answer copied into the solver's run-time-sized result, bit for bit
/// the fixed-size call's.
template <typename Scalar, int KM, int KS>
struct SlaveFixedTwin {
  using RefM = Eigen::Ref<const JointVector<Scalar, Eigen::Dynamic>>;
  bool active{false};
  CooperativePair<Scalar, KM, KS> pair;
  SlaveScratch<Scalar, KM, KS> ws;
  JointVector<Scalar, KM> qm, qdm, qddm;
  JointVector<Scalar, KS> qs, qds, qdot, qddot, z, z_dot;
  JointFlags<KS> limits;

  template <int NM, int NS>
  void build(const CooperativePair<Scalar, NM, NS>& p) {
    active = fixed_pair_copy(p, pair);
  }
  /// The inputs have the twin's sizes (else the run-time-size solve answers, e.g. invalid_input).
  bool fits(const RefM& a, const RefM& b, const RefM& c, const RefM& d, const RefM& e,
            NullSpaceInput<Scalar, Eigen::Dynamic> ni) const noexcept {
    return active && a.size() == KM && b.size() == KM && c.size() == KM && d.size() == KS && e.size() == KS &&
           (!ni.velocity || ni.velocity->size() == KS) && (!ni.acceleration || ni.acceleration->size() == KS);
  }
  template <unsigned Levels>
  Status solve(const RefM& a, const RefM& b, const RefM& c, const RefM& d, const RefM& e, const Grasp<Scalar>& g,
               const CooperationOptions<Scalar>& o, SlaveOutputs<Scalar, Eigen::Dynamic> out,
               NullSpaceInput<Scalar, Eigen::Dynamic> ni) noexcept {
    qm = a;
    qdm = b;
    qddm = c;
    qs = d;
    qds = e;
    NullSpaceInput<Scalar, KS> fixed_ni{};
    if (ni.velocity) {
      z = *ni.velocity;
      fixed_ni.velocity = &z;
    }
    if (ni.acceleration) {
      z_dot = *ni.acceleration;
      fixed_ni.acceleration = &z_dot;
    }
    const Status st = solve_slave<Levels, Scalar, KM, KS>(
        pair, qm, qdm, qddm, qs, qds, g, o,
        SlaveOutputs<Scalar, KS>{qdot, qddot, limits, out.diagnostics, out.acceleration_residual, out.closed}, ws,
        fixed_ni);
    if constexpr ((Levels & kVelocityLevel) != 0u) out.qdot = qdot;
    if constexpr ((Levels & kAccelerationLevel) != 0u) out.qddot = qddot;
    out.limits.reset(KS);
    for (int i = 0; i < KS; ++i) out.limits.set(i, limits[i]);
    return st;
  }
};

/// The fixed-size twins of a run-time-sized pair solver: one per pair of 6 and 7 joints (the common arms), built from
/// the pair; each() offers them to f in turn until f answers true (f says whether it used that twin).
template <template <typename, int, int> class Twin, typename Scalar>
struct PairTwins {
  Twin<Scalar, 6, 6> t66;
  Twin<Scalar, 6, 7> t67;
  Twin<Scalar, 7, 6> t76;
  Twin<Scalar, 7, 7> t77;
  void build(const CooperativePair<Scalar, Eigen::Dynamic, Eigen::Dynamic>& p) {
    each([&](auto& t) {
      t.build(p);
      return false;
    });
  }
  template <typename F>
  bool each(F&& f) {
    return f(t66) || f(t67) || f(t76) || f(t77);
  }
};

/// The twins of a run-time-sized SlaveSolver.
template <typename Scalar>
struct SlaveFixedTwins : PairTwins<SlaveFixedTwin, Scalar> {
  /// Solves on the twin that fits the inputs; false when none does.
  template <unsigned Levels, typename RefM>
  bool solve(Status& st, const RefM& a, const RefM& b, const RefM& c, const RefM& d, const RefM& e,
             const Grasp<Scalar>& g, const CooperationOptions<Scalar>& o, SlaveOutputs<Scalar, Eigen::Dynamic> out,
             NullSpaceInput<Scalar, Eigen::Dynamic> ni) noexcept {
    return this->each([&](auto& t) {
      if (!t.fits(a, b, c, d, e, ni)) return false;
      st = t.template solve<Levels>(a, b, c, d, e, g, o, out, ni);
      return true;
    });
  }
};

/// DualTaskSolver's fixed-size twin for a run-time-sized pair of KM and KS joints (as SlaveFixedTwin): the fixed-size
/// symmetric solve on copies of the states, its answer copied into the solver's result, bit for bit the fixed-size
/// call's.
template <typename Scalar, int KM, int KS>
struct DualFixedTwin {
  bool active{false};
  CooperativePair<Scalar, KM, KS> pair;
  DualScratch<Scalar, KM, KS> ws;
  ArmState<Scalar, KM> master;
  ArmState<Scalar, KS> slave;
  DualTaskRatesResult<Scalar, KM, KS> res;

  template <int NM, int NS>
  void build(const CooperativePair<Scalar, NM, NS>& p) {
    active = fixed_pair_copy(p, pair);
  }
  template <typename StateM, typename StateS>
  bool fits(const StateM& m, const StateS& s) const noexcept {
    return active && m.q.size() == KM && m.qdot.size() == KM && s.q.size() == KS && s.qdot.size() == KS;
  }
  /// Solves into out (whose vectors have the twin's sizes: the solver sized them at construction).
  template <typename StateM, typename StateS, typename Out>
  Status solve(const StateM& m, const StateS& s, const DualTaskMotion<Scalar>& command,
               const DualTaskOptions<Scalar>& options, Out& out) noexcept {
    master.q = m.q;
    master.qdot = m.qdot;
    slave.q = s.q;
    slave.qdot = s.qdot;
    const Status st = dual_task_solve<Scalar, KM, KS>(pair, master, slave, command, options, res, ws);
    out.master.qdot = res.master.qdot;
    out.master.qddot = res.master.qddot;
    out.slave.qdot = res.slave.qdot;
    out.slave.qddot = res.slave.qddot;
    out.master.limits.reset(KM);
    for (int i = 0; i < KM; ++i) out.master.limits.set(i, res.master.limits[i]);
    out.slave.limits.reset(KS);
    for (int i = 0; i < KS; ++i) out.slave.limits.set(i, res.slave.limits[i]);
    out.diagnostics = res.diagnostics;
    out.aligned_angle = res.aligned_angle;
    out.relative_status = res.relative_status;
    out.absolute_residual_norm = res.absolute_residual_norm;
    out.relative_residual_norm = res.relative_residual_norm;
    out.closed = res.closed;
    return st;
  }
};

/// The twins of a run-time-sized DualTaskSolver.
template <typename Scalar>
struct DualFixedTwins : PairTwins<DualFixedTwin, Scalar> {
  /// Solves on the twin that fits the states; false when none does.
  template <typename StateM, typename StateS, typename Out>
  bool solve(Status& st, const StateM& m, const StateS& s, const DualTaskMotion<Scalar>& command,
             const DualTaskOptions<Scalar>& options, Out& out) noexcept {
    return this->each([&](auto& t) {
      if (!t.fits(m, s)) return false;
      st = t.solve(m, s, command, options, out);
      return true;
    });
  }
};

}  // namespace detail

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
    if constexpr (kTwins) twins_.build(pair_);  // pairs of 6 and 7 joints run the fixed-size code
  }

  /// The pair the solver was built for.
  const Pair& pair() const noexcept { return pair_; }

  /// slave_rates(pair(), master, slave, grasp, options): eq 11's qdot and eqs 12-13's qddot from one factorisation.
  /// \param master, slave, grasp, options the arguments of slave_rates (states of the sizes of pair()'s chains)
  /// \return slave_rates' result and statuses, held until the next rates() call
  /// \see slave_rates
  const SlaveRatesResult<Scalar, NS>& rates(const ArmState<Scalar, NM>& master, const ArmState<Scalar, NS>& slave,
                                            const Grasp<Scalar>& grasp,
                                            const CooperationOptions<Scalar>& options = {}) noexcept {
    return solve_rates(master, slave, grasp, options, detail::NullSpaceInput<Scalar, NS>{});
  }

  /// slave_rates(pair(), master, slave, grasp, z, z_dot, options): as rates(), with a secondary joint velocity z and
  /// its rate z_dot in the null space of a redundant slave's J_s (no effect for a 6-joint slave).
  /// \param master, slave, grasp, options the arguments of slave_rates (states of the sizes of pair()'s chains)
  /// \param z secondary joint velocity [rad/s or m/s], pair().slave().size() entries
  /// \param z_dot its time derivative [rad/s^2 or m/s^2], pair().slave().size() entries
  /// \return slave_rates' result and statuses, held until the next rates() call
  /// \see slave_rates
  const SlaveRatesResult<Scalar, NS>& rates(const ArmState<Scalar, NM>& master, const ArmState<Scalar, NS>& slave,
                                            const Grasp<Scalar>& grasp, const JointVector<Scalar, NS>& z,
                                            const JointVector<Scalar, NS>& z_dot,
                                            const CooperationOptions<Scalar>& options = {}) noexcept {
    return solve_rates(master, slave, grasp, options, detail::NullSpaceInput<Scalar, NS>{&z, &z_dot});
  }

  /// slave_velocity(pair(), master, slave, grasp, options): eq 11 (slave.qdot and qddot are not read).
  /// \param master, slave, grasp, options the arguments of slave_velocity (states of the sizes of pair()'s chains)
  /// \return slave_velocity's result and statuses, held until the next velocity() call
  /// \see slave_velocity
  const VelocityResult<Scalar, NS>& velocity(const ArmState<Scalar, NM>& master, const ArmState<Scalar, NS>& slave,
                                             const Grasp<Scalar>& grasp,
                                             const CooperationOptions<Scalar>& options = {}) noexcept {
    return solve_velocity(master, slave, grasp, options, nullptr);
  }

  /// slave_velocity(pair(), master, slave, grasp, z, options): as velocity(), with a secondary joint velocity z in
  /// the null space of a redundant slave's J_s (options without a default: `velocity(m, s, g, {})` means them).
  /// \param master, slave, grasp, options the arguments of slave_velocity (states of the sizes of pair()'s chains)
  /// \param z secondary joint velocity [rad/s or m/s], pair().slave().size() entries
  /// \return slave_velocity's result and statuses, held until the next velocity() call
  /// \see slave_velocity
  const VelocityResult<Scalar, NS>& velocity(const ArmState<Scalar, NM>& master, const ArmState<Scalar, NS>& slave,
                                             const Grasp<Scalar>& grasp, const JointVector<Scalar, NS>& z,
                                             const CooperationOptions<Scalar>& options) noexcept {
    return solve_velocity(master, slave, grasp, options, &z);
  }

  /// slave_acceleration(pair(), master, slave, grasp, options): eqs 12-13 at the slave state (q, qdot).
  /// \param master, slave, grasp, options the arguments of slave_acceleration (states of pair()'s chains' sizes)
  /// \return slave_acceleration's result and statuses, held until the next acceleration() call
  /// \see slave_acceleration
  const AccelerationResult<Scalar, NS>& acceleration(const ArmState<Scalar, NM>& master,
                                                     const ArmState<Scalar, NS>& slave, const Grasp<Scalar>& grasp,
                                                     const CooperationOptions<Scalar>& options = {}) noexcept {
    acceleration_.diagnostics = Diagnostics<Scalar>{};
    Scalar unused_residual{0};
    acceleration_.status = run<detail::kAccelerationLevel>(
        master.q, master.qdot, master.qddot, slave.q, slave.qdot, grasp, options,
        detail::SlaveOutputs<Scalar, NS>{unused_, acceleration_.qddot, acceleration_.limits, acceleration_.diagnostics,
                                         unused_residual, acceleration_.closed},
        detail::NullSpaceInput<Scalar, NS>{});
    return acceleration_;
  }

 private:
  Pair pair_;
  detail::SlaveScratch<Scalar, NM, NS> ws_;
  SlaveRatesResult<Scalar, NS> rates_;
  VelocityResult<Scalar, NS> velocity_;
  AccelerationResult<Scalar, NS> acceleration_;
  JointVector<Scalar, NS> unused_;  ///< the level a call does not solve

  const SlaveRatesResult<Scalar, NS>& solve_rates(const ArmState<Scalar, NM>& master, const ArmState<Scalar, NS>& slave,
                                                  const Grasp<Scalar>& grasp, const CooperationOptions<Scalar>& options,
                                                  detail::NullSpaceInput<Scalar, NS> null_in) noexcept {
    rates_.diagnostics = Diagnostics<Scalar>{};
    rates_.status = run<detail::kVelocityLevel | detail::kAccelerationLevel>(
        master.q, master.qdot, master.qddot, slave.q, slave.qdot, grasp, options,
        detail::SlaveOutputs<Scalar, NS>{rates_.qdot, rates_.qddot, rates_.limits, rates_.diagnostics,
                                         rates_.diagnostics.acceleration_residual_norm, rates_.closed},
        null_in);
    return rates_;
  }

  const VelocityResult<Scalar, NS>& solve_velocity(const ArmState<Scalar, NM>& master,
                                                   const ArmState<Scalar, NS>& slave, const Grasp<Scalar>& grasp,
                                                   const CooperationOptions<Scalar>& options,
                                                   const JointVector<Scalar, NS>* z) noexcept {
    velocity_.diagnostics = Diagnostics<Scalar>{};
    Scalar unused_residual{0};
    velocity_.status = run<detail::kVelocityLevel>(
        master.q, master.qdot, master.qdot, slave.q, slave.q, grasp, options,
        detail::SlaveOutputs<Scalar, NS>{velocity_.qdot, unused_, velocity_.limits, velocity_.diagnostics,
                                         unused_residual, velocity_.closed},
        detail::NullSpaceInput<Scalar, NS>{z, nullptr});
    return velocity_;
  }

  /// The solve core on the run-time-sized buffers, or on the fixed-size twin that fits the states' sizes.
  template <unsigned Levels>
  Status run(const JointVector<Scalar, NM>& qm, const JointVector<Scalar, NM>& qdm, const JointVector<Scalar, NM>& qddm,
             const JointVector<Scalar, NS>& qs, const JointVector<Scalar, NS>& qds, const Grasp<Scalar>& grasp,
             const CooperationOptions<Scalar>& options, detail::SlaveOutputs<Scalar, NS> out,
             detail::NullSpaceInput<Scalar, NS> null_in) noexcept {
    if constexpr (kTwins) {
      using RefM = Eigen::Ref<const JointVector<Scalar, Eigen::Dynamic>>;
      Status st = Status::ok;
      if (twins_.template solve<Levels, RefM>(st, qm, qdm, qddm, qs, qds, grasp, options, out, null_in)) return st;
    }
    return detail::solve_slave<Levels, Scalar, NM, NS>(pair_, qm, qdm, qddm, qs, qds, grasp, options, out, ws_,
                                                       null_in);
  }

  static constexpr bool kTwins = NM == Eigen::Dynamic && NS == Eigen::Dynamic;
  struct NoTwins {};
  std::conditional_t<kTwins, detail::SlaveFixedTwins<Scalar>, NoTwins> twins_;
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
    if constexpr (kTwins) twins_.build(pair_);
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
  /// \param master, slave, command, options the arguments of dual_task_rates (states of pair()'s chains' sizes)
  /// \return dual_task_rates' result and statuses, held until the next rates() call
  /// \see dual_task_rates
  const DualTaskRatesResult<Scalar, NM, NS>& rates(const ArmState<Scalar, NM>& master,
                                                   const ArmState<Scalar, NS>& slave,
                                                   const DualTaskMotion<Scalar>& command,
                                                   const DualTaskOptions<Scalar>& options = {}) noexcept {
    if constexpr (kTwins) {
      Status st = Status::ok;
      if (twins_.solve(st, master, slave, command, options, rates_)) {
        rates_.status = st;
        return rates_;
      }
    }
    rates_.status = detail::dual_task_solve(pair_, master, slave, command, options, rates_, ws_);
    return rates_;
  }

 private:
  Pair pair_;
  detail::DualScratch<Scalar, NM, NS> ws_;
  DualTaskRatesResult<Scalar, NM, NS> rates_;
  static constexpr bool kTwins = NM == Eigen::Dynamic && NS == Eigen::Dynamic;
  struct NoTwins {};
  std::conditional_t<kTwins, detail::DualFixedTwins<Scalar>, NoTwins> twins_;
};

namespace detail {

/// RmrcSolver's fixed-size twin for a run-time-sized chain of K joints: the fixed-size code (unrolled, no run-time
/// bounds), whose answer the solver copies into its run-time-sized result. The common arms (6 and 7 joints) then run
/// at the fixed-size call's speed, bit for bit its answer.
template <typename Scalar, int K>
struct RmrcFixedTwin {
  bool active{false};
  Chain<Scalar, K> chain;
  RmrcScratch<Scalar, K> ws;
  RmrcStepResult<Scalar, K> res;
  JointVector<Scalar, K> q;

  /// Solve with q_in (K entries) and copy into out (sized for K joints).
  template <typename DQ>
  void step(const Eigen::MatrixBase<DQ>& q_in, const Vector6<Scalar>& error, const RmrcOptions<Scalar>& options,
            RmrcStepResult<Scalar, Eigen::Dynamic>& out) noexcept {
    q = q_in;
    out.status = res.status = rmrc_solve(chain, q, error, options, res, ws);
    out.dq = res.dq;
    out.q_next = res.q_next;
    out.limits.reset(K);
    for (int i = 0; i < K; ++i) out.limits.set(i, res.limits[i]);
    out.diagnostics = res.diagnostics;
    out.step_scale = res.step_scale;
  }
};

/// IkSolver's fixed-size twin for a run-time-sized chain of K joints (as RmrcFixedTwin: the fixed-size iterates,
/// bit for bit, copied into the run-time-sized result).
template <typename Scalar, int K>
struct IkFixedTwin {
  bool active{false};
  Chain<Scalar, K> chain;
  IkScratch<Scalar, K> ws;
  IkResult<Scalar, K> res;
  JointVector<Scalar, K> seed;

  template <typename DSeed>
  void solve(const Eigen::MatrixBase<DSeed>& seed_in, const Pose<Scalar>& target, const IkOptions<Scalar>& options,
             IkResult<Scalar, Eigen::Dynamic>& out) noexcept {
    seed = seed_in;
    out.status = res.status = ik_solve(chain, target, seed, options, res, ws);
    out.q = res.q;
    out.residual = res.residual;
    out.limits.reset(K);
    out.at_limit.reset(K);
    for (int i = 0; i < K; ++i) {
      out.limits.set(i, res.limits[i]);
      out.at_limit.set(i, res.at_limit[i]);
    }
    out.diagnostics = res.diagnostics;
  }
};

}  // namespace detail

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
    if constexpr (N == Eigen::Dynamic) {  // 6 and 7 joints run the fixed-size code
      twin6_.active = detail::fixed_copy(chain_, twin6_.chain);
      twin7_.active = detail::fixed_copy(chain_, twin7_.chain);
    }
  }

  /// The chain the solver was built for.
  const Chain<Scalar, N>& chain() const noexcept { return chain_; }

  /// rmrc_step(chain(), q, error, options): one damped, bounded increment towards the error.
  /// \param q joint values, chain().size() entries
  /// \param error [dp; dphi] in the chain's base frame [m, rad]
  /// \param options gain, damping, step bounds, clamps
  /// \return rmrc_step's result and statuses, held until the next step() call
  /// \see rmrc_step
  template <typename DQ>
  const RmrcStepResult<Scalar, N>& step(const Eigen::MatrixBase<DQ>& q, const Vector6<Scalar>& error,
                                        const RmrcOptions<Scalar>& options = {}) noexcept {
    if constexpr (N == Eigen::Dynamic) {
      constexpr int rows = DQ::RowsAtCompileTime;
      if constexpr (rows == Eigen::Dynamic || rows == 6) {
        if (twin6_.active && q.size() == 6) {
          twin6_.step(q, error, options, step_);
          return step_;
        }
      }
      if constexpr (rows == Eigen::Dynamic || rows == 7) {
        if (twin7_.active && q.size() == 7) {
          twin7_.step(q, error, options, step_);
          return step_;
        }
      }
    }
    step_.status = detail::rmrc_solve(chain_, q, error, options, step_, ws_);
    return step_;
  }

 private:
  struct NoTwin {};
  Chain<Scalar, N> chain_;
  detail::RmrcScratch<Scalar, N> ws_;
  RmrcStepResult<Scalar, N> step_;
  std::conditional_t<N == Eigen::Dynamic, detail::RmrcFixedTwin<Scalar, 6>, NoTwin> twin6_;
  std::conditional_t<N == Eigen::Dynamic, detail::RmrcFixedTwin<Scalar, 7>, NoTwin> twin7_;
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
    if constexpr (N == Eigen::Dynamic) {  // 6 and 7 joints run the fixed-size code
      twin6_.active = detail::fixed_copy(chain_, twin6_.chain);
      twin7_.active = detail::fixed_copy(chain_, twin7_.chain);
    }
  }

  /// The chain the solver was built for.
  const Chain<Scalar, N>& chain() const noexcept { return chain_; }

  /// inverse_kinematics(chain(), seed, target_pose, options).
  /// \param seed joint values to start from, chain().size() entries
  /// \param target_pose the tool frame wanted, in the chain's base frame
  /// \param options tolerances, iteration and restart bounds, limits
  /// \return inverse_kinematics' result and statuses, held until the next solve() call
  /// \see inverse_kinematics
  template <typename DSeed>
  const IkResult<Scalar, N>& solve(const Eigen::MatrixBase<DSeed>& seed, const Pose<Scalar>& target_pose,
                                   const IkOptions<Scalar>& options = {}) noexcept {
    if constexpr (N == Eigen::Dynamic) {
      constexpr int rows = DSeed::RowsAtCompileTime;
      if constexpr (rows == Eigen::Dynamic || rows == 6) {
        if (twin6_.active && seed.size() == 6) {
          twin6_.solve(seed, target_pose, options, result_);
          return result_;
        }
      }
      if constexpr (rows == Eigen::Dynamic || rows == 7) {
        if (twin7_.active && seed.size() == 7) {
          twin7_.solve(seed, target_pose, options, result_);
          return result_;
        }
      }
    }
    result_.status = detail::ik_solve(chain_, target_pose, seed, options, result_, ws_);
    return result_;
  }

 private:
  struct NoTwin {};
  Chain<Scalar, N> chain_;
  detail::IkScratch<Scalar, N> ws_;
  IkResult<Scalar, N> result_;
  std::conditional_t<N == Eigen::Dynamic, detail::IkFixedTwin<Scalar, 6>, NoTwin> twin6_;
  std::conditional_t<N == Eigen::Dynamic, detail::IkFixedTwin<Scalar, 7>, NoTwin> twin7_;
};

}  // namespace coopkin
