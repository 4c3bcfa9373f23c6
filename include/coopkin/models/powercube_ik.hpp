// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file models/powercube_ik.hpp
/// Closed-form inverse kinematics of the PowerCube arm of models/powercube.hpp: intersecting shoulder axes (j1, j2)
/// and a spherical wrist (j4, j5, j6) decouple position and orientation. Up to 8 branches (shoulder front/back x
/// elbow up/down x wrist flip), each flagged within/outside the joint limits. No iteration, no allocation.
///
/// Frames as in powercube.hpp: target = tool frame in the arm's base frame (origin at the shoulder, z up).
/// Wrist centre c = p - L3 z_tool. With rho, h the wrist centre's horizontal distance and height,
///   q1 = atan2(-c_x, c_y) (front) or that + pi (back, rho < 0),
///   cos q3 = (rho^2 + h^2 - L1^2 - L2^2) / (2 L1 L2),  q2 = atan2(h, rho) - atan2(L2 sin q3, L1 + L2 cos q3),
/// and the wrist is the Y-X-Y Euler decomposition of R_03^T R R_tool^T = Ry(q4) Rx(q5) Ry(q6).

#include <array>
#include <cmath>
#include <cstdint>

#include "../chain.hpp"
#include "../constants.hpp"
#include "../status.hpp"
#include "../detail/chain_pass.hpp"
#include "../detail/sincos.hpp"
#include "../ik.hpp"
#include "powercube.hpp"

namespace coopkin {
namespace models {

/// Branch bits of a PowerCube IK solution.
enum PowerCubeBranch : std::uint8_t {
  shoulder_back = 1u,  ///< the arm reaches over its yaw axis (q1 turned by pi, rho < 0)
  elbow_down = 2u,     ///< the other sign of q3
  wrist_flip = 4u,     ///< q5 -> -q5 (q4, q6 turned by pi)
};

/// One closed-form solution (branch) of the PowerCube IK.
template <typename Scalar>
struct PowerCubeIkSolution {
  Vector6<Scalar> q{Vector6<Scalar>::Zero()};  ///< joint values [rad]
  std::uint8_t branch{0};                      ///< PowerCubeBranch bits
  bool within_limits{false};   ///< every joint inside [lower, upper] (roll joints use the 2 pi equivalent that fits)
  bool wrist_singular{false};  ///< q5 = 0 or pi on this branch: q4, q6 only determined as a sum/difference
  JointFlags<6> limits{};      ///< Limit::position on the joints with no in-limit 2 pi equivalent
};

/// All branches. status: ok; singular (wrist singular, q5 = 0, the wrist centre on the j1 axis, or the elbow
/// stretched/folded, q3 = 0 or pi: exact solutions, but branches merge and a free joint pair is taken from
/// q_reference); unreachable (wrist centre out of the arm's reach: solutions
/// hold the nearest stretched/folded arm, finite, count = 0); non_finite_input / invalid_input (count = 0).
template <typename Scalar>
struct PowerCubeIkResult {
  Status status{Status::unreachable};                      ///< see above
  std::array<PowerCubeIkSolution<Scalar>, 8> solutions{};  ///< the branches, finite in every case
  int count{0};  ///< solutions[0 .. count) are exact (distinct branches; 4 when a singularity merges branches)
};

/// The 0.2 name of PowerCubeIkResult.
template <typename Scalar>
using PowerCubeIkAll [[deprecated("renamed PowerCubeIkResult in 0.3")]] = PowerCubeIkResult<Scalar>;

namespace detail_pc {
/// Largest |q_reference(i)| [rad] the closed-form IK accepts: analytic_singular / (4 epsilon), about 1.1e6 rad in
/// double and 21 rad in float. A 2 pi equivalent a + 2 pi k of that size is off its angle by about
/// |a + 2 pi k| * epsilon (the rounding of the sum and of 2 pi), i.e. a quarter of the analytic singularity threshold
/// (1e-9 rad in double); beyond it the wrapped joint value, and so FK of the solution, would be wrong (1e17 rad:
/// 2.86 residual).
template <typename Scalar>
Scalar reference_bound() noexcept {
  return Constants<Scalar>::analytic_singular() / (Scalar(4) * Constants<Scalar>::epsilon());
}
/// a wrapped into [-pi, pi) by arithmetic (no trigonometry).
template <typename Scalar>
Scalar wrap_pi(Scalar a) noexcept {
  using std::floor;
  const Scalar two_pi = Scalar(2) * pi<Scalar>;
  return a - two_pi * floor((a + pi<Scalar>) / two_pi);
}
/// The 2 pi equivalent of a that lies in [lo, hi] and is nearest to ref; returns false if none lies there.
template <typename Scalar>
bool nearest_equivalent(Scalar a, Scalar ref, Scalar lo, Scalar hi, Scalar& out) noexcept {
  using std::abs;
  using std::floor;
  const Scalar two_pi = Scalar(2) * pi<Scalar>;
  // candidate nearest to ref
  Scalar k = floor((ref - a) / two_pi + Scalar(0.5));
  Scalar best = a + k * two_pi;
  bool found = false;
  Scalar best_d = Scalar(0);
  for (int dk = -2; dk <= 2; ++dk) {
    const Scalar c = a + (k + Scalar(dk)) * two_pi;
    if (c < lo || c > hi) continue;
    const Scalar d = abs(c - ref);
    if (!found || d < best_d) {
      found = true;
      best_d = d;
      best = c;
    }
  }
  out = found ? best : wrap_pi(a);
  return found;
}
}  // namespace detail_pc

namespace detail_pc {
/// What every branch shares: the validated target, the wrist centre and the arm geometry.
template <typename Scalar>
struct Geometry {
  Scalar L1{0}, L2{0};                                   ///< upper and lower arm lengths [m]
  Matrix3<Scalar> R{Matrix3<Scalar>::Identity()};        ///< target rotation
  Matrix3<Scalar> Rtool_t{Matrix3<Scalar>::Identity()};  ///< tool rotation, transposed
  Scalar rho_abs{0}, h{0};                               ///< wrist centre: distance from the j1 axis, height [m]
  Scalar D{0}, Dc{0};                                    ///< cos q3 (law of cosines), and clamped to [-1, 1]
  bool reachable{false}, shoulder_singular{false}, elbow_singular{false};
  Scalar q1_front{0};  ///< q1 of the front shoulder branch [rad]
};

/// Validation and the shared geometry. Returns ok, invalid_input or non_finite_input.
template <typename Scalar>
Status prepare(const Chain<Scalar, 6>& arm, const Pose<Scalar>& target, const Vector6<Scalar>& q_reference,
               Geometry<Scalar>& g) noexcept {
  using std::abs;
  using std::atan2;
  using std::sqrt;
  if (!arm.valid()) return Status::invalid_input;
  if (!detail::all_finite(target.matrix()) || !detail::all_finite(q_reference)) return Status::non_finite_input;
  if (!detail::is_rotation(target.linear())) return Status::invalid_input;
  for (int i = 0; i < 6; ++i)
    if (abs(q_reference(i)) > reference_bound<Scalar>())
      return Status::invalid_input;  // its 2 pi equivalents are not exact
  g.L1 = arm.joint(2).origin_translation().y();
  g.L2 = arm.joint(3).origin_translation().y();
  const Scalar L3 = arm.tool_translation().y();
  const Scalar sing = Constants<Scalar>::analytic_singular();
  g.R = target.linear();
  g.Rtool_t = arm.tool_rotation().transpose();
  const Vector3<Scalar> c = target.translation() - L3 * g.R.col(2);
  g.rho_abs = sqrt(c.x() * c.x() + c.y() * c.y());
  g.h = c.z();
  g.D = (g.rho_abs * g.rho_abs + g.h * g.h - g.L1 * g.L1 - g.L2 * g.L2) / (Scalar(2) * g.L1 * g.L2);
  g.reachable = g.D >= Scalar(-1) - Scalar(8) * Constants<Scalar>::epsilon() &&
                g.D <= Scalar(1) + Scalar(8) * Constants<Scalar>::epsilon();
  g.Dc = g.D > Scalar(1) ? Scalar(1) : (g.D < Scalar(-1) ? Scalar(-1) : g.D);
  g.shoulder_singular = g.rho_abs < sing;
  g.elbow_singular = g.D > Scalar(1) - sing || g.D < Scalar(-1) + sing;  // q3 = 0 or pi: elbow branches coincide
  g.q1_front = g.shoulder_singular ? q_reference(0) : atan2(-c.x(), c.y());
  return Status::ok;
}

/// One shoulder/elbow branch (sb, eb): q1..q3 and the wrist rotation M = R_03^T R R_tool^T = Ry(q4) Rx(q5) Ry(q6).
template <typename Scalar>
struct ArmBranch {
  Scalar q1{0}, q2{0}, q3{0};
  Matrix3<Scalar> M{Matrix3<Scalar>::Identity()};
  Scalar cb{0}, sb_abs{0};  ///< cos q5 (clamped), |sin q5|
  bool wrist_singular{false};
};
template <typename Scalar>
ArmBranch<Scalar> arm_branch(const Geometry<Scalar>& g, int sb, int eb) noexcept {
  using std::atan2;
  using std::cos;
  using std::sin;
  using std::sqrt;
  ArmBranch<Scalar> a;
  a.q1 = sb ? g.q1_front + pi<Scalar> : g.q1_front;
  const Scalar rho = sb ? -g.rho_abs : g.rho_abs;
  const Scalar s3 = (eb ? Scalar(-1) : Scalar(1)) * sqrt(Scalar(1) - g.Dc * g.Dc);  // sin q3; cos q3 = Dc
  a.q3 = atan2(s3, g.Dc);
  a.q2 = atan2(g.h, rho) - atan2(g.L2 * s3, g.L1 + g.L2 * g.Dc);
  // R_03 = Rz(q1) Rx(q2 + q3), written out: one sin/cos pair per angle.
  Scalar c1, s1, c23, s23;
  detail::sincos(a.q1, s1, c1);
  detail::sincos(a.q2 + a.q3, s23, c23);
  Matrix3<Scalar> R03;
  R03 << c1, -s1 * c23, s1 * s23, s1, c1 * c23, -c1 * s23, Scalar(0), s23, c23;
  a.M.noalias() = R03.transpose() * g.R * g.Rtool_t;
  a.cb = a.M(1, 1) > Scalar(1) ? Scalar(1) : (a.M(1, 1) < Scalar(-1) ? Scalar(-1) : a.M(1, 1));
  a.sb_abs = sqrt(a.M(0, 1) * a.M(0, 1) + a.M(2, 1) * a.M(2, 1));
  a.wrist_singular = a.sb_abs < Constants<Scalar>::analytic_singular();
  return a;
}

/// The wrist joints of branch wb on arm branch a, as raw angles (before the 2 pi equivalents).
template <typename Scalar>
void wrist_angles(const ArmBranch<Scalar>& a, int wb, const Vector6<Scalar>& q_reference, Scalar& q4, Scalar& q5,
                  Scalar& q6) noexcept {
  using std::atan2;
  using std::cos;
  using std::sin;
  const Matrix3<Scalar>& M = a.M;
  if (!a.wrist_singular) {
    // sin q5 = +-sb_abs: only its sign enters q4 and q6.
    const Scalar sg = wb ? Scalar(-1) : Scalar(1);
    q5 = atan2(sg * a.sb_abs, a.cb);
    q4 = atan2(sg * M(0, 1), sg * M(2, 1));
    // q6 from what remains, N = (Ry(q4) Rx(q5))^T M = Ry(q6), rather than from M's row 1: near the singularity
    // q4 and q6 are each ill-determined, but so taken their errors cancel in the pose (backward stable).
    // The first column of Ry(q4) Rx(q5) is (c4, 0, -s4): N(0,0) and N(0,2) are it dotted with M's columns.
    Scalar c4, s4;
    detail::sincos(q4, s4, c4);
    q6 = atan2(c4 * M(0, 2) - s4 * M(2, 2), c4 * M(0, 0) - s4 * M(2, 0));
    return;
  }
  // M = Ry(q4 +- q6) (q5 = 0 or pi): keep q4 from the reference.
  // q5 = 0: M = Ry(q4 + q6). q5 = pi: M = Ry(q4 - q6) Rx(pi), so M Rx(pi)^T = Ry(q4 - q6).
  // Ry(phi) has (0,2) = sin phi and (0,0) = cos phi.
  q4 = q_reference(3);
  if (a.cb > Scalar(0)) {
    q5 = Scalar(0);
    q6 = atan2(M(0, 2), M(0, 0)) - q4;
  } else {
    q5 = pi<Scalar>;
    q6 = q4 - atan2(-M(0, 2), M(0, 0));
  }
}

/// The solution of branch bits from raw angles: each joint's 2 pi equivalent inside its limits nearest to the
/// reference, and the limit flags.
template <typename Scalar>
PowerCubeIkSolution<Scalar> make_solution(const Chain<Scalar, 6>& arm, const Scalar (&raw)[6],
                                          const Vector6<Scalar>& q_reference, unsigned branch,
                                          bool wrist_singular) noexcept {
  PowerCubeIkSolution<Scalar> s;
  s.branch = static_cast<std::uint8_t>(branch);
  s.wrist_singular = wrist_singular;
  s.within_limits = true;
  s.limits.reset(6);
  for (int i = 0; i < 6; ++i) {
    const auto& l = arm.joint(i).limits();
    Scalar v = raw[i];
    if (!nearest_equivalent(raw[i], q_reference(i), l.lower, l.upper, v)) {
      s.within_limits = false;
      s.limits.set(i, Limit::position);
    }
    s.q(i) = v;
  }
  return s;
}

/// Calls f(solution) for every branch of the target (distinct ones: 4 when a singularity merges branches);
/// returns true when some arm branch is at a wrist singularity.
template <typename Scalar, typename F>
bool for_each_branch(const Chain<Scalar, 6>& arm, const Geometry<Scalar>& g, const Vector6<Scalar>& q_reference,
                     F&& f) noexcept {
  bool any_wrist_singular = false;
  for (int sb = 0; sb < 2; ++sb) {
    for (int eb = 0; eb < (g.elbow_singular ? 1 : 2); ++eb) {
      const ArmBranch<Scalar> a = arm_branch(g, sb, eb);
      any_wrist_singular = any_wrist_singular || a.wrist_singular;
      for (int wb = 0; wb < (a.wrist_singular ? 1 : 2); ++wb) {  // the flip is the same family at a singularity
        Scalar raw[6] = {a.q1, a.q2, a.q3, Scalar(0), Scalar(0), Scalar(0)};
        wrist_angles(a, wb, q_reference, raw[3], raw[4], raw[5]);
        const unsigned bits =
            (sb ? unsigned(shoulder_back) : 0u) | (eb ? unsigned(elbow_down) : 0u) | (wb ? unsigned(wrist_flip) : 0u);
        f(make_solution(arm, raw, q_reference, bits, a.wrist_singular));
      }
    }
  }
  return any_wrist_singular;
}
}  // namespace detail_pc

/// All closed-form solutions for the tool pose `target`: eqs 5-6 solved in closed form for the slave (the paper
/// solves them numerically). `arm` must be powercube6(), possibly with other limits (its link lengths and tool offset
/// are read from it; its limits flag the branches).
/// Frames: target = base_T_tool in the arm's base frame.
/// \param arm the PowerCube chain
/// \param target base_T_tool wanted [m]
/// \param q_reference 6 joints [rad]: picks the 2 pi equivalents of the roll joints (nearest to it) and the free
///        joints at a singularity; |q_reference(i)| at most detail_pc::reference_bound() (analytic_singular /
///        (4 epsilon): ~1.1e6 rad in double, ~21 rad in float), beyond which no 2 pi equivalent near it is exact to
///        the solution's tolerance
/// \return up to 8 solutions of 6 joints [rad], with status ok; singular (exact solutions at a wrist/shoulder
///         singularity); unreachable (count = 0, solutions[0] the nearest stretched/folded arm); invalid_input
///         (invalid arm or rotation, |q_reference(i)| above the bound: count = 0); non_finite_input
template <typename Scalar>
PowerCubeIkResult<Scalar> powercube_ik_all(const Chain<Scalar, 6>& arm, const Pose<Scalar>& target,
                                           const Vector6<Scalar>& q_reference = Vector6<Scalar>::Zero()) noexcept {
  PowerCubeIkResult<Scalar> out;
  detail_pc::Geometry<Scalar> g;
  const Status st = detail_pc::prepare(arm, target, q_reference, g);
  if (st != Status::ok) {
    out.status = st;
    return out;
  }
  int n = 0;
  const bool any_wrist_singular = detail_pc::for_each_branch(
      arm, g, q_reference,
      [&](const PowerCubeIkSolution<Scalar>& sol) { out.solutions[static_cast<std::size_t>(n++)] = sol; });
  out.count = g.reachable ? n : 0;
  if (!g.reachable)
    out.status = Status::unreachable;
  else if (any_wrist_singular || g.shoulder_singular || g.elbow_singular)
    out.status = Status::singular;
  else
    out.status = Status::ok;
  return out;
}

/// The closed-form solution nearest to q_reference (weighted by nothing: plain joint-space distance) among the
/// branches within limits: what a controller needs for continuity (eqs 5-6: the slave position for the master's
/// pose). The reference's own branch is solved first; the other branches only when it is outside the limits or
/// another branch could be nearer (a bound on their distance decides).
/// \param arm, target, q_reference the arguments of powercube_ik_all (frames, bounds)
/// \return q (6 joints [rad]) with the residual from one FK evaluation (iterations = 0), and status ok (FK(q) matches
///         the target to rounding); singular (the returned solution is at a wrist, shoulder or elbow singularity,
///         free joint from q_reference: usable with care, ok() is false); joint_limit (solutions exist, none within
///         limits; q = the nearest anyway, res.limits flags the joints outside); unreachable (q = nearest
///         stretched/folded configuration, finite); non_finite_input / invalid_input (q = q_reference if finite,
///         else 0; invalid_input also for a q_reference beyond the bound of powercube_ik_all)
/// \see powercube_ik_all
template <typename Scalar>
IkResult<Scalar, 6> powercube_ik_nearest(const Chain<Scalar, 6>& arm, const Pose<Scalar>& target,
                                         const Vector6<Scalar>& q_reference) noexcept {
  using std::sin;
  IkResult<Scalar, 6> res;
  res.q = detail::all_finite(q_reference) ? q_reference : Vector6<Scalar>::Zero();
  res.limits.reset(6);
  res.at_limit.reset(6);
  // Fast path: the branch the reference is on. When its solution is inside the limits and nearer to the reference
  // than any other branch can be, it is the answer of the search over all branches below, for a quarter of the work.
  // Every other branch differs from it in q1 by pi (shoulder), in the sign of q3 (elbow: same |q3|) or, on the same
  // arm branch, by (q4 + pi, -q5, q6 + pi) (wrist): the distance of those components alone bounds its distance.
  detail_pc::Geometry<Scalar> g;
  Status st = detail_pc::prepare(arm, target, q_reference, g);
  if (st != Status::ok) {
    res.status = st;
    return res;
  }
  bool found = false;
  if (g.reachable && !g.shoulder_singular && !g.elbow_singular) {
    using detail_pc::wrap_pi;
    const int sb =
        wrap_pi(q_reference(0) - g.q1_front) * wrap_pi(q_reference(0) - g.q1_front) >
                wrap_pi(q_reference(0) - g.q1_front - pi<Scalar>) * wrap_pi(q_reference(0) - g.q1_front - pi<Scalar>)
            ? 1
            : 0;
    const int eb = sin(q_reference(2)) < Scalar(0) ? 1 : 0;
    const detail_pc::ArmBranch<Scalar> a = detail_pc::arm_branch(g, sb, eb);
    if (!a.wrist_singular) {
      const int wb = sin(q_reference(4)) < Scalar(0) ? 1 : 0;
      Scalar raw[6] = {a.q1, a.q2, a.q3, Scalar(0), Scalar(0), Scalar(0)};
      detail_pc::wrist_angles(a, wb, q_reference, raw[3], raw[4], raw[5]);
      const unsigned bits =
          (sb ? unsigned(shoulder_back) : 0u) | (eb ? unsigned(elbow_down) : 0u) | (wb ? unsigned(wrist_flip) : 0u);
      const PowerCubeIkSolution<Scalar> s = detail_pc::make_solution(arm, raw, q_reference, bits, false);
      if (s.within_limits) {
        auto sq = [](Scalar x) { return x * x; };
        const Scalar d = (s.q - q_reference).squaredNorm();
        const Scalar lb_shoulder = sq(wrap_pi(raw[0] + pi<Scalar> - q_reference(0)));
        const Scalar lb_elbow = sq(wrap_pi(-raw[2] - q_reference(2)));
        const Scalar lb_wrist = sq(wrap_pi(raw[3] + pi<Scalar> - q_reference(3))) +
                                sq(wrap_pi(-raw[4] - q_reference(4))) +
                                sq(wrap_pi(raw[5] + pi<Scalar> - q_reference(5)));
        // The margin covers the rounding of the distances: relative to d, and absolute for the wrapped sums, whose
        // error grows with the reference's magnitude (up to reference_bound()).
        const Scalar eps = Constants<Scalar>::epsilon();
        const Scalar mag = Scalar(1) + q_reference.cwiseAbs().maxCoeff();
        const Scalar dm = d * (Scalar(1) + Scalar(64) * eps) + Scalar(64) * eps * mag * mag;
        if (dm < lb_shoulder && dm < lb_elbow && dm < lb_wrist) {
          res.q = s.q;
          res.status = Status::ok;
          found = true;
        }
      }
    }
  }
  if (!found) {
    // Every branch (as powercube_ik_all), keeping the best: in-limit first, then nearest to the reference. When the
    // target is out of reach the first branch is the nearest stretched/folded arm (ranked like the others).
    bool have = false, best_in = false, best_singular = false;
    Scalar best_d = Scalar(0);
    detail_pc::for_each_branch(arm, g, q_reference, [&](const PowerCubeIkSolution<Scalar>& sol) {
      if (have && !g.reachable) return;  // unreachable: the first candidate stands for the nearest arm
      const Scalar d = (sol.q - q_reference).squaredNorm();
      if (!have || (sol.within_limits && !best_in) || (sol.within_limits == best_in && d < best_d)) {
        have = true;
        best_d = d;
        best_in = sol.within_limits;
        best_singular = sol.wrist_singular;
        res.q = sol.q;
      }
    });
    if (!g.reachable)
      res.status = Status::unreachable;
    else if (best_singular || g.shoulder_singular || g.elbow_singular)  // singular describes the returned solution
      res.status = Status::singular;
    else
      res.status = Status::ok;
    if ((usable(res.status) || res.status == Status::singular) && !best_in) res.status = Status::joint_limit;
  }
  detail::flag_ik_limits(arm, res);
  detail::PassOut<Scalar, 6> pass;
  detail::chain_pass<detail::kPose>(arm, res.q, pass);
  res.residual = detail::pose_difference<Scalar>(pass.R, pass.p, target.linear(), target.translation());
  res.diagnostics.residual_norm = detail::safe_norm(res.residual);
  return res;
}

}  // namespace models
}  // namespace coopkin

// Precompiled instances (coopkin::instances, detail/instances.hpp): declared here, defined in the library.
#if defined(COOPKIN_EXTERN_INSTANCES) && !defined(COOPKIN_DEFINE_INSTANCES)
#include "../detail/instances.hpp"
namespace coopkin {
COOPKIN_INSTANCES_POWERCUBE_IK(extern, double)
COOPKIN_INSTANCES_POWERCUBE_IK(extern, float)
}  // namespace coopkin
#endif
