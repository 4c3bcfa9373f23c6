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
  Eigen::Matrix<Scalar, 6, 1> q{Eigen::Matrix<Scalar, 6, 1>::Zero()};  ///< joint values [rad]
  std::uint8_t branch{0};      ///< PowerCubeBranch bits
  bool within_limits{false};   ///< every joint inside [lower, upper] (roll joints use the 2 pi equivalent that fits)
  std::uint32_t limit_mask{0}; ///< joints with no in-limit equivalent
};

/// All branches. status: ok; singular (wrist singular, q5 = 0, the wrist centre on the j1 axis, or the elbow
/// stretched/folded, q3 = 0 or pi: exact solutions, but branches merge and a free joint pair is taken from
/// q_reference); unreachable (wrist centre out of the arm's reach: solutions
/// hold the nearest stretched/folded arm, finite, count = 0); non_finite_input / invalid_input (count = 0).
template <typename Scalar>
struct PowerCubeIkAll {
  Status status{Status::unreachable};                      ///< see above
  std::array<PowerCubeIkSolution<Scalar>, 8> solutions{};  ///< the branches, finite in every case
  int count{0};  ///< solutions[0 .. count) are exact (distinct branches; 4 when a singularity merges branches)
};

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
  const Scalar pi = Scalar(3.14159265358979323846), two_pi = Scalar(2) * pi;
  return a - two_pi * floor((a + pi) / two_pi);
}
/// The 2 pi equivalent of a that lies in [lo, hi] and is nearest to ref; returns false if none lies there.
template <typename Scalar>
bool nearest_equivalent(Scalar a, Scalar ref, Scalar lo, Scalar hi, Scalar& out) noexcept {
  using std::floor;
  using std::abs;
  const Scalar two_pi = Scalar(2 * 3.14159265358979323846);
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

/// All closed-form solutions for the tool pose `target` (base frame of `arm`). `arm` must be powercube6() (its link
/// lengths and tool offset are read from it; its limits flag the branches). q_reference picks the 2 pi equivalents of
/// the roll joints (nearest to it) and the free joints at a singularity; |q_reference(i)| must not exceed
/// detail_pc::reference_bound() (analytic_singular / (4 epsilon): ~1.1e6 rad in double, ~21 rad in float), beyond which
/// no 2 pi equivalent near it is exact to the solution's tolerance (invalid_input, count = 0).
/// - Frames: target = base_T_tool in the arm's base frame.
/// - Units: m, rad.
/// - Sizes: up to 8 solutions of 6 joints; q_reference has 6 entries.
/// - Pre: arm is powercube6() (possibly with other limits); validity, finiteness and an orthonormal rotation are
/// - checked.
/// - Status: ok; singular (exact solutions at a wrist/shoulder singularity); unreachable (count = 0, solutions[0] the
/// - nearest stretched/folded arm); invalid_input (invalid arm or rotation, |q_reference(i)| above the bound);
/// - non_finite_input.
/// - Eq: 5-6 solved in closed form for the slave (the paper solves them numerically).
template <typename Scalar>
PowerCubeIkAll<Scalar> powercube_ik_all(const Chain<Scalar, 6>& arm, const Pose<Scalar>& target,
                                        const Eigen::Matrix<Scalar, 6, 1>& q_reference =
                                            Eigen::Matrix<Scalar, 6, 1>::Zero()) noexcept {
  using std::acos;
  using std::atan2;
  using std::abs;
  using std::cos;
  using std::sin;
  using std::sqrt;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Mat3 = Eigen::Matrix<Scalar, 3, 3>;
  PowerCubeIkAll<Scalar> out;
  if (!arm.valid()) {
    out.status = Status::invalid_input;
    return out;
  }
  if (!detail::all_finite(target.matrix()) || !detail::all_finite(q_reference)) {
    out.status = Status::non_finite_input;
    return out;
  }
  if (!detail::is_rotation(target.linear())) {
    out.status = Status::invalid_input;
    return out;
  }
  for (int i = 0; i < 6; ++i) {
    if (abs(q_reference(i)) > detail_pc::reference_bound<Scalar>()) {  // its 2 pi equivalents are not exact
      out.status = Status::invalid_input;
      return out;
    }
  }
  const Scalar L1 = arm.joint(2).origin_translation().y();
  const Scalar L2 = arm.joint(3).origin_translation().y();
  const Scalar L3 = arm.tool_translation().y();
  const Scalar pi = Scalar(3.14159265358979323846);
  const Scalar sing = Constants<Scalar>::analytic_singular();

  const Mat3 R = target.linear();
  const Vec3 c = target.translation() - L3 * R.col(2);
  const Scalar rho_abs = sqrt(c.x() * c.x() + c.y() * c.y());
  const Scalar h = c.z();
  const Scalar D = (rho_abs * rho_abs + h * h - L1 * L1 - L2 * L2) / (Scalar(2) * L1 * L2);
  bool reachable = D >= Scalar(-1) - Scalar(8) * Constants<Scalar>::epsilon() &&
                   D <= Scalar(1) + Scalar(8) * Constants<Scalar>::epsilon();
  const Scalar Dc = D > Scalar(1) ? Scalar(1) : (D < Scalar(-1) ? Scalar(-1) : D);
  const bool shoulder_singular = rho_abs < sing;
  const Scalar q1_front = shoulder_singular ? q_reference(0) : atan2(-c.x(), c.y());
  const Mat3 Rtool_t = arm.tool_rotation().transpose();

  bool any_wrist_singular = false, elbow_singular = false;
  int n = 0;
  for (int sb = 0; sb < 2; ++sb) {
    const Scalar q1 = sb ? q1_front + pi : q1_front;
    const Scalar rho = sb ? -rho_abs : rho_abs;
    for (int eb = 0; eb < 2; ++eb) {
      const Scalar s3 = (eb ? Scalar(-1) : Scalar(1)) * sqrt(Scalar(1) - Dc * Dc);  // sin q3; cos q3 = Dc
      const Scalar q3 = atan2(s3, Dc);
      const Scalar q2 = atan2(h, rho) - atan2(L2 * s3, L1 + L2 * Dc);
      // R_03 = Rz(q1) Rx(q2 + q3)
      const Mat3 R03 = (Eigen::AngleAxis<Scalar>(q1, Vec3::UnitZ()) * Eigen::AngleAxis<Scalar>(q2 + q3, Vec3::UnitX()))
                           .toRotationMatrix();
      const Mat3 M = R03.transpose() * R * Rtool_t;
      const Scalar cb = M(1, 1) > Scalar(1) ? Scalar(1) : (M(1, 1) < Scalar(-1) ? Scalar(-1) : M(1, 1));
      const Scalar sb_abs = sqrt(M(0, 1) * M(0, 1) + M(2, 1) * M(2, 1));
      const bool wrist_singular = sb_abs < sing;
      any_wrist_singular = any_wrist_singular || wrist_singular;
      for (int wb = 0; wb < 2; ++wb) {
        Scalar q4, q5, q6;
        if (!wrist_singular) {
          // sin q5 = +-sb_abs: only its sign enters q4 and q6.
          const Scalar sg = wb ? Scalar(-1) : Scalar(1);
          q5 = atan2(sg * sb_abs, cb);
          q4 = atan2(sg * M(0, 1), sg * M(2, 1));
          // q6 from what remains, N = (Ry(q4) Rx(q5))^T M = Ry(q6), rather than from M's row 1: near the singularity
          // q4 and q6 are each ill-determined, but so taken their errors cancel in the pose (backward stable).
          // The first column of Ry(q4) Rx(q5) is (c4, 0, -s4): N(0,0) and N(0,2) are it dotted with M's columns.
          const Scalar c4 = cos(q4), s4 = sin(q4);
          q6 = atan2(c4 * M(0, 2) - s4 * M(2, 2), c4 * M(0, 0) - s4 * M(2, 0));
        } else {
          if (wb) continue;  // the flip is the same family at a singularity
          // M = Ry(q4 +- q6) (q5 = 0 or pi): keep q4 from the reference.
          // q5 = 0: M = Ry(q4 + q6). q5 = pi: M = Ry(q4 - q6) Rx(pi), so M Rx(pi)^T = Ry(q4 - q6).
          // Ry(phi) has (0,2) = sin phi and (0,0) = cos phi.
          q4 = q_reference(3);
          if (cb > Scalar(0)) {
            q5 = Scalar(0);
            q6 = atan2(M(0, 2), M(0, 0)) - q4;
          } else {
            q5 = pi;
            q6 = q4 - atan2(-M(0, 2), M(0, 0));
          }
        }
        PowerCubeIkSolution<Scalar> s;
        s.branch = static_cast<std::uint8_t>((sb ? unsigned(shoulder_back) : 0u) | (eb ? unsigned(elbow_down) : 0u) |
                                             (wb ? unsigned(wrist_flip) : 0u));
        const Scalar raw[6] = {q1, q2, q3, q4, q5, q6};
        s.within_limits = true;
        for (int i = 0; i < 6; ++i) {
          const auto& l = arm.joint(i).limits();
          Scalar v;
          if (!detail_pc::nearest_equivalent(raw[i], q_reference(i), l.lower, l.upper, v)) {
            s.within_limits = false;
            s.limit_mask |= (1u << i);
          }
          s.q(i) = v;
        }
        out.solutions[static_cast<std::size_t>(n++)] = s;
      }
      if (D > Scalar(1) - sing || D < Scalar(-1) + sing) {  // q3 = 0 or pi: elbow branches coincide
        elbow_singular = true;
        break;
      }
    }
  }
  out.count = reachable ? n : 0;
  if (!reachable)
    out.status = Status::unreachable;
  else if (any_wrist_singular || shoulder_singular || elbow_singular)
    out.status = Status::singular;
  else
    out.status = Status::ok;
  return out;
}

/// The closed-form solution nearest to q_reference (weighted by nothing: plain joint-space distance) among the
/// branches within limits: what a controller needs for continuity. Returns an IkResult (residual from one FK
/// evaluation, iterations = 0). status: ok; singular (an exact solution at a wrist/shoulder singularity, free joint
/// from q_reference: usable with care, ok() is false); joint_limit (solutions exist, none within limits; q = the
/// nearest anyway, res.limits flags the joints outside); unreachable (q = nearest stretched/folded configuration, finite);
/// non_finite_input / invalid_input (q = q_reference if finite, else 0; invalid_input also for a q_reference
/// beyond the bound of powercube_ik_all). Whenever the status is ok, FK(q) matches the target to rounding.
/// - Frames: as powercube_ik_all.
/// - Units: m, rad.
/// - Sizes: 6 joints.
/// - Pre: as powercube_ik_all.
/// - Status: ok, singular, joint_limit, unreachable, invalid_input, non_finite_input as stated above.
/// - Eq: 5-6 (slave position for the master's pose, branch continuity for the controller).
template <typename Scalar>
IkResult<Scalar, 6> powercube_ik_nearest(const Chain<Scalar, 6>& arm, const Pose<Scalar>& target,
                                         const Eigen::Matrix<Scalar, 6, 1>& q_reference) noexcept {
  IkResult<Scalar, 6> res;
  const PowerCubeIkAll<Scalar> all = powercube_ik_all(arm, target, q_reference);
  res.q = detail::all_finite(q_reference) ? q_reference : Eigen::Matrix<Scalar, 6, 1>::Zero();
  res.status = all.status;
  if (all.status == Status::non_finite_input || all.status == Status::invalid_input) return res;
  int best = -1;
  Scalar best_d = Scalar(0);
  bool best_in = false;
  const int n = all.count > 0 ? all.count : 1;  // unreachable: solutions[0] holds the nearest stretched arm
  for (int i = 0; i < n; ++i) {
    const auto& s = all.solutions[static_cast<std::size_t>(i)];
    const Scalar d = (s.q - q_reference).squaredNorm();
    if (best < 0 || (s.within_limits && !best_in) || (s.within_limits == best_in && d < best_d)) {
      best = i;
      best_d = d;
      best_in = s.within_limits;
    }
  }
  const auto& s = all.solutions[static_cast<std::size_t>(best)];
  res.q = s.q;
  detail::flag_ik_limits(arm, res);
  if (usable(all.status) && !best_in) res.status = Status::joint_limit;
  if (all.status == Status::singular && !best_in) res.status = Status::joint_limit;
  detail::PassOut<Scalar, 6> pass;
  detail::chain_pass<detail::kPose>(arm, res.q, pass);
  res.residual = detail::pose_difference<Scalar>(pass.R, pass.p, target.linear(), target.translation());
  res.diagnostics.residual_norm = detail::safe_norm(res.residual);
  return res;
}

}  // namespace models
}  // namespace coopkin
