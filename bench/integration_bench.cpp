// Benchmark 2 of the performance issue: work against precision on the orthogonal double pendulum
// of experiment (a), t = 0..20, for elgen's DOPRI5 and DOP853 and Boost.Odeint's dense-output
// runge_kutta_dopri5 and controlled runge_kutta_fehlberg78, all driving the same generated
// right-hand side at rtol = atol = 1e-6 ... 1e-12. The error is the max-norm of the final state
// against a reference computed here by RKF78 in long double at tolerance 1e-18.
// Prints a Markdown table (standard output); the console report goes to standard error.
#include <array>
#include <boost/numeric/odeint.hpp>
#include <boost/numeric/odeint/external/eigen/eigen.hpp>
#include <cmath>

#include "bench_support.hpp"
#include "elgen/runtime/integrator.hpp"
#include "elgen/runtime/system.hpp"
#include "orthogonal_pendulum.hpp"
#include "reference.hpp"

namespace {

namespace odeint = boost::numeric::odeint;
using model = elgen::models::orthogonal_pendulum;
using system_t = elgen::runtime::lagrangian_system<model>;
using vec = system_t::vector;
constexpr double t_end = 20;
const double tolerances[] = {1e-6, 1e-8, 1e-10, 1e-12};

vec initial_state() {
  vec y;
  for (int i = 0; i < 4; ++i) y[i] = model::default_state[static_cast<std::size_t>(i)];
  return y;
}

// The reference: (5.3)/(5.4) in long double with experiment (a)'s parameters.
using bench::lstate;
void rhs_long(const lstate& y, lstate& dy, long double) { bench::orthogonal_rhs({9.8L, 60, 80, 2, 2.5L}, y, dy); }

lstate reference(long double tol) {
  const vec y0 = initial_state();
  lstate y{y0[0], y0[1], y0[2], y0[3]};
  odeint::integrate_adaptive(odeint::make_controlled(tol, tol, odeint::runge_kutta_fehlberg78<lstate, long double>()),
                             rhs_long, y, 0.0L, static_cast<long double>(t_end), 1e-4L);
  return y;
}

const lstate& the_reference() {
  static const lstate r = reference(1e-18L);
  return r;
}

double error_of(const vec& y) {
  double e = 0;
  for (int i = 0; i < 4; ++i)
    e = std::max(e, std::fabs(static_cast<double>(y[i] - the_reference()[static_cast<std::size_t>(i)])));
  return e;
}

struct outcome {
  vec y;
  double evaluations = 0, steps = 0;
};

template <template <class> class Stages>
outcome run_elgen(const system_t& s, double tol) {
  elgen::runtime::integrator_options o;
  o.rtol = o.atol = tol;
  elgen::runtime::integrator<system_t, Stages> it(s, o);
  it.start(0, initial_state(), t_end);
  while (it.step() == elgen::runtime::step_status::accepted) {
  }
  return {it.y(), static_cast<double>(it.stats().evaluations), static_cast<double>(it.stats().accepted)};
}

using odeint_dopri5 = odeint::runge_kutta_dopri5<vec, double, vec, double, odeint::vector_space_algebra>;
using odeint_rkf78 = odeint::runge_kutta_fehlberg78<vec, double, vec, double, odeint::vector_space_algebra>;

template <class Stepper>
outcome run_odeint(const system_t& s, double tol) {
  std::size_t evaluations = 0;
  auto f = [&](const vec& y, vec& dy, double t) {
    ++evaluations;
    s(t, y, dy);
  };
  vec y = initial_state();
  std::size_t steps = 0;
  if constexpr (std::is_same_v<Stepper, odeint_dopri5>)
    steps = odeint::integrate_adaptive(odeint::make_dense_output(tol, tol, Stepper()), f, y, 0.0, t_end, 1e-3);
  else
    steps = odeint::integrate_adaptive(odeint::make_controlled(tol, tol, Stepper()), f, y, 0.0, t_end, 1e-3);
  return {y, static_cast<double>(evaluations), static_cast<double>(steps)};
}

template <class Run>
void measure(benchmark::State& state, Run run) {
  const system_t s;
  const double tol = tolerances[state.range(0)];
  outcome last;
  for (auto _ : state) {
    last = run(s, tol);
    benchmark::DoNotOptimize(last.y);
  }
  state.counters["error"] = error_of(last.y);
  state.counters["evaluations"] = last.evaluations;
  state.counters["steps"] = last.steps;
}

const char* names[] = {"elgen_dopri5", "elgen_dop853", "odeint_dopri5", "odeint_rkf78"};

void register_all() {
  auto add = [](const char* name, auto run) {
    benchmark::RegisterBenchmark(name, [run](benchmark::State& st) { measure(st, run); })
        ->DenseRange(0, 3)
        ->Unit(benchmark::kMicrosecond)
        ->MinTime(0.1);
  };
  add(names[0], run_elgen<elgen::runtime::dopri5_stages>);
  add(names[1], run_elgen<elgen::runtime::dop853_stages>);
  add(names[2], run_odeint<odeint_dopri5>);
  add(names[3], run_odeint<odeint_rkf78>);
}

// Time to reach `error` along a method's points (log-log interpolation); < 0 when out of range.
double time_at(const std::vector<std::pair<double, double>>& points, double error) {
  for (std::size_t i = 0; i + 1 < points.size(); ++i) {
    const auto [e0, t0] = points[i];
    const auto [e1, t1] = points[i + 1];
    const double lo = std::min(e0, e1), hi = std::max(e0, e1);
    if (error < lo || error > hi || e0 == e1) continue;
    const double w = (std::log(error) - std::log(e0)) / (std::log(e1) - std::log(e0));
    return std::exp(std::log(t0) + w * (std::log(t1) - std::log(t0)));
  }
  for (const auto& [e, t] : points)
    if (e <= error) return t;  // reached already at a looser tolerance... or the first point
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  register_all();
  const auto r = bench::run_all(argc, argv, 5);
  std::vector<std::string> expected;
  for (const char* n : names)
    for (int k = 0; k < 4; ++k) expected.push_back(std::string(n) + "/" + std::to_string(k));
  if (!bench::complete(r, expected)) return 0;
  auto at = [&](int method, int k) { return r.at(std::string(names[method]) + "/" + std::to_string(k)); };
  const lstate& ref = the_reference();
  const lstate looser = reference(1e-16L);
  double self = 0;
  for (std::size_t i = 0; i < 4; ++i) self = std::max(self, static_cast<double>(std::fabs(ref[i] - looser[i])));
  std::printf("## 2. Integration: orthogonal double pendulum, experiment (a), t = 0..20 (median of 5 runs)\n\n");
  std::printf(
      "Error: max-norm of the final state against RKF78 in long double at tolerance 1e-18 "
      "(which differs from the same at 1e-16 by %.1e). Time in microseconds per run.\n\n",
      self);
  std::printf(
      "| rtol = atol | elgen DOPRI5 | elgen DOP853 | Odeint dopri5 (dense) | Odeint RKF78 |\n|---|---|---|---|---|\n");
  for (int k = 0; k < 4; ++k) {
    std::printf("| %.0e |", tolerances[k]);
    for (int m = 0; m < 4; ++m) {
      const auto& x = at(m, k);
      std::printf(" %.1f µs, error %.1e (%.0f f-evals) |", x.time, x.counters.at("error"),
                  x.counters.at("evaluations"));
    }
    std::printf("\n");
  }
  // The target: for every Odeint point, elgen's best method reaches that error no slower.
  std::vector<std::pair<double, double>> curves[4];
  for (int m = 0; m < 4; ++m)
    for (int k = 0; k < 4; ++k) curves[m].emplace_back(at(m, k).counters.at("error"), at(m, k).time);
  std::printf(
      "\n| Odeint point | its time (µs) | elgen's best time to the same error (µs) | ratio | target ≤ 1 "
      "|\n|---|---|---|---|---|\n");
  for (int m = 2; m < 4; ++m)
    for (int k = 0; k < 4; ++k) {
      const auto [e, t] = curves[m][static_cast<std::size_t>(k)];
      double best = -1;
      for (int g = 0; g < 2; ++g) {
        const double te = time_at(curves[g], e);
        if (te > 0 && (best < 0 || te < best)) best = te;
      }
      if (best < 0)
        std::printf("| %s at %.0e (error %.1e) | %.1f | beyond elgen's points | | not shown |\n", names[m],
                    tolerances[k], e, t);
      else
        std::printf("| %s at %.0e (error %.1e) | %.1f | %.1f | %.2f | %s |\n", names[m], tolerances[k], e, t, best,
                    best / t, best <= t ? "met" : "not met");
    }
  // For benchmark 5 (scripts/bench): elgen's DOP853 run at 1e-10, in seconds.
  std::printf("\n<!-- elgen_smooth_run_seconds %.9g -->\n", at(1, 2).time * 1e-6);
  return 0;
}
