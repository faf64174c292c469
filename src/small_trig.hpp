// sin and atan for the small arguments the hot loops of reduction, quantization and measurement
// meet (a key-to-key arc of motion capture is a hundredth of a radian): truncated Taylor series
// whose remainder is below double rounding, and the library call outside their range. The
// result differs from libm by at most a few units in the last place (tests/test_small_trig.cpp).
#pragma once
#include <cmath>

namespace rotclean::reduce_detail {

// |x| <= 0.5: the first omitted term, x^17 / 17!, is below 2e-20 (0.5^17 / 3.6e14), a tenth of
// an ulp of sin(x) >= 0.96 x.
inline double sin_small(double x) {
  if (!(std::fabs(x) <= 0.5)) return std::sin(x);
  const double z = x * x;
  double p = -1.0 / 1307674368000.0;  // -1/15!
  p = p * z + 1.0 / 6227020800.0;     // 1/13!
  p = p * z - 1.0 / 39916800.0;       // -1/11!
  p = p * z + 1.0 / 362880.0;         // 1/9!
  p = p * z - 1.0 / 5040.0;           // -1/7!
  p = p * z + 1.0 / 120.0;            // 1/5!
  p = p * z - 1.0 / 6.0;              // -1/3!
  return x + x * z * p;
}

// atan2(y, x) for y >= 0, x > 0 with y <= x / 10: the alternating series of atan(r), r = y / x,
// cut after r^15; the remainder r^17 / 17 is below 6e-19, under a tenth of an ulp of atan(r).
// atan_series(r) is that series alone (0 <= r <= 0.1), for kernels that test the range apart.
inline double atan_series(double r) {
  const double z = r * r;
  double p = -1.0 / 15.0;
  p = p * z + 1.0 / 13.0;
  p = p * z - 1.0 / 11.0;
  p = p * z + 1.0 / 9.0;
  p = p * z - 1.0 / 7.0;
  p = p * z + 1.0 / 5.0;
  p = p * z - 1.0 / 3.0;
  return r + r * z * p;
}

inline double atan2_small(double y, double x) {
  if (!(x > 0.0 && y >= 0.0 && y <= 0.1 * x)) return std::atan2(y, x);
  return atan_series(y / x);
}

}  // namespace rotclean::reduce_detail
