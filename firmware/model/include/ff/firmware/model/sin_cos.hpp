#pragma once
// sin and cos of one angle together, for the joint rotations (the model's cost was a
// quarter sin/cos). Plain double arithmetic, inline, no table, no branch on the data within the
// range below, the same instructions on every target (with -ffp-contract=off, bit-identical results
// on x86-64, aarch64, s390x and the Cortex-M7, whose C libraries' sin and cos differ).
//
// The method is fdlibm's (Sun Microsystems 1993, freely distributable): x = n·π/2 + y with
// |y| <= π/4, π/2 in three parts whose first two have 33 significant bits so that n times them is
// exact for |n| < 2^20 (Cody-Waite), then the minimax polynomials of fdlibm's __kernel_sin and
// __kernel_cos on [−π/4, π/4], and the quadrant n mod 4. The reduction carries no tail of y, so the
// error is within about 1 ulp of the correctly rounded value of sin and cos of y (checked against
// the C library in tests/unit/firmware/model_test.cpp). Beyond |x| = kSinCosReducedLimit (and for
// NaN and infinities) it calls std::sin and std::cos.
#include <cmath>

namespace ff::model {

inline constexpr double kSinCosReducedLimit = 1.0e5;  // rad; n < 2^17, well inside |n| < 2^20

inline void sin_cos(double x, double& sin_x, double& cos_x) {
  if (!(std::fabs(x) <= kSinCosReducedLimit)) {
    sin_x = std::sin(x);
    cos_x = std::cos(x);
    return;
  }
  constexpr double kTwoOverPi = 6.36619772367581382433e-01;
  constexpr double kPio2Part1 = 1.57079632673412561417e+00;  // first 33 bits of π/2
  constexpr double kPio2Part2 = 6.07710050630396597660e-11;  // next 33 bits
  constexpr double kPio2Part3 = 2.02226624879595063154e-21;  // π/2 − part1 − part2
  // Round x·2/π to the nearest integer: adding and subtracting 1.5·2^52 leaves the integer part.
  constexpr double kRound = 6755399441055744.0;
  const double fn = (x * kTwoOverPi + kRound) - kRound;
  const int n = static_cast<int>(fn);
  const double y = ((x - fn * kPio2Part1) - fn * kPio2Part2) - fn * kPio2Part3;

  const double z = y * y;
  // sin y = y + y³ (S1 + z S2 + ... + z⁵ S6)
  constexpr double S1 = -1.66666666666666324348e-01, S2 = 8.33333333332248946124e-03,
                   S3 = -1.98412698298579493134e-04, S4 = 2.75573137070700676789e-06,
                   S5 = -2.50507602534068634195e-08, S6 = 1.58969099521155010221e-10;
  const double sin_y = y + (z * y) * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
  // cos y = 1 − z/2 + z² (C1 + z C2 + ... + z⁵ C6), with 1 − z/2 summed so that its rounding error is kept.
  constexpr double C1 = 4.16666666666666019037e-02, C2 = -1.38888888888741095749e-03,
                   C3 = 2.48015872894767294178e-05, C4 = -2.75573143513906633035e-07,
                   C5 = 2.08757232129817482790e-09, C6 = -1.13596475577881948265e-11;
  const double r = z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
  const double half_z = 0.5 * z;
  const double w = 1.0 - half_z;
  const double cos_y = w + (((1.0 - w) - half_z) + r);

  // Quadrant n mod 4 (two's complement: −1 & 3 = 3): 0 (s, c), 1 (c, −s), 2 (−s, −c), 3 (−c, s).
  const double pair[2] = {sin_y, cos_y};
  const int odd = n & 1;
  sin_x = pair[odd] * static_cast<double>(1 - 2 * ((n >> 1) & 1));
  cos_x = pair[odd ^ 1] * static_cast<double>(1 - 2 * (((n + 1) >> 1) & 1));
}

}  // namespace ff::model
