// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file ik.hpp
/// Generic inverse kinematics of one chain: projected Levenberg-Marquardt within joint limits, bounded iterations.

#include <cmath>
#include <cstdint>
#include <limits>

#include "chain.hpp"
#include "constants.hpp"
#include "detail/chain_pass.hpp"
#include "detail/so3.hpp"
#include "status.hpp"

namespace coopkin {

/// Options of inverse_kinematics (and of slave_position, workspace queries).
template <typename Scalar>
struct IkOptions {
  /// Bound on Jacobian evaluations / LM solves of one run (from the seed, or from one restart seed); >= 0
  /// (0 = evaluate the seed only). Default 100.
  int max_iterations{100};
  /// Restarts from new seeds after the run from the seed ends above tolerance (stalled or at max_iterations);
  /// >= 0 (0 = the seed run only, the real-time setting: a restart's answer may lie far from the seed). The
  /// seeds are deterministic, spread over the joint limits (see inverse_kinematics). Default 200.
  int max_restarts{200};
  /// Bound on the iterations summed over the seed run and all restarts (each run counts at least 1, so
  /// max_iterations = 0 is bounded too): the bound on the work, i.e. the time, of one call; >= 0 (0 = evaluate
  /// the seed only). Default 2000: a call that fails costs at most this many iterations (each a Jacobian pass,
  /// an n x n Cholesky solve per damping retry and an FK pass per retry); a solvable target usually far fewer.
  int max_total_iterations{2000};
  Scalar position_tolerance{Constants<Scalar>::ik_position_tolerance()};  ///< [m] finite, > 0
  Scalar rotation_tolerance{Constants<Scalar>::ik_rotation_tolerance()};  ///< [rad] finite, > 0
  Scalar initial_damping{Scalar(1e-2)};  ///< LM parameter mu, relative to diag(J^T J) [1]; finite, >= 0
  Scalar max_step{Scalar(0.5)};          ///< largest joint step per iteration (inf-norm) [rad or m]; > 0, inf = none
  /// Project every iterate (and the seed) onto [lower, upper]: a revolute joint is first moved by whole turns
  /// (2 pi) into its limits when that is possible, else clamped. Off: the iterates are free; only the answer's
  /// revolute joints are moved by whole turns into their limits where possible.
  bool respect_limits{true};
  bool position_only{false};  ///< solve for the tool position only (orientation free)
  /// max_iterations, max_restarts, max_total_iterations >= 0, tolerances finite and > 0, initial_damping finite
  /// and >= 0, max_step > 0 (infinite = no bound). inverse_kinematics answers Status::invalid_input otherwise.
  bool valid() const noexcept {
    using std::isfinite;
    return max_iterations >= 0 && max_restarts >= 0 && max_total_iterations >= 0 && isfinite(position_tolerance) &&
           position_tolerance > Scalar(0) && isfinite(rotation_tolerance) && rotation_tolerance > Scalar(0) &&
           isfinite(initial_damping) && initial_damping >= Scalar(0) && max_step > Scalar(0);
  }
};

/// Result of inverse_kinematics. residual = [p_target - p; log(R_target R^T)] at the returned q (base frame);
/// diagnostics.residual_norm = its norm, iterations (summed over all runs), restarts, damping = final mu.
template <typename Scalar, int N>
struct IkResult {
  Status status{Status::not_converged};               ///< see inverse_kinematics
  JointVector<Scalar, N> q;                           ///< joint values [rad or m], always finite
  Vector6<Scalar> residual{Vector6<Scalar>::Zero()};  ///< [m; rad] at q, base frame
  /// Limit::position for each joint of q outside [lower, upper] (only possible with respect_limits off, or for a
  /// joint_limit answer of the closed-form IK).
  JointFlags<N> limits{};
  /// Limit::position for each joint of q resting on (or beyond) a position limit: with respect_limits, the joints
  /// a not_converged answer may be stuck against.
  JointFlags<N> at_limit{};
  Diagnostics<Scalar> diagnostics{};  ///< iterations, restarts, final damping, residual norm
  /// q may be commanded: usable(status) and no joint outside its limits.
  bool ok() const noexcept { return usable(status) && limits.none(); }
};

namespace detail {
/// True for a revolute joint whose limits span a whole turn or more (or are unlimited): a value beyond one bound
/// is the rotation of a value inside, so the limits never block it.
template <typename Scalar>
bool full_turn(const Joint<Scalar>& j) noexcept {
  const auto& l = j.limits();
  return j.type() == JointType::revolute && l.upper - l.lower >= Scalar(2) * pi<Scalar>;
}
/// x (finite) moved by whole turns (2 pi) into [lower, upper] when some number of turns does it, choosing the
/// value nearest x (the fewest turns); x itself when it is inside or no number of turns fits. One fmod, no loop:
/// exact remainders for any magnitude (a huge x in float lands somewhere in the limits, as good as any).
template <typename Scalar>
Scalar wrap_into(Scalar x, Scalar lower, Scalar upper) noexcept {
  using std::fmod;
  using std::isfinite;
  const Scalar turn = Scalar(2) * pi<Scalar>;
  if (x > upper) {  // the largest x - k turn <= upper
    const Scalar d = x - upper;
    if (!isfinite(d)) return x;
    const Scalar r = fmod(d, turn);
    const Scalar c = r > Scalar(0) ? upper - (turn - r) : upper;
    return c >= lower ? c : x;
  }
  if (x < lower) {  // the smallest x + k turn >= lower
    const Scalar d = lower - x;
    if (!isfinite(d)) return x;
    const Scalar r = fmod(d, turn);
    const Scalar c = r > Scalar(0) ? lower + (turn - r) : lower;
    return c <= upper ? c : x;
  }
  return x;
}
/// Projection onto the joint limits: a revolute joint outside them is moved by whole turns inside when possible
/// (wrap_into), and clamped otherwise; prismatic joints are clamped.
template <typename Scalar, int N>
void project_to_limits(const Chain<Scalar, N>& chain, JointVector<Scalar, N>& q) noexcept {
  for (int i = 0; i < chain.size(); ++i) {
    const auto& l = chain.joint(i).limits();
    Scalar x = q(i);
    if (x >= l.lower && x <= l.upper) continue;
    if (chain.joint(i).type() == JointType::revolute) x = wrap_into(x, l.lower, l.upper);
    if (x < l.lower) x = l.lower;
    if (x > l.upper) x = l.upper;
    q(i) = x;
  }
}
/// Revolute joints outside their limits moved by whole turns inside where possible (nothing clamped).
template <typename Scalar, int N>
void wrap_to_limits(const Chain<Scalar, N>& chain, JointVector<Scalar, N>& q) noexcept {
  for (int i = 0; i < chain.size(); ++i) {
    const auto& l = chain.joint(i).limits();
    if (chain.joint(i).type() == JointType::revolute) q(i) = wrap_into(q(i), l.lower, l.upper);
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
/// The restart seeds of inverse_kinematics: the additive recurrence u_k = frac(1/2 + k alpha) (Roberts' R_n
/// sequence: alpha_i = phi^-(i+1), phi the root > 1 of x^(n+1) = x + 1), low-discrepancy in any number of joints
/// and deterministic. Joint i's u in [0, 1) maps onto its limits [lower, upper]; onto a window of one turn,
/// [-pi, pi] where the limits contain it, for a revolute joint whose limits span more (or are unlimited); onto a
/// 1 m window for a prismatic joint with an unlimited side. No allocation for fixed N.
template <typename Scalar, int N>
class RestartSeeds {
 public:
  RestartSeeds() = default;
  explicit RestartSeeds(int n) { reset(n); }
  /// Restart the sequence for n joints (no allocation when the size is unchanged).
  void reset(int n) noexcept {
    using std::pow;
    alpha_.resize(n);
    u_.resize(n);
    Scalar phi(2);
    for (int k = 0; k < 64; ++k) phi = pow(Scalar(1) + phi, Scalar(1) / Scalar(n + 1));  // a contraction
    Scalar a(1);
    for (int i = 0; i < n; ++i) {
      a /= phi;
      alpha_(i) = a;  // in (0, 1)
      u_(i) = Scalar(0.5);
    }
  }
  /// The next seed, inside the limits.
  void next(const Chain<Scalar, N>& chain, JointVector<Scalar, N>& seed) noexcept {
    for (int i = 0; i < chain.size(); ++i) {
      u_(i) += alpha_(i);
      if (u_(i) >= Scalar(1)) u_(i) -= Scalar(1);
      const Scalar u = u_(i);
      const auto& l = chain.joint(i).limits();
      Scalar lo = l.lower, hi = l.upper;
      const bool revolute = chain.joint(i).type() == JointType::revolute;
      const Scalar half = revolute ? pi<Scalar> : Scalar(0.5);  // half window [rad or m]
      if (revolute ? full_turn(chain.joint(i)) : !(hi - lo < std::numeric_limits<Scalar>::infinity())) {
        using std::max;
        using std::min;
        const Scalar c = min(max(Scalar(0), lo + half), hi - half);  // 0 where the window fits around it
        lo = c - half;
        hi = c + half;
      }
      seed(i) = lo * (Scalar(1) - u) + hi * u;  // no overflow for any finite limits
    }
    project_to_limits(chain, seed);
  }

 private:
  JointVector<Scalar, N> alpha_;
  JointVector<Scalar, N> u_;
};

/// Every buffer ik_solve works in (kept by IkSolver, sized once by reserve(): no heap per call).
template <typename Scalar, int N>
struct IkScratch {
  PassOut<Scalar, N> pass;
  Eigen::Matrix<Scalar, N, N> H, A;               ///< J^T J and the damped system
  JointVector<Scalar, N> q, g, gg, dq, xn, x, w;  ///< iterates, gradient, step
  Eigen::Matrix<std::uint8_t, N, 1> frozen;       ///< joints held by the active set
  RestartSeeds<Scalar, N> seeds;
  /// Size every buffer for n joints (allocates; a no-op for fixed sizes).
  void reserve(Eigen::Index n) {
    if constexpr (N == Eigen::Dynamic) {
      pass.J.resize(6, n);
      H.resize(n, n);
      A.resize(n, n);
      for (JointVector<Scalar, N>* v : {&q, &g, &gg, &dq, &xn, &x, &w}) v->resize(n);
      frozen.resize(n);
      seeds.reset(static_cast<int>(n));
    }
  }
};

/// H = J^T J and g = J^T e for a 6 x n J, in plain loops: the same arithmetic, in the same order, for fixed and
/// run-time sizes (so both find the same iterates), and no temporaries.
template <typename Scalar, int N>
void normal_equations(const JacobianMatrix<Scalar, N>& J, const Vector6<Scalar>& e, int n,
                      Eigen::Matrix<Scalar, N, N>& H, JointVector<Scalar, N>& g) noexcept {
  for (int j = 0; j < n; ++j) {
    for (int i = j; i < n; ++i) {
      Scalar h(0);
      for (int k = 0; k < 6; ++k) h += J(k, i) * J(k, j);
      H(i, j) = h;
      H(j, i) = h;
    }
    Scalar gj(0);
    for (int k = 0; k < 6; ++k) gj += J(k, j) * e(k);
    g(j) = gj;
  }
}

/// Solve A x = b for symmetric positive definite A by Cholesky (A's lower triangle is overwritten by L), in plain
/// loops (the same arithmetic for fixed and run-time sizes, no allocation). False when a pivot is not positive
/// and finite (A not numerically positive definite): x is then not set.
template <typename Scalar, int N>
bool cholesky_solve(Eigen::Matrix<Scalar, N, N>& A, const JointVector<Scalar, N>& b, int n,
                    JointVector<Scalar, N>& x) noexcept {
  using std::sqrt;
  for (int j = 0; j < n; ++j) {
    Scalar d = A(j, j);
    for (int k = 0; k < j; ++k) d -= A(j, k) * A(j, k);
    if (!(d > Scalar(0)) || !(d < std::numeric_limits<Scalar>::infinity())) return false;
    const Scalar l = sqrt(d);
    A(j, j) = l;
    for (int i = j + 1; i < n; ++i) {
      Scalar v = A(i, j);
      for (int k = 0; k < j; ++k) v -= A(i, k) * A(j, k);
      A(i, j) = v / l;
    }
  }
  for (int i = 0; i < n; ++i) {  // L y = b
    Scalar v = b(i);
    for (int k = 0; k < i; ++k) v -= A(i, k) * x(k);
    x(i) = v / A(i, i);
  }
  for (int i = n - 1; i >= 0; --i) {  // L^T x = y
    Scalar v = x(i);
    for (int k = i + 1; k < n; ++k) v -= A(k, i) * x(k);
    x(i) = v / A(i, i);
  }
  return true;
}

template <typename Scalar, int N, typename DSeed>
Status ik_solve(const Chain<Scalar, N>& chain, const Pose<Scalar>& target_pose, const Eigen::MatrixBase<DSeed>& seed,
                const IkOptions<Scalar>& options, IkResult<Scalar, N>& res, IkScratch<Scalar, N>& ws) noexcept;

}  // namespace detail

/// Joint values q with FK(q) = target_pose (tool frame in the chain's base frame), starting from seed.
/// Levenberg-Marquardt on e = [p_target - p(q); log(R_target R(q)^T)] (base frame, m and rad unweighted):
///   (J^T J + mu diag(J^T J + I)) dq = J^T e, accepted when |e| decreases (mu /= 10), else mu *= 10;
/// with respect_limits each iterate is projected onto the joint limits (a seed outside them is projected too;
/// a revolute joint is moved by whole turns into its limits where that is possible, clamped otherwise). When the
/// run from the seed ends above tolerance (a stall: a local minimum, a joint limit; or max_iterations), the solve
/// restarts from deterministic seeds spread over the joint limits (detail::RestartSeeds, a low-discrepancy
/// sequence), up to max_restarts times and max_total_iterations iterations in all; the first run that meets
/// the tolerances is returned, else the run with the lowest residual. The seed run is always run to its end, so
/// whenever it succeeds its answer is returned (restarts never replace it); a restart run whose |e| does not
/// halve within 5 iterations is abandoned for the next seed. Bounded: at most max_total_iterations LM steps, and
/// as many Jacobian evaluations plus one per run (at its seed) (each step retries with tenfold damping until mu >
/// 1/eps: at most 32 solves in double, 15 in float, times n + 1 active-set passes). No allocation for fixed N
/// (IkSolver: none for run-time sizes either). Eqs 5-6 solved for one chain (the slave's closed-chain pose).
/// Frames: target_pose and the residual in the chain's base frame.
/// \param chain the serial chain
/// \param seed joint values to start from [rad or m], chain.size() entries
/// \param target_pose base_T_tool wanted [m]
/// \param options tolerances [m, rad], iteration and restart bounds, limits (IkOptions)
/// \return q [rad or m] (chain.size() entries) and the 6-vector residual [m; rad], with status ok (both tolerances
///         met); not_converged (no run met the tolerances within max_restarts and max_total_iterations: a local
///         minimum, a joint limit, or a target outside the workspace that the reach test cannot rule out; q = the
///         lowest-residual run's answer); unreachable (only when provably out of reach: the target lies beyond
///         chain.reach(), answered at once with q = the projected seed and 0 iterations); invalid_input (invalid
///         chain or options, size mismatch, target rotation not orthonormal: q = 0); non_finite_input (NaN/Inf in
///         target or seed: q = zeros projected onto the limits)
template <typename Scalar, int N, typename DSeed>
IkResult<Scalar, N> inverse_kinematics(const Chain<Scalar, N>& chain, const Eigen::MatrixBase<DSeed>& seed,
                                       const Pose<Scalar>& target_pose,
                                       const IkOptions<Scalar>& options = {}) noexcept {
  IkResult<Scalar, N> res;
  detail::IkScratch<Scalar, N> ws;
  res.status = detail::ik_solve(chain, target_pose, seed, options, res, ws);
  return res;
}

/// The 0.2 argument order of inverse_kinematics (target before seed), kept for one release.
/// \param chain, target_pose, seed, options the arguments of inverse_kinematics, in the 0.2 order
/// \return inverse_kinematics' result and statuses
/// \see inverse_kinematics
template <typename Scalar, int N, typename DSeed>
[[deprecated(
    "0.3: inverse_kinematics(chain, seed, target_pose, options): the state before the command")]] IkResult<Scalar, N>
inverse_kinematics(const Chain<Scalar, N>& chain, const Pose<Scalar>& target_pose, const Eigen::MatrixBase<DSeed>& seed,
                   const IkOptions<Scalar>& options = {}) noexcept {
  return inverse_kinematics(chain, seed, target_pose, options);
}

namespace detail {

/// The body of inverse_kinematics, in the buffers of ws; writes res (q has the chain's size on return).
template <typename Scalar, int N, typename DSeed>
Status ik_solve(const Chain<Scalar, N>& chain, const Pose<Scalar>& target_pose, const Eigen::MatrixBase<DSeed>& seed,
                const IkOptions<Scalar>& options, IkResult<Scalar, N>& res, IkScratch<Scalar, N>& ws) noexcept {
  const int n = N == Eigen::Dynamic ? chain.size() : N;  // a constant for fixed N (the optimiser sees the bounds)
  res.diagnostics = Diagnostics<Scalar>{};
  res.residual.setZero();
  res.q.setZero(n);
  res.limits.reset(n);
  res.at_limit.reset(n);
  if (!chain.valid() || seed.size() != n || !detail::all_finite(target_pose.translation()) ||
      !detail::all_finite(target_pose.linear())) {
    return (chain.valid() && seed.size() == n) ? Status::non_finite_input : Status::invalid_input;
  }
  if (!detail::is_rotation(target_pose.linear())) return Status::invalid_input;
  if (!detail::all_finite(seed)) {
    if (options.respect_limits) detail::project_to_limits(chain, res.q);
    return Status::non_finite_input;
  }
  if (!options.valid()) return Status::invalid_input;
  const Matrix3<Scalar> Rt = target_pose.linear();
  const Vector3<Scalar> pt = target_pose.translation();

  ws.H.resize(n, n);  // no-ops when the scratch is sized (IkSolver) or the size is fixed
  ws.A.resize(n, n);
  for (JointVector<Scalar, N>* v : {&ws.g, &ws.gg, &ws.dq, &ws.xn}) v->resize(n);
  JointVector<Scalar, N>& q = ws.q;
  q = seed;
  if (options.respect_limits) detail::project_to_limits(chain, q);
  detail::PassOut<Scalar, N>& pass = ws.pass;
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
    res.diagnostics.residual_norm = detail::safe_norm(res.residual);
    res.diagnostics.damping = options.initial_damping;
    detail::flag_ik_limits(chain, res);
    return Status::unreachable;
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

  const Scalar eps = Constants<Scalar>::epsilon();
  // One LM run from x (updated in place) with at most max_it iterations; may_abandon: a restart follows if
  // this run fails.
  struct Run {
    Vector6<Scalar> e;
    Scalar mu;
    int iterations;
    bool converged;
  };
  auto run = [&](JointVector<Scalar, N>& x, int max_it, bool may_abandon) {
    Vector6<Scalar> e = error_at(x, true);
    Scalar cost = e.squaredNorm();
    Scalar mu = options.initial_damping;
    bool done = false;
    int it = 0;
    Scalar cost_mark = cost;
    for (; it < max_it; ++it) {
      if (!detail::all_finite(e)) break;
      if (converged(e)) {
        done = true;
        break;
      }
      // A restart run with slow progress (|e| not halved in the last 5 iterations: a local minimum, a crawl along
      // a limit) is abandoned when another restart is left: cheaper than finishing it (robot corpus, test_ik).
      if (may_abandon && it > 0 && it % 5 == 0) {
        if (cost > Scalar(0.25) * cost_mark) break;
        cost_mark = cost;
      }
      // pass.J holds the Jacobian at x here.
      Eigen::Matrix<Scalar, N, N>& H = ws.H;
      JointVector<Scalar, N>& g = ws.g;
      detail::normal_equations<Scalar, N>(pass.J, e, n, H, g);
      bool accepted = false;
      bool stalled = false;
      while (!accepted) {
        // Active set: a joint resting on a limit whose step points outward is frozen and the step re-solved, so
        // the other joints still make progress (plain clamping would stall there). A revolute joint whose limits
        // span a whole turn is never frozen: the projection moves it by a turn instead.
        JointVector<Scalar, N>& dq = ws.dq;
        // frozen(j) != 0: joint j is held this iteration (any number of joints; each pass freezes at least one
        // more joint or ends, so at most n + 1 passes).
        Eigen::Matrix<std::uint8_t, N, 1>& frozen = ws.frozen;
        frozen.setZero(n);
        bool solved = false;
        for (int pass_i = 0; pass_i <= n; ++pass_i) {
          Eigen::Matrix<Scalar, N, N>& A = ws.A;
          A = H;
          for (int j = 0; j < n; ++j) A(j, j) += mu * (H(j, j) + Scalar(1));
          JointVector<Scalar, N>& gg = ws.gg;
          gg = g;
          for (int j = 0; j < n; ++j) {
            if (frozen(j) != 0u) {
              A.row(j).setZero();
              A.col(j).setZero();
              A(j, j) = Scalar(1);
              gg(j) = Scalar(0);
            }
          }
          // A = J^T J + mu (diag + I) is positive definite for mu > 0; with mu = 0 (a plain Gauss-Newton first
          // step) or a rank that rounding hides it may not be: the step is then rejected and mu grows (below).
          solved = detail::cholesky_solve<Scalar, N>(A, gg, n, dq);
          if (!solved || !options.respect_limits) break;
          bool more = false;
          for (int j = 0; j < n; ++j) {
            const auto& l = chain.joint(j).limits();
            if (frozen(j) == 0u && !detail::full_turn(chain.joint(j)) &&
                ((x(j) <= l.lower && dq(j) < Scalar(0)) || (x(j) >= l.upper && dq(j) > Scalar(0)))) {
              frozen(j) = 1u;
              more = true;
            }
          }
          if (!more) break;
        }
        if (!solved) dq.setZero(n);
        const Scalar dmax = dq.cwiseAbs().maxCoeff();
        if (dmax > options.max_step) dq *= options.max_step / dmax;
        JointVector<Scalar, N>& xn = ws.xn;
        xn = x + dq;
        if (options.respect_limits) detail::project_to_limits(chain, xn);
        const Scalar step = (xn - x).norm();
        if (solved && !(step > eps * (Scalar(1) + x.norm()))) {
          stalled = true;
          break;
        }
        const Scalar cn = solved ? error_at(xn, false).squaredNorm() : std::numeric_limits<Scalar>::infinity();
        if (cn < cost) {
          x = xn;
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
      e = error_at(x, true);
      if (stalled) {
        done = converged(e);
        ++it;
        break;
      }
    }
    if (!done && detail::all_finite(e) && converged(e)) done = true;
    return Run{e, mu, it, done};
  };
  // A run that does no iteration (max_iterations = 0) still counts one unit of work, so every loop is bounded.
  auto work = [](int iterations) { return iterations > 0 ? iterations : 1; };
  auto better = [](const Vector6<Scalar>& a, const Vector6<Scalar>& b) {  // a has the lower residual
    const Scalar ca = a.squaredNorm(), cb = b.squaredNorm();
    using std::isfinite;
    return ca < cb || (isfinite(ca) && !isfinite(cb));
  };

  const int total = options.max_total_iterations;
  // The seed run is never abandoned for slow progress: whenever it alone would succeed, its answer (the one
  // nearest the caller's seed) is returned, with or without restarts.
  Run best = run(q, options.max_iterations < total ? options.max_iterations : total, false);
  int used = work(best.iterations);
  int iterations = best.iterations;
  int restarts = 0;
  if (!best.converged && options.max_restarts > 0 && used < total) {
    JointVector<Scalar, N>& x = ws.x;
    x.resize(n);
    detail::RestartSeeds<Scalar, N>& seeds = ws.seeds;
    seeds.reset(n);
    while (restarts < options.max_restarts && used < total) {
      ++restarts;
      seeds.next(chain, x);
      const int left = total - used;
      const int it_max = options.max_iterations < left ? options.max_iterations : left;
      const Run r = run(x, it_max, restarts < options.max_restarts);
      used += work(r.iterations);
      iterations += r.iterations;
      if (r.converged || better(r.e, best.e)) {
        best = r;
        q = x;
      }
      if (r.converged) break;
    }
  }
  Vector6<Scalar> e = best.e;
  if (!options.respect_limits) {  // the answer's revolute joints moved by whole turns into their limits
    JointVector<Scalar, N>& w = ws.w;
    w = q;
    detail::wrap_to_limits(chain, w);
    if (w != q) {
      const Vector6<Scalar> ew = error_at(w, false);
      if (!best.converged || converged(ew)) {
        q = w;
        e = ew;
      }
    }
  }
  Status status = best.converged ? Status::ok : Status::not_converged;
  if (!detail::all_finite(e)) {  // cannot happen for finite inputs within reach; never hand out NaN
    e.setZero();
    status = Status::not_converged;
  }
  res.q = q;
  res.residual = e;
  res.diagnostics.iterations = iterations;
  res.diagnostics.restarts = restarts;
  res.diagnostics.damping = best.mu;
  res.diagnostics.residual_norm = detail::safe_norm(e);
  detail::flag_ik_limits(chain, res);
  return status;
}

}  // namespace detail

}  // namespace coopkin

// Precompiled instances (coopkin::instances, detail/instances.hpp): declared here, defined in the library.
#if defined(COOPKIN_EXTERN_INSTANCES) && !defined(COOPKIN_DEFINE_INSTANCES)
#include "detail/instances.hpp"
namespace coopkin {
COOPKIN_INSTANCES_FOR_CHAINS(COOPKIN_INSTANCES_IK, extern, double)
COOPKIN_INSTANCES_FOR_CHAINS(COOPKIN_INSTANCES_IK, extern, float)
}  // namespace coopkin
#endif
