// Compiled with -ffast-math: the generated sin and cos hand over to libm, whose reduction the
// compiler may not reassociate (elgen's own would lose up to 4e4 ulp at |x| ~ 1e4).
#include <gtest/gtest.h>

#include <cmath>

#include "orthogonal_pendulum.hpp"

#ifndef __FAST_MATH__
#error "this test is to be compiled with -ffast-math"
#endif

TEST(trig, under_fast_math_sine_and_cosine_are_libms) {
  for (double x : {0.3, -2.5, 16588.119167082594, -1e5, 1e7}) {
    EXPECT_EQ(elgen::generated::sin(x), std::sin(x)) << x;
    EXPECT_EQ(elgen::generated::cos(x), std::cos(x)) << x;
  }
}
