// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file detail/chain_pass.hpp
/// The one forward pass every kinematic quantity comes from. Internal.
///
/// Walking from the base, for joint i it forms the joint frame in base coordinates (position p_i, axis z_i), then
/// applies the joint motion. sin/cos once per joint; axes along +-x/y/z and pure-translation origins take a
/// column-rotation fast path instead of 3x3 products. Velocity-level quantities are accumulated without forming J:
///   omega = sum_rev qd_i z_i,  v(x) = omega x x - sum_rev qd_i (z_i x p_i) + sum_pri qd_i z_i   (any point x)
/// and the time derivative of the geometric Jacobian times qdot (tool reference point, base axes) is
///   d/dt J qd = [ sum_rev qd_i (zd_i x (p_e - p_i) + z_i x (v_e - pd_i)) + sum_pri qd_i zd_i ;  sum_rev qd_i zd_i ]
/// with zd_i = omega_(i-1) x z_i and pd_i = v(p_i) from the joints before i, so it too is a sum of cross products.

#include <cmath>

#include "../chain.hpp"
#include "sincos.hpp"
#include "so3.hpp"

namespace coopkin {
namespace detail {

/// kJdot: the full time derivative of the Jacobian (6xN, same convention as J; implies kJacobian and kBias).
enum PassFlags : unsigned { kPose = 0u, kJacobian = 1u, kTwist = 2u, kBias = 4u, kAccel = 8u, kJdot = 16u };

template <typename Scalar, int N>
struct PassOut {
  Matrix3<Scalar> R;             ///< tool rotation in the base frame
  Vector3<Scalar> p;             ///< tool origin in the base frame
  JacobianMatrix<Scalar, N> J;   ///< geometric Jacobian (kJacobian)
  Vector6<Scalar> twist;         ///< J qdot (kTwist or kBias)
  Vector6<Scalar> bias;          ///< Jdot qdot (kBias)
  Vector6<Scalar> accel;         ///< J qddot (kAccel); the caller adds bias
  JacobianMatrix<Scalar, N> Jd;  ///< dJ/dt (kJdot): column i is d/dt of J's column i
};

/// R <- R * Rot_k(angle) for the coordinate axis k whose other two columns are A, B (x: 1,2; y: 2,0; z: 0,1).
template <int A, int B, typename Scalar>
inline void rotate_columns_ab(Matrix3<Scalar>& R, Scalar c, Scalar s) noexcept {
  for (int r = 0; r < 3; ++r) {
    const Scalar a = R(r, A), b = R(r, B);
    R(r, A) = c * a + s * b;
    R(r, B) = c * b - s * a;
  }
}

/// Rotate the columns of R in place by a joint rotation of angle (c, s) about coordinate axis k: R <- R * Rot_k.
template <typename Scalar>
inline void rotate_columns(Matrix3<Scalar>& R, int k, Scalar c, Scalar s) noexcept {
  switch (k) {
    case 0:
      rotate_columns_ab<1, 2>(R, c, s);
      break;
    case 1:
      rotate_columns_ab<2, 0>(R, c, s);
      break;
    default:
      rotate_columns_ab<0, 1>(R, c, s);
      break;
  }
}

template <unsigned Flags, typename Scalar, int N, typename DQ, typename DQd, typename DQdd>
inline void chain_pass_impl(const Chain<Scalar, N>& chain, const Eigen::MatrixBase<DQ>& q,
                            const Eigen::MatrixBase<DQd>& qd, const Eigen::MatrixBase<DQdd>& qdd,
                            PassOut<Scalar, N>& out) noexcept {
  constexpr bool want_jd = (Flags & kJdot) != 0u;
  constexpr bool want_jac = (Flags & kJacobian) != 0u || want_jd;
  constexpr bool want_bias = (Flags & kBias) != 0u || want_jd;
  constexpr bool want_twist = (Flags & kTwist) != 0u || want_bias;
  constexpr bool want_acc = (Flags & kAccel) != 0u;
  const int n = chain.size();
  COOPKIN_ASSERT(q.size() == n);

  Matrix3<Scalar> R = Matrix3<Scalar>::Identity();
  Vector3<Scalar> p = Vector3<Scalar>::Zero();
  // Velocity accumulators (see the file comment).
  Vector3<Scalar> Sw = Vector3<Scalar>::Zero(), Sv = Vector3<Scalar>::Zero(), Pv = Vector3<Scalar>::Zero();
  Vector3<Scalar> Aw = Vector3<Scalar>::Zero(), C1 = Vector3<Scalar>::Zero(), C2 = Vector3<Scalar>::Zero(),
                  Pb = Vector3<Scalar>::Zero();
  Vector3<Scalar> Tw = Vector3<Scalar>::Zero(), Tv = Vector3<Scalar>::Zero(), Tp = Vector3<Scalar>::Zero();
  if constexpr (want_jac) {
    if constexpr (N == Eigen::Dynamic) out.J.resize(6, n);
  }
  if constexpr (want_jd) {
    if constexpr (N == Eigen::Dynamic) out.Jd.resize(6, n);
  }

  for (int i = 0; i < n; ++i) {
    const Joint<Scalar>& jt = chain.joint(i);
    p.noalias() += R * jt.origin_translation();
    if (!jt.origin_is_pure_translation()) R = R * jt.origin_rotation();
    const int k = jt.axis_index();
    Vector3<Scalar> z;
    if (k >= 0) {
      z = R.col(k);
      if (jt.axis_sign() < 0) z = -z;
    } else {
      z.noalias() = R * jt.axis();
    }
    const Scalar qi = q(i);
    if (jt.type() == JointType::revolute) {
      if constexpr (want_jac) {
        out.J.col(i).template head<3>() = p.cross(z);  // z x (p_e - p_i) = z x p_e + p_i x z; z x p_e added below
        out.J.col(i).template tail<3>() = z;
      }
      if constexpr (want_twist) {
        const Scalar qdi = qd(i);
        const Vector3<Scalar> zxp = z.cross(p);
        if constexpr (want_bias) {
          const Vector3<Scalar> pd = Sw.cross(p) - Sv + Pv;  // velocity of p_i from the joints before i
          const Vector3<Scalar> zd = Sw.cross(z);
          if constexpr (want_jd) {
            // d/dt [z x (p_e - p_i); z] = [zd x (p_e - p_i) + z x (v_e - pd); zd]; the p_e, v_e terms added below
            out.Jd.col(i).template head<3>() = p.cross(zd) + pd.cross(z);
            out.Jd.col(i).template tail<3>() = zd;
          }
          Aw += qdi * zd;
          C1 += qdi * zd.cross(p);
          C2 += qdi * z.cross(pd);
        }
        Sw += qdi * z;
        Sv += qdi * zxp;
        if constexpr (want_acc) {
          Tw += qdd(i) * z;
          Tv += qdd(i) * zxp;
        }
      } else if constexpr (want_acc) {
        Tw += qdd(i) * z;
        Tv += qdd(i) * z.cross(p);
      }
      Scalar c, s;
      detail::sincos(qi, s, c);
      if (k >= 0) {
        rotate_columns(R, k, c, jt.axis_sign() < 0 ? Scalar(-s) : s);
      } else {
        // Rodrigues: R <- R (c I + s [u]x + (1 - c) u u^T), u the joint-frame axis.
        const Vector3<Scalar>& u = jt.axis();
        const Matrix3<Scalar> K = skew<Scalar>(u);
        const Matrix3<Scalar> Rot = c * Matrix3<Scalar>::Identity() + s * K + (Scalar(1) - c) * (u * u.transpose());
        R = R * Rot;
      }
    } else {  // prismatic
      if constexpr (want_jac) {
        out.J.col(i).template head<3>() = z;
        out.J.col(i).template tail<3>().setZero();
      }
      if constexpr (want_twist) {
        if constexpr (want_bias) Pb += qd(i) * Sw.cross(z);
        if constexpr (want_jd) {
          out.Jd.col(i).template head<3>() = Sw.cross(z);
          out.Jd.col(i).template tail<3>().setZero();
        }
        Pv += qd(i) * z;
      }
      if constexpr (want_acc) Tp += qdd(i) * z;
      p += qi * z;
    }
  }
  p.noalias() += R * chain.tool_translation();
  out.R.noalias() = R * chain.tool_rotation();
  out.p = p;
  if constexpr (want_jac) {
    for (int i = 0; i < n; ++i) {
      if (chain.joint(i).type() == JointType::revolute) {
        const Vector3<Scalar> z = out.J.col(i).template tail<3>();
        out.J.col(i).template head<3>() += z.cross(p);
      }
    }
  }
  if constexpr (want_twist) {
    const Vector3<Scalar> v = Sw.cross(p) - Sv + Pv;
    out.twist.template head<3>() = v;
    out.twist.template tail<3>() = Sw;
    if constexpr (want_bias) {
      out.bias.template head<3>() = Aw.cross(p) - C1 + Sw.cross(v) - C2 + Pb;
      out.bias.template tail<3>() = Aw;
    }
    if constexpr (want_jd) {
      for (int i = 0; i < n; ++i) {
        if (chain.joint(i).type() == JointType::revolute) {
          const Vector3<Scalar> zd = out.Jd.col(i).template tail<3>();
          const Vector3<Scalar> z = out.J.col(i).template tail<3>();
          out.Jd.col(i).template head<3>() += zd.cross(p) + z.cross(v);
        }
      }
    }
  }
  if constexpr (want_acc) {
    out.accel.template head<3>() = Tw.cross(p) - Tv + Tp;
    out.accel.template tail<3>() = Tw;
  }
}

/// Direct-access vectors with unit stride (a Matrix, a Ref, a contiguous segment): viewed as an Eigen::Ref without
/// a copy. An expression would be evaluated into a heap temporary there, so it is refused at compile time.
template <typename D>
constexpr bool is_contiguous_vector = (int(D::Flags) & Eigen::DirectAccessBit) != 0 &&
                                      int(D::InnerStrideAtCompileTime) == 1;

/// One pass along the chain (the flags select what it computes into out). Run-time sizes go through one instantiation
/// per Flags whatever the argument types (each vector viewed as an Eigen::Ref): the solves pass Refs and Matrices, and
/// each type would otherwise compile the whole pass again in a consumer's file.
template <unsigned Flags, typename Scalar, int N, typename DQ, typename DQd, typename DQdd>
inline void chain_pass(const Chain<Scalar, N>& chain, const Eigen::MatrixBase<DQ>& q, const Eigen::MatrixBase<DQd>& qd,
                       const Eigen::MatrixBase<DQdd>& qdd, PassOut<Scalar, N>& out) noexcept {
  if constexpr (N == Eigen::Dynamic) {
    static_assert(is_contiguous_vector<DQ> && is_contiguous_vector<DQd> && is_contiguous_vector<DQdd>,
                  "chain_pass on run-time sizes takes stored vectors, not expressions");
    using Ref = Eigen::Ref<const JointVector<Scalar, Eigen::Dynamic>>;
    chain_pass_impl<Flags, Scalar, N, Ref, Ref, Ref>(chain, Ref(q.derived()), Ref(qd.derived()), Ref(qdd.derived()),
                                                     out);
  } else {
    chain_pass_impl<Flags>(chain, q, qd, qdd, out);
  }
}

template <unsigned Flags, typename Scalar, int N, typename DQ>
inline void chain_pass(const Chain<Scalar, N>& chain, const Eigen::MatrixBase<DQ>& q,
                       PassOut<Scalar, N>& out) noexcept {
  chain_pass<Flags>(chain, q, q, q, out);
}

}  // namespace detail
}  // namespace coopkin
