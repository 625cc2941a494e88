#pragma once
// elsim's view of a generated model: its names and defaults, and a run function instantiated
// for the model type (one indirect call per run, none per step).

#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "elgen/runtime/csv.hpp"
#include "elgen/runtime/simulation.hpp"

namespace elsim {

struct run_request {
  std::vector<double> parameters;  // in the model's order
  std::vector<double> state;       // q then q_dot
  std::vector<double> controls;
  elgen::runtime::run_options options;
  std::string output = "-";        // trajectory CSV path, "-" for standard output
  std::string events;              // event log CSV path, empty for none
};

struct run_summary {
  elgen::runtime::run_result result;
  double energy_start = 0, energy_end = 0;
  std::size_t rows = 0;
  std::size_t events = 0;
};

struct model_entry {
  std::string name, title;
  std::vector<std::string> parameters, coordinates, velocities, controls, outputs;
  std::vector<double> default_parameters, default_state, default_controls;
  run_summary (*run)(const run_request&) = nullptr;
};

template <class Model>
run_summary run_model(const run_request& request) {
  using system_t = elgen::runtime::lagrangian_system<Model>;
  system_t system;
  for (std::size_t i = 0; i < Model::n_parameters; ++i) system.p[i] = request.parameters[i];
  for (std::size_t i = 0; i < Model::n_controls; ++i) system.u[i] = request.controls[i];
  typename system_t::vector y0;
  for (std::size_t i = 0; i < Model::n_state; ++i) y0[static_cast<Eigen::Index>(i)] = request.state[i];

  elgen::runtime::csv_writer csv(request.output);
  std::vector<std::string> columns{"time"};
  for (const char* c : Model::coordinate_names) columns.emplace_back(c);
  for (const char* c : Model::velocity_names) columns.emplace_back(c);
  for (const char* c : Model::control_names) columns.emplace_back(c);
  columns.emplace_back("energy");
  for (const char* c : Model::output_names) columns.emplace_back(c);
  // Models whose stops can hold a contact get its force (0 while free).
  bool sticks = false;
  for (bool b : Model::event_can_stick) sticks = sticks || b;
  if (sticks) columns.emplace_back("contact_force");
  csv.header(columns);

  run_summary summary;
  summary.energy_start = system.energy(request.options.t_start, y0);
  constexpr std::size_t width = 1 + Model::n_state + Model::n_controls + 1 + Model::n_outputs + 1;
  const std::size_t used = width - (sticks ? 0 : 1);
  std::array<double, width> row{};
  auto sink = [&](double t, const typename system_t::vector& y, const typename system_t::controls& u,
                  double contact_force) {
    std::size_t k = 0;
    row[k++] = t;
    for (std::size_t i = 0; i < Model::n_state; ++i) row[k++] = y[static_cast<Eigen::Index>(i)];
    for (std::size_t i = 0; i < Model::n_controls; ++i) row[k++] = u[i];
    row[k++] = Model::energy(t, y.data(), u.data(), system.p.data());
    summary.energy_end = row[k - 1];
    if constexpr (Model::n_outputs > 0) Model::outputs(t, y.data(), u.data(), system.p.data(), row.data() + k);
    row[width - 1] = contact_force;
    csv.row(row.data(), used);
    ++summary.rows;
  };

  // Event log: index,time,event,energy_before,energy_after, post-event state, pre-event state.
  std::optional<elgen::runtime::csv_writer> events;
  std::vector<std::string> state_names;
  for (const char* c : Model::coordinate_names) state_names.emplace_back(c);
  for (const char* c : Model::velocity_names) state_names.emplace_back(c);
  for (const char* c : Model::control_names) state_names.emplace_back(c);
  if (!request.events.empty()) {
    events.emplace(request.events);
    std::vector<std::string> header{"index", "time", "event", "energy_before", "energy_after"};
    for (const auto& s : state_names) header.push_back(s);
    for (const auto& s : state_names) header.push_back(s + "_before");
    header.push_back("zeno_impacts");
    header.push_back("zeno_remainder");
    events->header(header);
  }
  auto log = [&](const elgen::runtime::event_record<Model>& e) {
    ++summary.events;
    if (!events) return;
    std::vector<double> values;
    for (std::size_t i = 0; i < Model::n_state; ++i) values.push_back(e.y_after[static_cast<Eigen::Index>(i)]);
    for (std::size_t i = 0; i < Model::n_controls; ++i) values.push_back(e.u_after[i]);
    for (std::size_t i = 0; i < Model::n_state; ++i) values.push_back(e.y_before[static_cast<Eigen::Index>(i)]);
    for (std::size_t i = 0; i < Model::n_controls; ++i) values.push_back(e.u_before[i]);
    events->event_row(e.index, e.time, e.label, e.energy_before, e.energy_after, values,
                      e.label.rfind("zeno:", 0) == 0, e.zeno_impacts, e.zeno_remainder);
  };
  summary.result = elgen::runtime::simulate(system, y0, request.options, sink, log);
  csv.flush();
  if (events) events->flush();
  return summary;
}

template <class Model>
model_entry make_entry() {
  model_entry e;
  e.name = Model::name;
  e.title = Model::title;
  for (const char* c : Model::parameter_names) e.parameters.emplace_back(c);
  for (const char* c : Model::coordinate_names) e.coordinates.emplace_back(c);
  for (const char* c : Model::velocity_names) e.velocities.emplace_back(c);
  for (const char* c : Model::control_names) e.controls.emplace_back(c);
  for (const char* c : Model::output_names) e.outputs.emplace_back(c);
  e.default_parameters.assign(Model::default_parameters.begin(), Model::default_parameters.end());
  e.default_state.assign(Model::default_state.begin(), Model::default_state.end());
  e.default_controls.assign(Model::default_controls.begin(), Model::default_controls.end());
  e.run = &run_model<Model>;
  return e;
}

// Defined in the registry generated by CMake from models/*.toml.
const std::vector<model_entry>& shipped_models();

}  // namespace elsim
