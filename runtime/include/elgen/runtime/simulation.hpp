#pragma once
// A sampled run of a generated model: integrate from the initial state to t_end, handing the
// state to a sink every sample_dt (from the dense output) and at the end. Numerical failures
// end the run with an outcome and a message; what was computed until then has been delivered.

#include <cmath>
#include <sstream>
#include <string>

#include "elgen/runtime/integrator.hpp"
#include "elgen/runtime/system.hpp"

namespace elgen::runtime {

enum class outcome { completed, step_size_underflow, non_finite, too_many_steps, singular_mass_matrix };

const char* outcome_name(outcome o);

struct run_options {
  double t_start = 0;
  double t_end = 10;
  double sample_dt = 0.01;  // <= 0: one row per accepted step
  method integration = method::dop853;
  integrator_options integrator;
};

struct run_result {
  outcome status = outcome::completed;
  std::string message;  // empty when completed
  double t_stop = 0;    // where the run ended
  integrator_stats stats;
};

// Validates options; returns an empty string when they are usable, else what is wrong.
std::string check_run_options(const run_options& o);

// Sink: void(double t, const vector& y) for each sample, in increasing t.
template <class Model, template <class> class Stages, class Sink>
run_result simulate_with(const lagrangian_system<Model>& system,
                         const typename lagrangian_system<Model>::vector& y0,
                         const run_options& options, Sink&& sink) {
  using system_t = lagrangian_system<Model>;
  using vector = typename system_t::vector;
  run_result result;
  result.t_stop = options.t_start;
  if (!system.mass_matrix_positive_definite(options.t_start, y0)) {
    result.status = outcome::singular_mass_matrix;
    result.message = "the mass matrix is singular or not positive definite at the initial state";
    return result;
  }
  integrator<system_t, Stages> ode(system, options.integrator);
  ode.start(options.t_start, y0, options.t_end);
  sink(options.t_start, y0);
  const double dt = options.sample_dt;
  std::size_t next_sample = 1;
  vector y;
  while (true) {
    const step_status s = ode.step();
    if (s == step_status::finished) break;
    if (s != step_status::accepted) {
      std::ostringstream m;
      m.precision(17);
      switch (s) {
        case step_status::step_size_underflow:
          result.status = outcome::step_size_underflow;
          m << "step size underflow at t = " << ode.t() << " (step " << ode.next_step_size() << ")";
          break;
        case step_status::non_finite:
          result.status = outcome::non_finite;
          m << "the state or its derivative became NaN or infinite after t = " << ode.t();
          break;
        default:
          result.status = outcome::too_many_steps;
          m << "more than " << options.integrator.max_steps << " steps before t = " << ode.t();
          break;
      }
      result.message = m.str();
      break;
    }
    if (dt > 0) {
      while (true) {
        const double ts = options.t_start + static_cast<double>(next_sample) * dt;
        if (ts >= ode.t() || ts >= options.t_end) break;
        ode.dense(ts, y);
        sink(ts, y);
        ++next_sample;
      }
    } else if (ode.t() < options.t_end) {
      sink(ode.t(), ode.y());
    }
  }
  result.t_stop = ode.t();
  result.stats = ode.stats();
  // Always a last row where the run ended (t_end when completed).
  sink(ode.t(), ode.y());
  return result;
}

template <class Model, class Sink>
run_result simulate(const lagrangian_system<Model>& system,
                    const typename lagrangian_system<Model>::vector& y0, const run_options& options,
                    Sink&& sink) {
  if (options.integration == method::dopri5)
    return simulate_with<Model, dopri5_stages>(system, y0, options, sink);
  return simulate_with<Model, dop853_stages>(system, y0, options, sink);
}

}  // namespace elgen::runtime
