// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file detail/dls.hpp
/// Singularity-robust inverse of a 6xN Jacobian (N >= 6). Internal.
///
/// Fast path (the common, well-conditioned case): N == 6 inverts J by Gauss-Jordan with partial pivoting;
/// N > 6 the minimum-norm right inverse J^T (J J^T)^-1. The Frobenius norm of that inverse brackets the smallest
/// singular value: 1/||J^-1||_F <= sigma_min <= sqrt(6)/||J^-1||_F. When the certified lower bound clears the
/// damping threshold the exact inverse is kept; otherwise a Jacobi SVD gives the exact sigma_min and the damped
/// pseudo-inverse. Fixed sizes throughout: no allocation for fixed N.

#include <cmath>

#include <Eigen/LU>
#include <Eigen/SVD>

#include "../damping.hpp"
#include "../status.hpp"
#include "so3.hpp"

// GCC 12 reports a false -Wmaybe-uninitialized inside Eigen's JacobiSVD when it is inlined here.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

namespace coopkin {
namespace detail {

/// In-place Gauss-Jordan inverse of a small fixed-size square matrix with partial pivoting (row swaps tracked and
/// undone as column swaps). For 6x6 this is several times fewer instructions than Eigen's generic blocked
/// triangular solves behind PartialPivLU::inverse(). Returns false on a zero or non-finite pivot.
template <typename Scalar, int M>
bool gauss_jordan_inverse(Eigen::Matrix<Scalar, M, M>& A_io) noexcept {
  using std::abs;
  Eigen::Matrix<Scalar, M, M, Eigen::RowMajor> A = A_io;  // row operations on contiguous rows
  int perm[M];
  for (int i = 0; i < M; ++i) perm[i] = i;
  for (int c = 0; c < M; ++c) {
    int p = c;
    Scalar best = abs(A(c, c));
    for (int r = c + 1; r < M; ++r) {
      const Scalar v = abs(A(r, c));
      if (v > best) {
        best = v;
        p = r;
      }
    }
    if (!(best > Scalar(0)) || !(best - best == Scalar(0))) return false;
    if (p != c) {
      A.row(p).swap(A.row(c));
      const int t = perm[p];
      perm[p] = perm[c];
      perm[c] = t;
    }
    const Scalar inv = Scalar(1) / A(c, c);
    A(c, c) = Scalar(1);
    A.row(c) *= inv;
    for (int r = 0; r < M; ++r) {
      if (r == c) continue;
      const Scalar f = A(r, c);
      A(r, c) = Scalar(0);
      A.row(r) -= f * A.row(c);
    }
  }
  // Undo the row permutation of the input as a column permutation of the inverse.
  for (int i = 0; i < M; ++i) A_io.col(perm[i]) = A.col(i);
  return true;
}

template <typename Scalar, int N>
class DampedInverse {
 public:
  using JacobianMatrix = Eigen::Matrix<Scalar, 6, N>;
  using InverseMatrix = Eigen::Matrix<Scalar, N, 6>;

  /// Factorise J (6xN, N >= 6). Returns ok, damped or singular.
  Status compute(const JacobianMatrix& J, const DampingOptions<Scalar>& opt) noexcept {
    using std::sqrt;
    const Eigen::Index n = J.cols();
    COOPKIN_ASSERT(n >= 6);
    lambda_ = Scalar(0);
    bool fast_ok = false;
    // Numerical rank floor: below it sigma_min is rounding noise, singular whatever the thresholds say.
    const Scalar rank_floor = Scalar(8) * Constants<Scalar>::epsilon() * J.norm();
    if constexpr (N == 6) {
      inverse_ = J;
      if (gauss_jordan_inverse(inverse_)) {
        const Scalar f = inverse_.norm();
        if (all_finite(inverse_) && f > Scalar(0)) {
          sigma_min_ = Scalar(1) / f;
          fast_ok = certified(sigma_min_, opt) && sigma_min_ > rank_floor;
        }
      }
    } else if constexpr (N != Eigen::Dynamic) {
      Eigen::Matrix<Scalar, 6, 6> Ainv = J * J.transpose();
      const bool inverted = gauss_jordan_inverse(Ainv);
      const Scalar f = inverted ? Ainv.norm() : Scalar(0);
      if (inverted && all_finite(Ainv) && f > Scalar(0)) {
        sigma_min_ = Scalar(1) / sqrt(f);
        fast_ok = certified(sigma_min_, opt) && sigma_min_ > rank_floor;
        if (fast_ok) inverse_.noalias() = J.transpose() * Ainv;
      }
    }
    if (fast_ok) return status_ = Status::ok;

    // SVD path: exact sigma_min, damped pseudo-inverse.
    if constexpr (N == Eigen::Dynamic) inverse_.resize(n, 6);
    Eigen::JacobiSVD<JacobianMatrix> svd(J, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const auto& sv = svd.singularValues();  // descending, min(6, N) = 6 values
    sigma_min_ = sv(5);
    const Scalar t = opt.damping_threshold;
    if (sigma_min_ < t) {
      const Scalar ratio = sigma_min_ / t;
      lambda_ = sqrt((Scalar(1) - ratio * ratio)) * opt.max_damping;
    }
    const Scalar l2 = lambda_ * lambda_;
    Eigen::Matrix<Scalar, 6, 1> w;
    for (int i = 0; i < 6; ++i) {
      const Scalar s = sv(i);
      const Scalar d = s * s + l2;
      w(i) = d > Scalar(0) ? s / d : Scalar(0);
    }
    inverse_.noalias() = svd.matrixV().template leftCols<6>() * w.asDiagonal() * svd.matrixU().transpose();
    if (sigma_min_ < opt.singular_threshold || !(sigma_min_ > rank_floor)) return status_ = Status::singular;
    // A damping at or above the largest singular value halves (or worse) every direction of the solution: the
    // answer is dominated by damping, not "slightly inexact".
    if (lambda_ > Scalar(0) && !(lambda_ < sv(0))) return status_ = Status::singular;
    return status_ = (lambda_ > Scalar(0) ? Status::damped : Status::ok);
  }

  /// The fast path's lower bound on sigma_min may stand only when it clears both thresholds: below
  /// damping_threshold the solve must be damped, below singular_threshold it must say singular (with
  /// damping_threshold = 0 the second test is the only one, and it must still run).
  static bool certified(Scalar sigma_lower_bound, const DampingOptions<Scalar>& opt) noexcept {
    return sigma_lower_bound >= opt.damping_threshold && sigma_lower_bound >= opt.singular_threshold;
  }

  /// x = J^+ b (damped as computed).
  template <typename Derived>
  Eigen::Matrix<Scalar, N, 1> solve(const Eigen::MatrixBase<Derived>& b) const noexcept {
    return inverse_ * b;
  }

  const InverseMatrix& inverse() const noexcept { return inverse_; }
  Status status() const noexcept { return status_; }
  Scalar min_singular_value() const noexcept { return sigma_min_; }
  Scalar damping() const noexcept { return lambda_; }

 private:
  InverseMatrix inverse_;
  Scalar sigma_min_{0};
  Scalar lambda_{0};
  Status status_{Status::ok};
};

}  // namespace detail
}  // namespace coopkin

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
