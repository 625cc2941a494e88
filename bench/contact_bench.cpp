// The cost of contact: a step of a run with 1, 2 and 4 stops held (four balls, each on its own
// floor, the others in free flight high above theirs) against a step of free flight (all four
// flying), at the same fixed step, so that the cost per step is compared on equal work for the
// integrator. In contact each step evaluates the held forces (one stop: a closed formula; several:
// their coupled system), scans each held force for a release and projects drift back.
// Prints a Markdown table (medians of 15 rounds).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include "elgen/runtime/detail/hybrid_run.hpp"  // simulate_inline: the sinks inlined
#include "shelf_balls.hpp"

namespace {

using model = elgen::models::shelf_balls;
using system_t = elgen::runtime::lagrangian_system<model>;

// One run with the first `held` balls at rest on their floors: nanoseconds per accepted step.
double per_step(int held) {
  system_t s;
  system_t::vector y0;
  y0.setZero();
  for (int i = 0; i < 4; ++i) y0[i] = i < held ? 0.0 : 100.0;
  elgen::runtime::run_options o;
  o.t_end = 2.0;
  o.sample_dt = 0;  // no samples: the steps themselves
  o.integrator.fixed_step = 1e-4;
  std::size_t zeno_rows = 0;
  const auto start = std::chrono::steady_clock::now();
  const auto r = elgen::runtime::simulate_inline<model, elgen::runtime::dop853_stages>(
      s, y0, o, [](double, const auto&, const auto&) {},
      [&](const elgen::runtime::event_record<model>& e) { zeno_rows += e.label.rfind("zeno:", 0) == 0; });
  const auto stop = std::chrono::steady_clock::now();
  if (zeno_rows != static_cast<std::size_t>(held))
    std::fprintf(stderr, "expected %d contacts, saw %zu\n", held, zeno_rows);
  return std::chrono::duration<double, std::nano>(stop - start).count() / static_cast<double>(r.stats.accepted);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

// The configurations are run in turn (free flight, 1, 2, 4 stops held; 15 rounds), so that a
// slow spell of the shared machine falls on all of them; each ratio is the median of the rounds'
// ratios to the same round's free flight.
int main() {
  const std::vector<int> configurations = {0, 1, 2, 4};
  std::vector<std::vector<double>> times(configurations.size()), ratios(configurations.size());
  for (int round = 0; round < 15; ++round) {
    std::vector<double> now;
    for (int held : configurations) now.push_back(per_step(held));
    for (std::size_t c = 0; c < configurations.size(); ++c) {
      times[c].push_back(now[c]);
      ratios[c].push_back(now[c] / now[0]);
    }
  }
  std::printf("| stops held | ns per step | ratio to free flight | target (one stop) |\n|---|---|---|---|\n");
  for (std::size_t c = 0; c < configurations.size(); ++c) {
    const int held = configurations[c];
    std::printf("| %d%s | %.0f | %.2f | %s |\n", held, held == 0 ? " (free flight)" : "", median(times[c]),
                median(ratios[c]), held == 1 ? "<= 2" : "");
  }
  return 0;
}
