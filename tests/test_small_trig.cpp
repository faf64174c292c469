// The small-argument series of small_trig.hpp against long double libm (an independent, more
// precise reference): within 2 ulp over their whole range, and exactly the library call outside.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "../src/small_trig.hpp"

namespace rotclean::reduce_detail {
namespace {

double ulps(double got, long double want) {
  const double w = static_cast<double>(want);
  const double ulp = std::nextafter(std::fabs(w), INFINITY) - std::fabs(w);
  return w == 0.0 ? std::fabs(got) : static_cast<double>(std::fabs(got - want) / ulp);
}

TEST(SmallTrig, SinWithinTwoUlpOfLongDoubleOverItsRange) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> lin(-0.5, 0.5), expo(-40.0, std::log(0.5));
  double worst = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const double x = i % 2 ? lin(rng) : std::exp(expo(rng)) * (i % 4 == 0 ? -1 : 1);
    worst = std::max(worst, ulps(sin_small(x), sinl(static_cast<long double>(x))));
  }
  EXPECT_LE(worst, 2.0);
  EXPECT_EQ(sin_small(0.0), 0.0);
  EXPECT_EQ(sin_small(0.75), std::sin(0.75));  // outside: the library's own value
  EXPECT_EQ(sin_small(-3.0), std::sin(-3.0));
  EXPECT_TRUE(std::isnan(sin_small(NAN)));
}

TEST(SmallTrig, Atan2WithinTwoUlpOfLongDoubleOverItsRange) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ratio(0.0, 0.1), scale(-30.0, 30.0);
  double worst = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const double x = std::exp(scale(rng));
    const double r = i % 3 ? ratio(rng) : 0.1 * std::exp(scale(rng) - 30.0);
    const double y = r * x;
    worst = std::max(worst, ulps(atan2_small(y, x), atan2l(static_cast<long double>(y), x)));
  }
  EXPECT_LE(worst, 2.0);
  EXPECT_EQ(atan2_small(0.0, 1.0), 0.0);
  // Outside the range (large ratio, negative x or y): exactly the library call.
  EXPECT_EQ(atan2_small(0.5, 1.0), std::atan2(0.5, 1.0));
  EXPECT_EQ(atan2_small(0.01, -1.0), std::atan2(0.01, -1.0));
  EXPECT_EQ(atan2_small(-0.01, 1.0), std::atan2(-0.01, 1.0));
  EXPECT_EQ(atan2_small(1.0, 0.0), std::atan2(1.0, 0.0));
}

}  // namespace
}  // namespace rotclean::reduce_detail
