// Benchmark 6: the cost of a variational step (the state and its transition matrix, tangent.hpp)
// against a plain step of the same model, both DOP853 with the same fixed step over the same
// span; the target is at most (n + 2) times for n coordinates. Medians of 9 repetitions, timed
// in the same run. Prints a Markdown table.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <utility>
#include <vector>

#include "double_pendulum_runs.hpp"
#include "elgen/runtime/tangent.hpp"
#include "furze_pivot_impact_runs.hpp"
#include "planar_chain_runs.hpp"
#include "simple_pendulum_runs.hpp"
#include "timing.hpp"

namespace {

using namespace elgen::runtime;
constexpr int steps = 20000;
constexpr double h = 1e-3;

template <class F>
double median_seconds(F&& f) {
  return bench::median_seconds(std::forward<F>(f), 9);
}

template <class System>
double integrate(const System& f, const typename System::vector& x0) {
  integrator_options o;
  o.fixed_step = h;
  integrator<System, dop853_stages> ode(f, o);
  ode.start(0.0, x0, steps * h);
  while (ode.step() == step_status::accepted) {
  }
  return ode.y()[0];  // used, so the work is not optimized away
}

template <class Model>
void row() {
  constexpr int N = static_cast<int>(Model::n_state);
  lagrangian_system<Model> s;
  typename lagrangian_system<Model>::vector y0;
  for (int i = 0; i < N; ++i) y0[i] = Model::default_state[static_cast<std::size_t>(i)];
  variational_system<Model> v;
  v.s = s;
  typename variational_system<Model>::vector x0 = variational_system<Model>::vector::Zero();
  x0.template head<N>() = y0;
  Eigen::Map<tangent_matrix<Model>>(x0.data() + N).setIdentity();
  volatile double sink = 0;
  const double plain = median_seconds([&] { sink = sink + integrate(s, y0); });
  const double variational = median_seconds([&] { sink = sink + integrate(v, x0); });
  const double ratio = variational / plain;
  const double target = static_cast<double>(Model::n_coordinates) + 2;
  std::printf("| %s | %zu | %.1f | %.1f | %.2f | %.0f | %s |\n", Model::name, Model::n_coordinates, 1e9 * plain / steps,
              1e9 * variational / steps, ratio, target, ratio <= target ? "met" : "not met");
}

}  // namespace

int main() {
  std::printf("## 6. Variational step against a plain step (DOP853, fixed step, median of 9 runs)\n\n");
  std::printf("| model | n | plain step (ns) | variational step (ns) | ratio | target <= n + 2 | |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  row<elgen::models::simple_pendulum>();
  row<elgen::models::double_pendulum>();
  row<elgen::models::furze_pivot_impact>();
  row<elgen::models::planar_chain>();
  std::printf("\n");
}
