// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file detail/sincos.hpp
/// sin and cos of one angle together, for the kinematic passes. Internal.
///
/// float and double: the angle is reduced by pi/2 (Cody-Waite, pi/2 split in three parts so that k * part is exact
/// for the quadrant counts allowed), then the fdlibm (double) and Cephes (float) minimax polynomials on
/// [-pi/4, pi/4]; the quadrant picks signs and swaps. Needs IEEE round-to-nearest arithmetic (no -ffast-math, which
/// coopkin's finiteness checks rule out anyway). About a third of glibc's sincos instructions; within 2.5 ulp of
/// std::sin/std::cos on the fast range |x| <= 1e5 rad (double) and |x| <= 1e3 rad (float), ulps of
/// max(|value|, 2^-10) (near a zero of sin or cos the error is absolute, about 2.5 eps / 1024), with or without FMA
/// contraction (worst measured: 2.43 ulp in double, 1.0 ulp for |x| <= 10, 1.56 ulp in float; tests/test_rates.cpp);
/// sin(-0) is +0. Larger
/// angles, NaN and Inf go to std::sin/std::cos. Other scalar types (autodiff) always use std::sin/std::cos.

#include <cmath>
#include <type_traits>

namespace coopkin {
namespace detail {

/// Polynomial kernels on [-pi/4, pi/4] and the reduction constants, per scalar.
template <typename Scalar>
struct SinCosKernel;

template <>
struct SinCosKernel<double> {
  static constexpr double fast_range = 1e5;
  // pi/2 = p1 + p2 + p3: p1, p2 have 33 significant bits (fdlibm's pio2_1, pio2_2), so k * p1 and k * p2 are exact
  // for |k| < 2^20.
  static constexpr double p1 = 1.57079632673412561417e+00, p2 = 6.07710050630396597660e-11,
                          p3 = 2.02226624879595063154e-21;
  static constexpr double two_over_pi = 6.36619772367581382433e-01;
  static double sin_poly(double r, double z) noexcept {
    return r + r * z *
                   (-1.66666666666666324348e-01 +
                    z * (8.33333333332248946124e-03 +
                         z * (-1.98412698298579493134e-04 +
                              z * (2.75573137070700676789e-06 +
                                   z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)))));
  }
  static double cos_poly(double z) noexcept {
    // 1 - z/2 + z^2 C(z), the subtraction kept exact as in fdlibm's __kernel_cos: w = 1 - z/2, then the error of w.
    const double c = z * z *
                     (4.16666666666666019037e-02 +
                      z * (-1.38888888888741095749e-03 +
                           z * (2.48015872894767294178e-05 +
                                z * (-2.75573143513906633035e-07 +
                                     z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11)))));
    const double hz = 0.5 * z, w = 1.0 - hz;
    return w + (((1.0 - w) - hz) + c);
  }
};

template <>
struct SinCosKernel<float> {
  static constexpr float fast_range = 1e3f;
  // pi/2 = p1 + p2 + p3 (Cephes' DP1..DP3 for pi/4, doubled): p1, p2 short enough that k * p1, k * p2 are exact for
  // the |k| <= 637 of the fast range.
  static constexpr float p1 = 1.5703125f, p2 = 4.837512969970703125e-4f, p3 = 7.54978995489188216e-8f;
  static constexpr float two_over_pi = 0.636619772367581343f;
  static float sin_poly(float r, float z) noexcept {
    return r + r * z * (-1.6666654611e-1f + z * (8.3321608736e-3f + z * -1.9515295891e-4f));
  }
  static float cos_poly(float z) noexcept {
    return 1.0f - 0.5f * z + z * z * (4.166664568298827e-2f + z * (-1.388731625493765e-3f + z * 2.443315711809948e-5f));
  }
};

/// s = sin(x), c = cos(x).
template <typename Scalar>
inline void sincos(Scalar x, Scalar& s, Scalar& c) noexcept {
  if constexpr (std::is_same<Scalar, double>::value || std::is_same<Scalar, float>::value) {
    using K = SinCosKernel<Scalar>;
    if (std::fabs(x) <= K::fast_range) {  // false for NaN
      // Nearest integer by the round-to-nearest of adding 1.5 * 2^(mantissa bits): no libm call, no branch.
      const Scalar magic = std::is_same<Scalar, double>::value ? Scalar(6755399441055744.0) : Scalar(12582912.0f);
      const Scalar kf = (x * K::two_over_pi + magic) - magic;
      const Scalar r = ((x - kf * K::p1) - kf * K::p2) - kf * K::p3;  // in [-pi/4, pi/4] (to rounding)
      const Scalar z = r * r;
      const Scalar sr = K::sin_poly(r, z), cr = K::cos_poly(z);
      switch (static_cast<long>(kf) & 3) {
        case 0:
          s = sr;
          c = cr;
          break;
        case 1:
          s = cr;
          c = -sr;
          break;
        case 2:
          s = -sr;
          c = -cr;
          break;
        default:
          s = -cr;
          c = sr;
          break;
      }
      return;
    }
    s = std::sin(x);
    c = std::cos(x);
  } else {
    using std::cos;
    using std::sin;
    s = sin(x);
    c = cos(x);
  }
}

}  // namespace detail
}  // namespace coopkin
