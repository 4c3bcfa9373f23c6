// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file ik.hpp
/// Generic inverse kinematics of one chain: projected Levenberg-Marquardt within joint limits, bounded iterations.

#include <cmath>

#include <Eigen/Cholesky>

#include "chain.hpp"
#include "constants.hpp"
#include "cooperation.hpp"
#include "detail/chain_pass.hpp"
#include "detail/so3.hpp"
#include "status.hpp"

namespace coopkin {

template <typename Scalar>
struct IkOptions {
  int max_iterations{100};
  Scalar position_tolerance{Constants<Scalar>::ik_position_tolerance()};  ///< [m]
  Scalar rotation_tolerance{Constants<Scalar>::ik_rotation_tolerance()};  ///< [rad]
  Scalar initial_damping{Scalar(1e-2)};  ///< LM parameter mu, relative to diag(J^T J)
  Scalar max_step{Scalar(0.5)};          ///< largest joint step per iteration (inf-norm) [rad or m]
  bool respect_limits{true};             ///< project every iterate onto [lower, upper]
  bool position_only{false};             ///< solve for the tool position only (orientation free)
};

/// Result of inverse_kinematics. residual = [p_target - p; log(R_target R^T)] at the returned q (base frame);
/// diagnostics.residual_norm = its norm, iterations, damping = final mu; limit_mask = joints resting on a limit.
template <typename Scalar, int N>
struct IkResult {
  Status status{Status::not_converged};
  Eigen::Matrix<Scalar, N, 1> q;
  Eigen::Matrix<Scalar, 6, 1> residual{Eigen::Matrix<Scalar, 6, 1>::Zero()};
  Diagnostics<Scalar> diagnostics{};
  bool ok() const noexcept { return usable(status); }
};

namespace detail {
template <typename Scalar, int N>
void clamp_to_limits(const Chain<Scalar, N>& chain, Eigen::Matrix<Scalar, N, 1>& q) noexcept {
  for (int i = 0; i < chain.size(); ++i) {
    const auto& l = chain.joint(i).limits();
    if (q(i) < l.lower) q(i) = l.lower;
    if (q(i) > l.upper) q(i) = l.upper;
  }
}
template <typename Scalar, int N>
std::uint32_t at_limit_mask(const Chain<Scalar, N>& chain, const Eigen::Matrix<Scalar, N, 1>& q) noexcept {
  std::uint32_t mask = 0;
  for (int i = 0; i < chain.size() && i < 32; ++i) {
    const auto& l = chain.joint(i).limits();
    if (q(i) <= l.lower || q(i) >= l.upper) mask |= (1u << i);
  }
  return mask;
}
}  // namespace detail

/// Joint values q with FK(q) = target_pose (tool frame in the chain's base frame), starting from seed.
/// Levenberg-Marquardt on e = [p_target - p(q); log(R_target R(q)^T)] (base frame, m and rad unweighted):
///   (J^T J + mu diag(J^T J + I)) dq = J^T e, accepted when |e| decreases (mu /= 10), else mu *= 10;
/// with respect_limits each iterate is projected onto the joint limits (a seed outside them is projected too).
/// Status: ok (both tolerances met), not_converged (iteration bound hit), unreachable (the iteration stalled with
/// the error above tolerance: target out of reach or behind a joint limit, or a local minimum; try another seed),
/// invalid_input (invalid chain, or target rotation not orthonormal), non_finite_input (q = clamped zeros).
/// Bounded: at most max_iterations Jacobian evaluations and solves. No allocation for fixed N.
template <typename Scalar, int N, typename DSeed>
IkResult<Scalar, N> inverse_kinematics(const Chain<Scalar, N>& chain, const Pose<Scalar>& target_pose,
                                       const Eigen::MatrixBase<DSeed>& seed,
                                       const IkOptions<Scalar>& options = {}) noexcept {
  using Vec6 = detail::Vec6<Scalar>;
  using Vec = Eigen::Matrix<Scalar, N, 1>;
  using Mat = Eigen::Matrix<Scalar, N, N>;
  IkResult<Scalar, N> res;
  const int n = chain.size();
  res.q.setZero(n);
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
  const detail::Mat3<Scalar> Rt = target_pose.linear();
  const detail::Vec3<Scalar> pt = target_pose.translation();

  Vec q = seed;
  if (options.respect_limits) detail::clamp_to_limits(chain, q);
  detail::PassOut<Scalar, N> pass;
  auto error_at = [&](const Vec& x, bool with_jacobian) {
    if (with_jacobian)
      detail::chain_pass<detail::kJacobian>(chain, x, pass);
    else
      detail::chain_pass<detail::kPose>(chain, x, pass);
    Vec6 err = detail::pose_difference<Scalar>(pass.R, pass.p, Rt, pt);
    if (options.position_only) {
      err.template tail<3>().setZero();
      if (with_jacobian) pass.J.template bottomRows<3>().setZero();
    }
    return err;
  };
  auto converged = [&](const Vec6& e) {
    return e.template head<3>().norm() <= options.position_tolerance &&
           (options.position_only || e.template tail<3>().norm() <= options.rotation_tolerance);
  };

  Vec6 e = error_at(q, true);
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
    const Vec g = pass.J.transpose() * e;
    bool accepted = false;
    bool stalled = false;
    while (!accepted) {
      // Active set: a joint resting on a limit whose step points outward is frozen and the step re-solved, so
      // the other joints still make progress (plain clamping would stall there).
      Vec dq;
      std::uint32_t frozen = 0;
      for (int pass_i = 0; pass_i <= n && pass_i < 33; ++pass_i) {
        Mat A = H;
        A.diagonal().array() += mu * (H.diagonal().array() + Scalar(1));
        Vec gg = g;
        for (int j = 0; j < n && j < 32; ++j) {
          if (frozen & (1u << j)) {
            A.row(j).setZero();
            A.col(j).setZero();
            A(j, j) = Scalar(1);
            gg(j) = Scalar(0);
          }
        }
        const Eigen::LDLT<Mat> ldlt(A);
        dq = ldlt.solve(gg);
        if (!options.respect_limits) break;
        std::uint32_t more = 0;
        for (int j = 0; j < n && j < 32; ++j) {
          const auto& l = chain.joint(j).limits();
          if (!(frozen & (1u << j)) && ((q(j) <= l.lower && dq(j) < Scalar(0)) || (q(j) >= l.upper && dq(j) > Scalar(0))))
            more |= (1u << j);
        }
        if (more == 0u) break;
        frozen |= more;
      }
      const Scalar dmax = dq.cwiseAbs().maxCoeff();
      if (dmax > options.max_step) dq *= options.max_step / dmax;
      Vec qn = q + dq;
      if (options.respect_limits) detail::clamp_to_limits(chain, qn);
      const Scalar step = (qn - q).norm();
      if (!(step > eps * (Scalar(1) + q.norm()))) {
        stalled = true;
        break;
      }
      const Vec6 en = error_at(qn, false);
      const Scalar cn = en.squaredNorm();
      if (cn < cost) {
        q = qn;
        cost = cn;
        mu = mu / Scalar(10);
        if (mu < eps) mu = eps;
        accepted = true;
      } else {
        mu *= Scalar(10);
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
  res.q = q;
  res.residual = e;
  res.status = status;
  res.diagnostics.iterations = it;
  res.diagnostics.damping = mu;
  res.diagnostics.residual_norm = e.norm();
  res.diagnostics.limit_mask = options.respect_limits ? detail::at_limit_mask(chain, q) : 0u;
  return res;
}

/// Slave joint values closing the chain for master joints q_master and grasp (eqs 5-6 solved by
/// inverse_kinematics on the slave, from seed). Same status and diagnostics as inverse_kinematics.
template <typename Scalar, int NM, int NS, typename DM, typename DSeed>
IkResult<Scalar, NS> slave_position(const CooperativePair<Scalar, NM, NS>& pair, const Eigen::MatrixBase<DM>& q_master,
                                    const Grasp<Scalar>& grasp, const Eigen::MatrixBase<DSeed>& seed,
                                    const IkOptions<Scalar>& options = {}) noexcept {
  if (!detail::all_finite(q_master) || !grasp.finite()) {
    IkResult<Scalar, NS> res;
    res.q.setZero(pair.slave().size());
    res.status = Status::non_finite_input;
    return res;
  }
  return inverse_kinematics(pair.slave(), slave_target(pair, q_master, grasp), seed, options);
}

}  // namespace coopkin
