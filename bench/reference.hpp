#pragma once
// The references of benchmarks 2 and 3: the orthogonal double pendulum's equations (5.3)/(5.4)
// solved by Cramer's rule in long double, written by hand (independent of the generator).
#include <array>
#include <cmath>

namespace bench {

using lstate = std::array<long double, 4>;  // theta1, theta2, theta1_dot, theta2_dot

struct orthogonal_parameters {
  long double g, m1, m2, l1, l2;
};

inline void orthogonal_rhs(const orthogonal_parameters& p, const lstate& y, lstate& dy) {
  const long double s1 = std::sin(y[0]), c1 = std::cos(y[0]), s2 = std::sin(y[1]), c2 = std::cos(y[1]);
  const long double a11 = (p.m1 + p.m2) * p.l1 * p.l1, a12 = p.m2 * p.l1 * p.l2 * s1 * s2, a22 = p.m2 * p.l2 * p.l2;
  const long double b1 = -p.m2 * p.l1 * p.l2 * s1 * c2 * y[3] * y[3] - (p.m1 + p.m2) * p.g * p.l1 * s1;
  const long double b2 = -p.m2 * p.l1 * p.l2 * c1 * s2 * y[2] * y[2] - p.m2 * p.g * p.l2 * s2;
  const long double det = a11 * a22 - a12 * a12;
  dy = {y[2], y[3], (b1 * a22 - a12 * b2) / det, (a11 * b2 - a12 * b1) / det};
}

}  // namespace bench
