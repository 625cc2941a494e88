// The sine and cosine the generated code calls (elgen::generated::sin/cos, emitted into every
// header that uses them) against long double sinl/cosl: within 1 ulp everywhere, exactly odd and
// even, libm's value where they hand over to it.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "orthogonal_pendulum.hpp"  // carries elgen::generated::sin and cos

namespace {

// |got − ref| in units of the last place of ref rounded to double.
double ulps(double got, long double ref) {
  if (ref == 0) return got == 0 ? 0 : std::numeric_limits<double>::infinity();
  int e = 0;
  std::frexp(static_cast<double>(ref), &e);
  return static_cast<double>(std::fabs(static_cast<long double>(got) - ref) / std::ldexp(1.0L, e - 53));
}

struct worst {
  double sin = 0, cos = 0;
  void check(double x) {
    sin = std::max(sin, ulps(elgen::generated::sin(x), sinl(x)));
    cos = std::max(cos, ulps(elgen::generated::cos(x), cosl(x)));
  }
};

}  // namespace

TEST(trig, sine_and_cosine_are_within_one_ulp_of_long_double_references) {
  std::mt19937_64 rng(20261213);
  const double ranges[][2] = {{-0.8, 0.8}, {-4, 4}, {-40, 40}, {-1e3, 1e3}, {-8e5, 8e5}, {-1e-6, 1e-6}};
  for (const auto& r : ranges) {
    std::uniform_real_distribution<double> u(r[0], r[1]);
    worst w;
    for (int i = 0; i < 200000; ++i) w.check(u(rng));
    EXPECT_LE(w.sin, 1.0) << "sin on [" << r[0] << ", " << r[1] << "]";
    EXPECT_LE(w.cos, 1.0) << "cos on [" << r[0] << ", " << r[1] << "]";
  }
  // Around multiples of pi/2 (the reduction's hard cases) and the pi/4 switch to reduction.
  worst w;
  for (int k = -3000; k <= 3000; ++k) {
    const double x = k * 1.5707963267948966;
    for (double d : {0.0, 1e-12, -1e-12, 1e-7, -1e-7, 1e-3, -1e-3}) {
      double y = x + d;
      for (int step = 0; step < 3; ++step) w.check(y = std::nextafter(y, 1e9));
    }
  }
  for (double x = 0.78539816339744; x < 0.7853981633975; x = std::nextafter(x, 1.0) + 1e-17) w.check(x), w.check(-x);
  EXPECT_LE(w.sin, 1.0);
  EXPECT_LE(w.cos, 1.0);
}

TEST(trig, sine_is_odd_and_cosine_even_exactly) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 2e3);
  for (int i = 0; i < 100000; ++i) {
    const double x = u(rng);
    ASSERT_EQ(elgen::generated::sin(-x), -elgen::generated::sin(x)) << x;
    ASSERT_EQ(elgen::generated::cos(-x), elgen::generated::cos(x)) << x;
  }
}

TEST(trig, special_and_far_arguments_are_libms) {
  EXPECT_EQ(elgen::generated::sin(0.0), 0.0);
  EXPECT_TRUE(std::signbit(elgen::generated::sin(-0.0)));
  EXPECT_EQ(elgen::generated::cos(0.0), 1.0);
  EXPECT_EQ(elgen::generated::sin(1e-300), 1e-300);
  EXPECT_EQ(elgen::generated::cos(1e-300), 1.0);
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(std::isnan(elgen::generated::sin(inf)));
  EXPECT_TRUE(std::isnan(elgen::generated::cos(-inf)));
  EXPECT_TRUE(std::isnan(elgen::generated::sin(std::nan(""))));
  for (double x : {1e6, -3.5e7, 1e22, 1.5707963267948966, 3.141592653589793, 1e5 * 3.141592653589793}) {
    EXPECT_LE(ulps(elgen::generated::sin(x), sinl(x)), 1.0) << x;
    EXPECT_LE(ulps(elgen::generated::cos(x), cosl(x)), 1.0) << x;
  }
  EXPECT_EQ(elgen::generated::sin(1e22), std::sin(1e22));  // beyond the reduction: libm
  EXPECT_EQ(elgen::generated::cos(1e6), std::cos(1e6));
}
