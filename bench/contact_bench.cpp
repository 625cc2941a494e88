// The cost of contact: a step of a run with 1, 2 and 4 stops held (four balls, each on its own
// floor, the others in free flight high above theirs) against a step of free flight (all four
// flying), at the same fixed step, so that the cost per step is compared on equal work for the
// integrator. In contact each step evaluates the held forces (one stop: a closed formula; several:
// their coupled system), scans each held force for a release and projects drift back.
// Prints a Markdown table (median of 9 runs).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include "elgen/runtime/detail/hybrid_run.hpp"  // simulate_inline: the sinks inlined
#include "shelf_balls.hpp"

namespace {

using model = elgen::models::shelf_balls;
using system_t = elgen::runtime::lagrangian_system<model>;

// Nanoseconds per accepted step of a run with the first `held` balls at rest on their floors.
double per_step(int held) {
  system_t s;
  system_t::vector y0;
  y0.setZero();
  for (int i = 0; i < 4; ++i) y0[i] = i < held ? 0.0 : 100.0;
  elgen::runtime::run_options o;
  o.t_end = 2.0;
  o.sample_dt = 0;  // no samples: the steps themselves
  o.integrator.fixed_step = 1e-4;
  std::vector<double> times;
  std::size_t steps = 0, held_after = 0;
  for (int rep = 0; rep < 9; ++rep) {
    std::size_t zeno_rows = 0;
    const auto start = std::chrono::steady_clock::now();
    const auto r = elgen::runtime::simulate_inline<model, elgen::runtime::dop853_stages>(
        s, y0, o, [](double, const auto&, const auto&) {},
        [&](const elgen::runtime::event_record<model>& e) { zeno_rows += e.label.rfind("zeno:", 0) == 0; });
    const auto stop = std::chrono::steady_clock::now();
    steps = r.stats.accepted;
    held_after = zeno_rows;
    times.push_back(std::chrono::duration<double, std::nano>(stop - start).count());
  }
  if (held_after != static_cast<std::size_t>(held))
    std::fprintf(stderr, "expected %d contacts, saw %zu\n", held, held_after);
  std::sort(times.begin(), times.end());
  return times[times.size() / 2] / static_cast<double>(steps);
}

}  // namespace

int main() {
  const double free_flight = per_step(0);
  std::printf("| stops held | ns per step | ratio to free flight | target (one stop) |\n|---|---|---|---|\n");
  std::printf("| 0 (free flight) | %.0f | 1.00 | |\n", free_flight);
  for (int held : {1, 2, 4}) {
    const double t = per_step(held);
    std::printf("| %d | %.0f | %.2f | %s |\n", held, t, t / free_flight, held == 1 ? "<= 2" : "");
  }
  return 0;
}
