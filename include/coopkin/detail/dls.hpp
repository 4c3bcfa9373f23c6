// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file detail/dls.hpp
/// Singularity-robust inverse of a 6xN Jacobian (N >= 6). Internal.
///
/// Fast path (the common, well-conditioned case): N == 6 uses a partial-pivot LU of J and its explicit inverse;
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
    if constexpr (N == 6) {
      Eigen::PartialPivLU<Eigen::Matrix<Scalar, 6, 6>> lu(J);
      inverse_ = lu.inverse();
      const Scalar f = inverse_.norm();
      if (all_finite(inverse_) && f > Scalar(0)) {
        sigma_min_ = Scalar(1) / f;
        fast_ok = sigma_min_ >= opt.damping_threshold;
      }
    } else if constexpr (N != Eigen::Dynamic) {
      const Eigen::Matrix<Scalar, 6, 6> A = J * J.transpose();
      Eigen::PartialPivLU<Eigen::Matrix<Scalar, 6, 6>> lu(A);
      const Eigen::Matrix<Scalar, 6, 6> Ainv = lu.inverse();
      const Scalar f = Ainv.norm();
      if (all_finite(Ainv) && f > Scalar(0)) {
        sigma_min_ = Scalar(1) / sqrt(f);
        fast_ok = sigma_min_ >= opt.damping_threshold;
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
    if (sigma_min_ < opt.singular_threshold) return status_ = Status::singular;
    return status_ = (lambda_ > Scalar(0) ? Status::damped : Status::ok);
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
