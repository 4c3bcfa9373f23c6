// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file detail/dls.hpp
/// Singularity-robust inverse of an MxN Jacobian (N >= M; M = 6 for one chain, 12 for the dual task of
/// dual_task.hpp). Internal.
///
/// Fast path (the common, well-conditioned case): N == M inverts J by Gauss-Jordan with partial pivoting;
/// N > M inverts J J^T (the minimum-norm right inverse J^T (J J^T)^-1, applied without forming it). The Frobenius
/// norm of the inverse brackets the smallest singular value: 1/||J^-1||_F <= sigma_min <= sqrt(M)/||J^-1||_F.
/// When the certified lower bound clears the damping threshold the exact inverse is kept; otherwise a Jacobi SVD
/// gives the exact sigma_min and the damped pseudo-inverse.

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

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

/// Damped (singularity-robust) right inverse J^+ of an MxN Jacobian, N >= M (DampingOptions gives the law and the
/// statuses). Three paths, chosen in compute():
/// - square (N = M, fixed or run-time): the explicit Gauss-Jordan inverse, kept when the certified bound
///   1/||J^-1||_F on sigma_min clears the thresholds;
/// - redundant (N > M): (J J^T)^-1 (MxM) with the same bound on sigma_min(J) = sqrt(sigma_min(J J^T)); the n x M
///   inverse is never formed, J^+ b = J^T ((J J^T)^-1 b); only while kappa(J)^2 eps <= 1e-8 (see certify);
/// - SVD (near singularities, and when a fast path is not certified): the exact sigma_min and the damped
///   pseudo-inverse V diag(sigma / (sigma^2 + lambda^2)) U^T.
/// Holds a pointer to the J given to compute(): J must outlive the solves. Allocation: none for fixed N; for
/// N = Eigen::Dynamic none after reserve(n) (the SVD path's Q and the n x M pseudo-inverse are sized there), else
/// the SVD path sizes them on first use. A J that is not square (N > M, fixed or run-time) takes the SVD path as
/// J = L Q and the SVD of the M x M L.
template <typename Scalar, int N, int M = 6>
class DampedInverse {
 public:
  using Matrix = Eigen::Matrix<Scalar, M, N>;     ///< the Jacobian J (M x N)
  using RowVector = Eigen::Matrix<Scalar, M, 1>;  ///< a right side b (task space)
  using ColVector = Eigen::Matrix<Scalar, N, 1>;  ///< a solution x (joint space)

  /// Size the SVD path's buffers for n columns once (run-time sizes; a no-op for fixed N), so that compute() on an
  /// M x n Jacobian allocates nothing. Allocates.
  void reserve(Eigen::Index n) {
    if constexpr (N == Eigen::Dynamic) {
      q_.resize(M, n);
      pinv_.resize(n, M);
    }
  }

  /// Factorise J (MxN, N >= M). Returns ok, damped or singular. wrist_offset (M = 6 only): for a 6-joint chain
  /// with a spherical wrist (Chain::has_spherical_wrist), the wrist centre minus the tool origin in J's base
  /// coordinates [m]; the square inverse is then formed by blocks (see spherical_wrist_inverse), else by
  /// Gauss-Jordan.
  Status compute(const Matrix& J, const DampingOptions<Scalar>& opt,
                 const Vector3<Scalar>* wrist_offset = nullptr) noexcept {
    const Eigen::Index n = J.cols();
    COOPKIN_ASSERT(n >= M);
    J_ = &J;
    lambda_ = Scalar(0);
    // Numerical rank floor: below it sigma_min is rounding noise, singular whatever the thresholds say.
    const Scalar rank_floor = Scalar(8) * Constants<Scalar>::epsilon() * J.norm();
    if constexpr (N == M || N == Eigen::Dynamic) {
      if (n == M) {
        path_ = Path::square;
        bool inverted = false;
        if constexpr (M == 6) {
          if (wrist_offset) inverted = spherical_wrist_inverse(J, *wrist_offset);
        }
        if (!wrist_offset || M != 6) {
          small_ = J.template leftCols<M>();
          inverted = gauss_jordan_inverse(small_);
        }
        if (inverted && certify(Scalar(1), opt, rank_floor)) return status_ = Status::ok;
      }
    }
    if constexpr (N != M) {
      if (n > M) {
        path_ = Path::redundant;
        small_.noalias() = J.lazyProduct(J.transpose());
        if (gauss_jordan_inverse(small_) && certify(Scalar(0.5), opt, rank_floor, J.norm()))
          return status_ = Status::ok;
      }
    }
    return status_ = compute_svd(J, opt, rank_floor);
  }

  /// The fast path's lower bound on sigma_min may stand only when it clears both thresholds: below
  /// damping_threshold the solve must be damped, below singular_threshold it must say singular (with
  /// damping_threshold = 0 the second test is the only one, and it must still run).
  static bool certified(Scalar sigma_lower_bound, const DampingOptions<Scalar>& opt) noexcept {
    return sigma_lower_bound >= opt.damping_threshold && sigma_lower_bound >= opt.singular_threshold;
  }

 private:
  /// J^-1 of a 6-joint chain with a spherical wrist, by blocks. With r = wrist centre - tool origin, the Jacobian at
  /// the wrist centre is J_c = T J, T = [I, [r]x^T; 0, I] (v_c = v_tool + omega x r), and block lower triangular:
  /// J_c = [A, 0; B, C] (the wrist joints do not move the centre). So J^-1 = J_c^-1 T with
  /// J_c^-1 = [A^-1, 0; -C^-1 B A^-1, C^-1]: two 3x3 inverses and a few 3x3 products. The 0 block is exact up to
  /// rounding (the chain checked its axes meet to analytic_singular); small_ then holds J^-1 as the square path's.
  bool spherical_wrist_inverse(const Matrix& J, const Vector3<Scalar>& r) noexcept {
    Matrix3<Scalar> A, B, C;
    Scalar dropped = Scalar(0);  // the block taken as zero: the wrist joints' velocity of the wrist centre
    for (int i = 0; i < 3; ++i) {
      const Vector3<Scalar> w = J.col(i).template tail<3>();
      A.col(i) = J.col(i).template head<3>() + w.cross(r);
      B.col(i) = w;
      C.col(i) = J.col(3 + i).template tail<3>();
      const Vector3<Scalar> v = J.col(3 + i).template head<3>() + C.col(i).cross(r);
      dropped = std::max(dropped, v.cwiseAbs().maxCoeff());
    }
    // Checked on every call: when it is not zero to the detection tolerance (a chain built with a near-spherical
    // wrist, or a wrong offset) the general inverse runs instead.
    if (!(dropped <= Constants<Scalar>::analytic_singular() * (Scalar(1) + r.norm()))) return false;
    Matrix3<Scalar> Ai, Ci;
    if (!inverse3(A, Ai) || !inverse3(C, Ci)) return false;
    const Matrix3<Scalar> Q = -(Ci * (B * Ai));
    const Matrix3<Scalar> rx = skew<Scalar>(r);
    // J^-1 = J_c^-1 T, T = [I, -[r]x; 0, I]
    small_.template topLeftCorner<3, 3>() = Ai;
    small_.template topRightCorner<3, 3>().noalias() = -Ai * rx;
    small_.template bottomLeftCorner<3, 3>() = Q;
    small_.template bottomRightCorner<3, 3>() = Ci;
    small_.template bottomRightCorner<3, 3>().noalias() -= Q * rx;
    // The answer must be J's inverse to rounding, as `ok` promises. It is not for a wrist that misses its centre by
    // less than the detection tolerance, nor for a far centre (T amplifies rounding by |r|): checked on the
    // product (216 multiply-adds), else the general inverse runs.
    const Eigen::Matrix<Scalar, 6, 6> E = J * small_ - Eigen::Matrix<Scalar, 6, 6>::Identity();
    if (!(E.cwiseAbs().maxCoeff() <= Scalar(1e3) * Constants<Scalar>::epsilon())) return false;
    return true;
  }
  /// 3x3 inverse by cofactors; false on a zero or non-finite determinant.
  static bool inverse3(const Matrix3<Scalar>& A, Matrix3<Scalar>& Mi) noexcept {
    Mi(0, 0) = A(1, 1) * A(2, 2) - A(1, 2) * A(2, 1);
    Mi(0, 1) = A(0, 2) * A(2, 1) - A(0, 1) * A(2, 2);
    Mi(0, 2) = A(0, 1) * A(1, 2) - A(0, 2) * A(1, 1);
    Mi(1, 0) = A(1, 2) * A(2, 0) - A(1, 0) * A(2, 2);
    Mi(1, 1) = A(0, 0) * A(2, 2) - A(0, 2) * A(2, 0);
    Mi(1, 2) = A(0, 2) * A(1, 0) - A(0, 0) * A(1, 2);
    Mi(2, 0) = A(1, 0) * A(2, 1) - A(1, 1) * A(2, 0);
    Mi(2, 1) = A(0, 1) * A(2, 0) - A(0, 0) * A(2, 1);
    Mi(2, 2) = A(0, 0) * A(1, 1) - A(0, 1) * A(1, 0);
    const Scalar det = A(0, 0) * Mi(0, 0) + A(0, 1) * Mi(1, 0) + A(0, 2) * Mi(2, 0);
    if (!(det != Scalar(0)) || !(det - det == Scalar(0))) return false;
    Mi *= Scalar(1) / det;
    return all_finite(Mi);
  }

  /// sigma_min from the fast path's inverse (small_): 1/||inverse||_F raised to `power` (1 for J^-1, 1/2 for
  /// (J J^T)^-1), and whether that bound lets the fast path stand. The redundant path squares the condition number
  /// (J J^T): it stands only while ||J||_F^2 ||(J J^T)^-1||_F eps (>= kappa^2 eps, its relative error) is below
  /// 1e-8, where one refinement step in solve() reaches rounding; else the SVD runs (float redundant slaves
  /// therefore take the SVD).
  bool certify(Scalar power, const DampingOptions<Scalar>& opt, Scalar rank_floor, Scalar j_norm = Scalar(0)) noexcept {
    using std::sqrt;
    const Scalar f = small_.norm();
    if (!all_finite(small_) || !(f > Scalar(0))) return false;
    sigma_min_ = power == Scalar(1) ? Scalar(1) / f : Scalar(1) / sqrt(f);
    if (power != Scalar(1) && !(j_norm * j_norm * f * Constants<Scalar>::epsilon() <= Scalar(1e-8))) return false;
    return certified(sigma_min_, opt) && sigma_min_ > rank_floor;
  }

 public:
  /// x = J^+ b (damped as computed); x has J's column count.
  void solve(const RowVector& b, ColVector& x) const noexcept {
    switch (path_) {
      case Path::square:
        if constexpr (N == M || N == Eigen::Dynamic) {
          x.noalias() = small_.lazyProduct(b);
          // One step of iterative refinement: an explicit inverse solves with a backward error of kappa eps; the
          // correction of the residual takes it to rounding, as `ok` promises.
          const RowVector r = residual(b, x);
          x.noalias() += small_.lazyProduct(r);
        }
        break;
      case Path::redundant:
        if constexpr (N != M) {
          const RowVector y = small_.lazyProduct(b);
          x.noalias() = J_->transpose().lazyProduct(y);
          // One step of iterative refinement: (J J^T)^-1 carries kappa^2 eps, certify() bounds that by 1e-8, and
          // the correction of the residual takes the error to (kappa^2 eps)^2: rounding, as `ok` promises. The
          // solution stays J^T (...), the minimum-norm one.
          const RowVector y2 = small_.lazyProduct(residual(b, x));
          x.noalias() += J_->transpose().lazyProduct(y2);
        }
        break;
      default:
        x.noalias() = pinv_.lazyProduct(b);
        break;
    }
  }
  /// b - J x in plain loops: the same arithmetic for fixed and run-time sizes.
  RowVector residual(const RowVector& b, const ColVector& x) const noexcept {
    RowVector r;
    const Matrix& J = *J_;
    for (int k = 0; k < M; ++k) {
      Scalar s = b(k);
      for (Eigen::Index j = 0; j < J.cols(); ++j) s -= J(k, j) * x(j);
      r(k) = s;
    }
    return r;
  }

  /// y = J^+T x (the transpose of the damped inverse applied to an N-vector).
  RowVector solve_transpose(const ColVector& x) const noexcept {
    switch (path_) {
      case Path::square:
        return small_.transpose().lazyProduct(x.template head<M>());
      case Path::redundant: {
        const RowVector Jx = J_->lazyProduct(x);
        return small_.lazyProduct(Jx);  // (J J^T)^-1 is symmetric
      }
      default:
        return pinv_.transpose().lazyProduct(x);
    }
  }

  Status status() const noexcept { return status_; }
  Scalar min_singular_value() const noexcept { return sigma_min_; }
  Scalar damping() const noexcept { return lambda_; }

 private:
  enum class Path { square, redundant, svd };

  Status compute_svd(const Matrix& J, const DampingOptions<Scalar>& opt, Scalar rank_floor) noexcept {
    path_ = Path::svd;
    // A J with more columns than rows, of fixed or run-time size, is factored J = L Q into q_ (sized by reserve() at
    // run-time sizes) and the SVD taken of the fixed-size M x M L; a square fixed-size J is decomposed as it is.
    if constexpr (N != M) {
      // J = L Q (Gram-Schmidt on J's rows, twice: Q's rows orthonormal to rounding), then the SVD of the M x M L:
      // J = U S (W^T Q), so J's singular values and U are L's and V = Q^T W. This is the preconditioning JacobiSVD
      // does with Householder QR, in buffers sized once (no allocation for any n) and with a square SVD, which
      // compiles without Eigen's QR preconditioner (under half the compile time of a redundant pair's solves).
      const Eigen::Index n = J.cols();
      if constexpr (N == Eigen::Dynamic) q_.resize(M, n);
      Eigen::Matrix<Scalar, M, M> L = Eigen::Matrix<Scalar, M, M>::Zero();
      const Scalar tiny = std::numeric_limits<Scalar>::min() / Constants<Scalar>::epsilon();
      for (int i = 0; i < M; ++i) {
        q_.row(i) = J.row(i);
        for (int pass = 0; pass < 2; ++pass) {
          for (int k = 0; k < i; ++k) {
            const Scalar c = q_.row(k).dot(q_.row(i));
            L(i, k) += c;
            q_.row(i) -= c * q_.row(k);
          }
        }
        const Scalar norm = q_.row(i).norm();
        L(i, i) = norm;
        if (norm > tiny) {
          q_.row(i) /= norm;
        } else {  // a row dependent on the ones before: no direction of its own (a zero singular value)
          q_.row(i).setZero();
          L(i, i) = Scalar(0);
        }
      }
      // Square: Eigen's QR preconditioner would do nothing, NoQRPreconditioner does not compile it (the same answer).
      const Eigen::JacobiSVD<Eigen::Matrix<Scalar, M, M>, Eigen::NoQRPreconditioner> svd(
          L, Eigen::ComputeFullU | Eigen::ComputeFullV);
      return damped_pseudo_inverse(svd, opt, rank_floor);
    } else {  // square (N = M): no QR preconditioner is needed
      const Eigen::JacobiSVD<Matrix, Eigen::NoQRPreconditioner> svd(J, Eigen::ComputeFullU | Eigen::ComputeFullV);
      return damped_pseudo_inverse(svd, opt, rank_floor);
    }
  }

  template <typename Svd>
  Status damped_pseudo_inverse(const Svd& svd, const DampingOptions<Scalar>& opt, Scalar rank_floor) noexcept {
    using std::sqrt;
    const auto& sv = svd.singularValues();  // descending, min(M, N) = M values
    sigma_min_ = sv(M - 1);
    const Scalar t = opt.damping_threshold;
    if (sigma_min_ < t) {
      const Scalar ratio = sigma_min_ / t;
      lambda_ = sqrt((Scalar(1) - ratio * ratio)) * opt.max_damping;
    }
    const Scalar l2 = lambda_ * lambda_;
    RowVector w;
    for (int i = 0; i < M; ++i) {
      const Scalar s = sv(i);
      const Scalar d = s * s + l2;
      w(i) = d > Scalar(0) ? s / d : Scalar(0);
    }
    if constexpr (N != M) {  // V = Q^T W: pinv = Q^T (W diag(w) U^T), into the sized buffer
      const Eigen::Matrix<Scalar, M, M> B = (svd.matrixV() * w.asDiagonal()).lazyProduct(svd.matrixU().transpose());
      pinv_.noalias() = q_.transpose().lazyProduct(B);
    } else {
      pinv_.noalias() = (svd.matrixV().template leftCols<M>() * w.asDiagonal()).lazyProduct(svd.matrixU().transpose());
    }
    if (sigma_min_ < opt.singular_threshold || !(sigma_min_ > rank_floor)) return Status::singular;
    // A damping at or above the largest singular value halves (or worse) every direction of the solution: the
    // answer is dominated by damping, not "slightly inexact".
    if (lambda_ > Scalar(0) && !(lambda_ < sv(0))) return Status::singular;
    return lambda_ > Scalar(0) ? Status::damped : Status::ok;
  }

  const Matrix* J_{nullptr};
  Eigen::Matrix<Scalar, M, M> small_;  ///< J^-1 (square) or (J J^T)^-1 (redundant)
  Eigen::Matrix<Scalar, N, M> pinv_;   ///< damped pseudo-inverse (SVD path)
  /// Q of J = L Q (the SVD path of a J that is not square), kept between calls (reserve()); nothing when square.
  struct NoBuffer {};
  std::conditional_t<N != M, Eigen::Matrix<Scalar, M, N>, NoBuffer> q_{};
  Path path_{Path::svd};
  Scalar sigma_min_{0};
  Scalar lambda_{0};
  Status status_{Status::ok};
};

/// x = J^+ b with the factorisation inv, and ||J x - b||; x = 0 and false when x is not finite.
template <typename Scalar, int N, int M>
bool solve_checked(const DampedInverse<Scalar, N, M>& inv, const Eigen::Matrix<Scalar, M, N>& J,
                   const Eigen::Matrix<Scalar, M, 1>& b, JointVector<Scalar, N>& x, Scalar& residual_norm) noexcept {
  inv.solve(b, x);
  residual_norm = safe_norm(J.lazyProduct(x) - b);
  if (all_finite(x)) return true;
  x.setZero();
  return false;
}

/// u -= J^+ (J u), twice: u's component in the row space of J removed, leaving its null-space part. J^+ goes through
/// (J J^T)^-1, whose rounding (the condition number squared) would otherwise leak a task-space component into a
/// null-space term (float, corpus pairs against KDL: task-part error 8.1e-3 relative after one pass, 2.6e-4 after
/// two, as without the term). work: a buffer of u's size (not allocated when it has it). Inverse: DampedInverse<S, N,
/// M> or another right inverse of J with its solve (PriorityInverse).
template <typename Scalar, int N, int M, typename Inverse>
void project_out_twice(const Eigen::Matrix<Scalar, M, N>& J, const Inverse& inv, JointVector<Scalar, N>& u,
                       JointVector<Scalar, N>& work) noexcept {
  work.resize(u.size());
  for (int pass = 0; pass < 2; ++pass) {
    const Eigen::Matrix<Scalar, M, 1> Ju = J.lazyProduct(u);
    inv.solve(Ju, work);
    u -= work;
  }
}

}  // namespace detail
}  // namespace coopkin

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
