#pragma once
// Locating a sign change of a scalar function of t to a few ulps of t: the root finder of the
// event engine (guard crossings, turning points of guards, contact releases).

#include <algorithm>
#include <cmath>
#include <limits>

namespace elgen::runtime {

inline int sign_of(double x) { return x > 0 ? 1 : x < 0 ? -1 : 0; }

// f(lo) has sign s (s = ±1) and f(hi) does not. Returns the right end of a bracket [lo', hi']
// no wider than a few ulps of t (the first point found on the far side or at zero). Illinois
// style: secant steps, with a bisection every third iteration so that a badly scaled f still
// converges linearly.
template <class F>
double locate_sign_change(F&& f, double lo, double hi, int s) {
  constexpr double eps = std::numeric_limits<double>::epsilon();
  double flo = f(lo), fhi = f(hi);
  for (int it = 0; it < 200; ++it) {
    if (!(hi - lo > 2 * eps * std::max(std::abs(lo), std::abs(hi)) && hi - lo > std::numeric_limits<double>::min()))
      break;
    double mid = (it % 3 == 2 || flo == fhi) ? 0.5 * (lo + hi) : hi - fhi * (hi - lo) / (fhi - flo);
    if (!(mid > lo && mid < hi)) mid = 0.5 * (lo + hi);
    if (!(mid > lo && mid < hi)) break;
    const double fm = f(mid);
    if (sign_of(fm) == s) {
      lo = mid;
      flo = fm;
    } else {
      hi = mid;
      fhi = fm;
    }
  }
  return hi;
}

}  // namespace elgen::runtime
