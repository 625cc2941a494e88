// Benchmark 9: a branch of periodic orbits (continuation.hpp) against separate orbit searches at
// the same parameter values: the ball on a vibrating table, period-1 orbits for A from 1.1 to 2
// times the fold's amplitude, 200 points (the step held at 1/200 of the range), and 200
// find_periodic_orbit calls each from the same start near the first orbit, as 200 separate
// `elsim --periodic-orbit` runs would be. Target: the branch within 2 s. Medians of 5 runs, timed
// in the same run. Prints a Markdown table.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

#include "elgen/runtime/continuation.hpp"
#include "table_ball_runs.hpp"
#include "timing.hpp"

namespace {

using namespace elgen::runtime;
using Model = elgen::models::table_ball;
constexpr double g = 9.8, w = 10.0, e = 0.5, T = 2 * M_PI / w;
const double A_fold = M_PI * g * (1 - e) / (w * w * (1 + e));

template <class F>
double median_seconds(F&& f) {
  return bench::median_seconds(std::forward<F>(f), 5);
}

}  // namespace

int main() {
  lagrangian_system<Model> s;
  s.p = {g, 1.0, 1.1 * A_fold, w, e};
  continuation_options o;
  o.parameter = 2;
  o.from = 1.1 * A_fold, o.to = 2.0 * A_fold;
  o.step = o.step_max = 1.0 / 200;
  o.orbit.period = T;
  o.orbit.t_limit = 5 * T;
  o.orbit.run.integrator.rtol = o.orbit.run.integrator.atol = 1e-10;
  o.orbit.tolerance = 1e-8;
  const double V = g * T * (1 - e) / (2 * (1 + e)), t0 = std::acos(V / (o.from * w)) / w + 1e-3;
  const lagrangian_system<Model>::vector y0(o.from * std::sin(w * t0), g * T / 2 * 1.001);
  std::size_t points = 0, found = 0;
  const double branch = median_seconds([&] { points = continue_periodic_orbits(s, t0, y0, o).points.size(); });
  const double separate = median_seconds([&] {
    found = 0;
    for (int k = 0; k < 200; ++k) {
      lagrangian_system<Model> at = s;
      at.p[2] = o.from + (o.to - o.from) * k / 199.0;
      found += find_periodic_orbit(at, t0, y0, o.orbit).converged;
    }
  });
  std::printf("## 9. A branch of periodic orbits against separate orbit searches (vibrating table, rtol 1e-10)\n\n");
  std::printf("| how | points | time (ms) | per point (ms) | against separate | target: branch < 2 s |\n");
  std::printf("|---|---|---|---|---|---|\n");
  std::printf("| 200 separate searches from one start | %zu found | %.1f | %.3f | 1.00 | |\n", found, 1e3 * separate,
              1e3 * separate / 200);
  std::printf("| one branch (--continue) | %zu | %.1f | %.3f | %.2f | %s |\n\n", points, 1e3 * branch,
              1e3 * branch / static_cast<double>(points), branch / separate, branch < 2 ? "met" : "not met");
}
