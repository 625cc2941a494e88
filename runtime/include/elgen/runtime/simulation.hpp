#pragma once
// A run of a generated model: integrate from the initial state to t_end, handing the state to
// a sink every sample_dt (from the dense output) and at the end, and handling the model's
// events. Numerical failures end the run with an outcome and a message; what was computed until
// then has been delivered. What a run is (options, outcome, result, event record, observer) is
// in run.hpp; the driver that performs it in detail/hybrid_run.hpp.
//
// Compiled once per model: the run is declared here and defined in detail/hybrid_run.hpp, which
// only <name>_runs.cpp (written by elgen_add_model, ELGEN_DEFINE_RUNS) includes. A unit that runs
// a model includes <name>_runs.hpp (or this header and the model's) and links the model's
// target; it compiles none of the driver. The sinks are called through std::function: an
// indirect call per row and per event, none per step.

#include <type_traits>
#include <utility>

#include "elgen/runtime/run.hpp"

namespace elgen::runtime {

// The run with the integration pair `Stages` (dopri5_stages, dop853_stages): declared, compiled
// in the model's <name>_runs.cpp. Empty functions are no sinks; `observer` (may be null) follows
// the run (tangent.hpp).
template <class Model, template <class> class Stages>
run_result simulate_pair(const lagrangian_system<Model>& initial_system,
                         const typename lagrangian_system<Model>::vector& y0, const run_options& options,
                         const sample_function<Model>& sink, const event_function<Model>& log,
                         run_observer<Model>* observer);

// The run with the pair options.integration names.
template <class Model>
run_result simulate(const lagrangian_system<Model>& system, const typename lagrangian_system<Model>::vector& y0,
                    const run_options& options, const sample_function<Model>& sink,
                    const event_function<Model>& log = {}, run_observer<Model>* observer = nullptr) {
  if (options.integration == method::dopri5)
    return simulate_pair<Model, dopri5_stages>(system, y0, options, sink, log, observer);
  return simulate_pair<Model, dop853_stages>(system, y0, options, sink, log, observer);
}

namespace detail {

// A sink taking (t, y), (t, y, u) or (t, y, u, contact force) (u: the controls, or with their rates
// as sampled_controls), called in place (not copied: a
// sink that counts or collects keeps what it was given).
template <class Model, class Sink>
sample_function<Model> as_sample_function(Sink& sink) {
  using vector = typename lagrangian_system<Model>::vector;
  using controls = typename lagrangian_system<Model>::controls;
  return [&sink](double t, const vector& y, const sampled_controls<Model>& u, double lambda) {
    if constexpr (std::is_invocable_v<Sink&, double, const vector&, const sampled_controls<Model>&, double>)
      sink(t, y, u, lambda);
    else if constexpr (std::is_invocable_v<Sink&, double, const vector&, const controls&>)
      sink(t, y, u);
    else
      sink(t, y);
  };
}

template <class Model, class Log>
event_function<Model> as_event_function(Log& log) {
  return [&log](const event_record<Model>& e) { log(e); };
}

}  // namespace detail

// The same with any callable sink (and event log, and observer): adapted, then the run above.
template <class Model, class Sink,
          std::enable_if_t<!std::is_same_v<std::decay_t<Sink>, sample_function<Model>>, int> = 0>
run_result simulate(const lagrangian_system<Model>& system, const typename lagrangian_system<Model>::vector& y0,
                    const run_options& options, Sink&& sink) {
  return simulate(system, y0, options, detail::as_sample_function<Model>(sink));
}

template <class Model, class Sink, class Log,
          std::enable_if_t<!std::is_same_v<std::decay_t<Sink>, sample_function<Model>>, int> = 0>
run_result simulate(const lagrangian_system<Model>& system, const typename lagrangian_system<Model>::vector& y0,
                    const run_options& options, Sink&& sink, Log&& log, run_observer<Model>* observer = nullptr) {
  return simulate(system, y0, options, detail::as_sample_function<Model>(sink), detail::as_event_function<Model>(log),
                  observer);
}

}  // namespace elgen::runtime

// In <name>_runs.hpp: the runs of `Model` are compiled elsewhere (its <name>_runs.cpp).
#define ELGEN_DECLARE_RUNS_OF_PAIR(Model, Stages)                                                               \
  extern template ::elgen::runtime::run_result elgen::runtime::simulate_pair<Model, Stages>(                    \
      const ::elgen::runtime::lagrangian_system<Model>&,                                                        \
      const typename ::elgen::runtime::lagrangian_system<Model>::vector&, const ::elgen::runtime::run_options&, \
      const ::elgen::runtime::sample_function<Model>&, const ::elgen::runtime::event_function<Model>&,          \
      ::elgen::runtime::run_observer<Model>*)
#define ELGEN_DECLARE_RUNS(Model)                                     \
  ELGEN_DECLARE_RUNS_OF_PAIR(Model, ::elgen::runtime::dopri5_stages); \
  ELGEN_DECLARE_RUNS_OF_PAIR(Model, ::elgen::runtime::dop853_stages)

namespace elgen::runtime::detail {
// What a run with a pair whose runs were not compiled for the model throws.
[[noreturn]] void pair_not_compiled(const char* model, const char* pair);
}  // namespace elgen::runtime::detail

// In <name>_runs.hpp, for a pair elgen_add_model(... PAIRS ...) leaves out: that pair's run is a
// specialization (in <name>_runs.cpp) that throws std::logic_error saying so.
#define ELGEN_DECLARE_MISSING_RUNS_OF_PAIR(Model, Stages)                                                       \
  template <>                                                                                                   \
  ::elgen::runtime::run_result elgen::runtime::simulate_pair<Model, Stages>(                                    \
      const ::elgen::runtime::lagrangian_system<Model>&,                                                        \
      const typename ::elgen::runtime::lagrangian_system<Model>::vector&, const ::elgen::runtime::run_options&, \
      const ::elgen::runtime::sample_function<Model>&, const ::elgen::runtime::event_function<Model>&,          \
      ::elgen::runtime::run_observer<Model>*)
#define ELGEN_DEFINE_MISSING_RUNS_OF_PAIR(Model, Stages, pair_name)                                             \
  template <>                                                                                                   \
  ::elgen::runtime::run_result elgen::runtime::simulate_pair<Model, Stages>(                                    \
      const ::elgen::runtime::lagrangian_system<Model>&,                                                        \
      const typename ::elgen::runtime::lagrangian_system<Model>::vector&, const ::elgen::runtime::run_options&, \
      const ::elgen::runtime::sample_function<Model>&, const ::elgen::runtime::event_function<Model>&,          \
      ::elgen::runtime::run_observer<Model>*) {                                                                 \
    ::elgen::runtime::detail::pair_not_compiled(Model::name, pair_name);                                        \
  }
