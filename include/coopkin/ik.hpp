// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file ik.hpp
/// Generic inverse kinematics of one chain: projected Levenberg-Marquardt within joint limits, bounded iterations.

#include <cmath>

#include <Eigen/Cholesky>

#include "chain.hpp"
#include "constants.hpp"
#include "detail/chain_pass.hpp"
#include "detail/so3.hpp"
#include "status.hpp"

namespace coopkin {

/// Options of inverse_kinematics (and of slave_position, workspace queries).
template <typename Scalar>
struct IkOptions {
  int max_iterations{100};  ///< bound on Jacobian evaluations / LM solves
  Scalar position_tolerance{Constants<Scalar>::ik_position_tolerance()};  ///< [m]
  Scalar rotation_tolerance{Constants<Scalar>::ik_rotation_tolerance()};  ///< [rad]
  Scalar initial_damping{Scalar(1e-2)};  ///< LM parameter mu, relative to diag(J^T J)
  Scalar max_step{Scalar(0.5)};          ///< largest joint step per iteration (inf-norm) [rad or m]
  bool respect_limits{true};             ///< project every iterate onto [lower, upper]
  bool position_only{false};             ///< solve for the tool position only (orientation free)
  /// max_iterations >= 0 (0 = evaluate the seed only), tolerances finite and > 0, initial_damping finite and
  /// >= 0, max_step > 0 (infinite = no bound). inverse_kinematics answers Status::invalid_input otherwise.
  bool valid() const noexcept {
    using std::isfinite;
    return max_iterations >= 0 && isfinite(position_tolerance) && position_tolerance > Scalar(0) &&
           isfinite(rotation_tolerance) && rotation_tolerance > Scalar(0) && isfinite(initial_damping) &&
           initial_damping >= Scalar(0) && max_step > Scalar(0);
  }
};

/// Result of inverse_kinematics. residual = [p_target - p; log(R_target R^T)] at the returned q (base frame);
/// diagnostics.residual_norm = its norm, iterations, damping = final mu.
template <typename Scalar, int N>
struct IkResult {
  Status status{Status::not_converged};  ///< see inverse_kinematics
  JointVector<Scalar, N> q;          ///< joint values [rad or m], always finite
  Vector6<Scalar> residual{Vector6<Scalar>::Zero()};  ///< [m; rad] at q, base frame
  /// Limit::position for each joint of q outside [lower, upper] (only possible with respect_limits off, or for a
  /// joint_limit answer of the closed-form IK).
  JointFlags<N> limits{};
  /// Limit::position for each joint of q resting on (or beyond) a position limit: with respect_limits, the joints
  /// an unreachable answer may be stuck against.
  JointFlags<N> at_limit{};
  Diagnostics<Scalar> diagnostics{};      ///< iterations, final damping, residual norm
  /// q may be commanded: usable(status) and no joint outside its limits.
  bool ok() const noexcept { return usable(status) && limits.none(); }
};

namespace detail {
template <typename Scalar, int N>
void clamp_to_limits(const Chain<Scalar, N>& chain, JointVector<Scalar, N>& q) noexcept {
  for (int i = 0; i < chain.size(); ++i) {
    const auto& l = chain.joint(i).limits();
    if (q(i) < l.lower) q(i) = l.lower;
    if (q(i) > l.upper) q(i) = l.upper;
  }
}
/// Fill res.limits (q outside its range) and res.at_limit (q on or beyond a bound) for any number of joints.
template <typename Scalar, int N>
void flag_ik_limits(const Chain<Scalar, N>& chain, IkResult<Scalar, N>& res) noexcept {
  res.limits.reset(chain.size());
  res.at_limit.reset(chain.size());
  for (int i = 0; i < chain.size(); ++i) {
    const auto& l = chain.joint(i).limits();
    const Scalar x = res.q(i);
    if (!(x >= l.lower && x <= l.upper)) res.limits.set(i, Limit::position);
    if (!(x > l.lower && x < l.upper)) res.at_limit.set(i, Limit::position);
  }
}
}  // namespace detail

/// Joint values q with FK(q) = target_pose (tool frame in the chain's base frame), starting from seed.
/// Levenberg-Marquardt on e = [p_target - p(q); log(R_target R(q)^T)] (base frame, m and rad unweighted):
///   (J^T J + mu diag(J^T J + I)) dq = J^T e, accepted when |e| decreases (mu /= 10), else mu *= 10;
/// with respect_limits each iterate is projected onto the joint limits (a seed outside them is projected too).
/// Bounded: at most max_iterations Jacobian evaluations and solves. No allocation for fixed N.
/// - Frames: target_pose = base_T_tool in the chain's base frame; the residual is in that frame.
/// - Units: m and rad (tolerances too); seed and q in rad/m.
/// - Sizes: seed and q have chain.size() entries; residual is a 6-vector.
/// - Pre: none enforced by assertion; chain.valid(), options.valid(), seed size, finiteness and an orthonormal target
///   rotation are checked.
/// - Status: ok (both tolerances met); not_converged (iteration bound hit); unreachable (beyond chain.reach() at once,
///   or the iteration stalled above tolerance: out of reach, behind a joint limit, or a local minimum: try another
///   seed); invalid_input (invalid chain or options, size mismatch, target rotation not orthonormal: q = 0);
///   non_finite_input (NaN/Inf in target or seed: q = zeros projected onto the limits).
/// - Eq: 5-6 solved for one chain (the slave's closed-chain pose).
template <typename Scalar, int N, typename DSeed>
IkResult<Scalar, N> inverse_kinematics(const Chain<Scalar, N>& chain, const Pose<Scalar>& target_pose,
                                       const Eigen::MatrixBase<DSeed>& seed,
                                       const IkOptions<Scalar>& options = {}) noexcept {
  using Mat = Eigen::Matrix<Scalar, N, N>;
  IkResult<Scalar, N> res;
  const int n = chain.size();
  res.q.setZero(n);
  res.limits.reset(n);
  res.at_limit.reset(n);
  if (!chain.valid() || seed.size() != n || !detail::all_finite(target_pose.translation()) ||
      !detail::all_finite(target_pose.linear())) {
    res.status = (chain.valid() && seed.size() == n) ? Status::non_finite_input : Status::invalid_input;
    return res;
  }
  if (!detail::is_rotation(target_pose.linear())) {
    res.status = Status::invalid_input;
    return res;
  }
  if (!detail::all_finite(seed)) {
    res.status = Status::non_finite_input;
    if (options.respect_limits) detail::clamp_to_limits(chain, res.q);
    return res;
  }
  if (!options.valid()) {
    res.status = Status::invalid_input;
    return res;
  }
  const Matrix3<Scalar> Rt = target_pose.linear();
  const Vector3<Scalar> pt = target_pose.translation();

  JointVector<Scalar, N> q = seed;
  if (options.respect_limits) detail::clamp_to_limits(chain, q);
  detail::PassOut<Scalar, N> pass;
  // Beyond the chain's reach no iteration can help: answer at once (this also keeps huge targets from overflowing
  // the squared error). The residual is the error at the (projected) seed.
  // chain.reach() assumes prismatic joints inside their limits: without respect_limits it only bounds the
  // reach of an all-revolute chain.
  bool reach_applies = options.respect_limits;
  if (!reach_applies) {
    reach_applies = true;
    for (int i = 0; i < n; ++i)
      if (chain.joint(i).type() == JointType::prismatic) reach_applies = false;
  }
  if (reach_applies && detail::safe_norm(pt) > chain.reach() * (Scalar(1) + Scalar(16) * Constants<Scalar>::epsilon()) +
                                                   options.position_tolerance) {
    detail::chain_pass<detail::kPose>(chain, q, pass);
    res.q = q;
    res.residual = detail::pose_difference<Scalar>(pass.R, pass.p, Rt, pt);
    if (options.position_only) res.residual.template tail<3>().setZero();
    res.status = Status::unreachable;
    res.diagnostics.residual_norm = detail::safe_norm(res.residual);
    res.diagnostics.damping = options.initial_damping;
    detail::flag_ik_limits(chain, res);
    return res;
  }
  auto error_at = [&](const JointVector<Scalar, N>& x, bool with_jacobian) {
    if (with_jacobian)
      detail::chain_pass<detail::kJacobian>(chain, x, pass);
    else
      detail::chain_pass<detail::kPose>(chain, x, pass);
    Vector6<Scalar> err = detail::pose_difference<Scalar>(pass.R, pass.p, Rt, pt);
    if (options.position_only) {
      err.template tail<3>().setZero();
      if (with_jacobian) pass.J.template bottomRows<3>().setZero();
    }
    return err;
  };
  auto converged = [&](const Vector6<Scalar>& e) {
    return e.template head<3>().norm() <= options.position_tolerance &&
           (options.position_only || e.template tail<3>().norm() <= options.rotation_tolerance);
  };

  Vector6<Scalar> e = error_at(q, true);
  Scalar cost = e.squaredNorm();
  Scalar mu = options.initial_damping;
  Status status = Status::not_converged;
  int it = 0;
  const Scalar eps = Constants<Scalar>::epsilon();
  for (; it < options.max_iterations; ++it) {
    if (!detail::all_finite(e)) break;
    if (converged(e)) {
      status = Status::ok;
      break;
    }
    // pass.J holds the Jacobian at q here.
    const Mat H = pass.J.transpose() * pass.J;
    const JointVector<Scalar, N> g = pass.J.transpose() * e;
    bool accepted = false;
    bool stalled = false;
    while (!accepted) {
      // Active set: a joint resting on a limit whose step points outward is frozen and the step re-solved, so
      // the other joints still make progress (plain clamping would stall there).
      JointVector<Scalar, N> dq;
      // frozen(j) != 0: joint j is held this iteration (any number of joints; each pass freezes at least one
      // more joint or ends, so at most n + 1 passes).
      Eigen::Matrix<std::uint8_t, N, 1> frozen = Eigen::Matrix<std::uint8_t, N, 1>::Zero(n);
      for (int pass_i = 0; pass_i <= n; ++pass_i) {
        Mat A = H;
        A.diagonal().array() += mu * (H.diagonal().array() + Scalar(1));
        JointVector<Scalar, N> gg = g;
        for (int j = 0; j < n; ++j) {
          if (frozen(j) != 0u) {
            A.row(j).setZero();
            A.col(j).setZero();
            A(j, j) = Scalar(1);
            gg(j) = Scalar(0);
          }
        }
        const Eigen::LDLT<Mat> ldlt(A);
        dq = ldlt.solve(gg);
        if (!options.respect_limits) break;
        bool more = false;
        for (int j = 0; j < n; ++j) {
          const auto& l = chain.joint(j).limits();
          if (frozen(j) == 0u && ((q(j) <= l.lower && dq(j) < Scalar(0)) || (q(j) >= l.upper && dq(j) > Scalar(0)))) {
            frozen(j) = 1u;
            more = true;
          }
        }
        if (!more) break;
      }
      const Scalar dmax = dq.cwiseAbs().maxCoeff();
      if (dmax > options.max_step) dq *= options.max_step / dmax;
      JointVector<Scalar, N> qn = q + dq;
      if (options.respect_limits) detail::clamp_to_limits(chain, qn);
      const Scalar step = (qn - q).norm();
      if (!(step > eps * (Scalar(1) + q.norm()))) {
        stalled = true;
        break;
      }
      const Vector6<Scalar> en = error_at(qn, false);
      const Scalar cn = en.squaredNorm();
      if (cn < cost) {
        q = qn;
        cost = cn;
        mu = mu / Scalar(10);
        if (mu < eps) mu = eps;
        accepted = true;
      } else {
        // mu = 0 (a valid initial_damping: plain Gauss-Newton first) must still grow on rejection, or this
        // loop would never end: start the growth at eps.
        mu = mu > eps ? mu * Scalar(10) : Scalar(10) * eps;
        if (mu > Scalar(1) / eps) {
          stalled = true;
          break;
        }
      }
    }
    e = error_at(q, true);
    if (stalled) {
      status = converged(e) ? Status::ok : Status::unreachable;
      ++it;
      break;
    }
  }
  if (status == Status::not_converged && converged(e)) status = Status::ok;
  if (!detail::all_finite(e)) {  // cannot happen for finite inputs within reach; never hand out NaN
    e.setZero();
    status = Status::not_converged;
  }
  res.q = q;
  res.residual = e;
  res.status = status;
  res.diagnostics.iterations = it;
  res.diagnostics.damping = mu;
  res.diagnostics.residual_norm = detail::safe_norm(e);
  detail::flag_ik_limits(chain, res);
  return res;
}

}  // namespace coopkin
