#pragma once
// A run of a generated model with everything it hands out kept: its result, its event log, and
// each sample's time, state and contact force (the runtime tests' common record of a run).

#include <vector>

#include "elgen/runtime/simulation.hpp"

namespace elgen::testing {

template <class Model>
struct run_log {
  using vector = typename elgen::runtime::lagrangian_system<Model>::vector;
  elgen::runtime::run_result result;
  std::vector<elgen::runtime::event_record<Model>> events;
  std::vector<double> times;
  std::vector<vector> rows;
  std::vector<double> contact_force;
};

template <class Model>
run_log<Model> record_run(const elgen::runtime::lagrangian_system<Model>& s,
                          const typename elgen::runtime::lagrangian_system<Model>::vector& y0,
                          const elgen::runtime::run_options& o) {
  run_log<Model> out;
  out.result = elgen::runtime::simulate(
      s, y0, o,
      [&](double t, const auto& y, const auto&, double lambda) {
        out.times.push_back(t);
        out.rows.push_back(y);
        out.contact_force.push_back(lambda);
      },
      [&](const elgen::runtime::event_record<Model>& e) { out.events.push_back(e); });
  return out;
}

}  // namespace elgen::testing
