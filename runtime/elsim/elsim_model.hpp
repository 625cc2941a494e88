#pragma once
// elsim's view of a generated model: its names and defaults, and a run function instantiated
// for the model type (one indirect call per run, none per step).

#include <charconv>
#include <cmath>
#include <complex>
#include <cstdio>
#include <functional>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "elgen/runtime/continuation.hpp"
#include "elgen/runtime/csv.hpp"
#include "elgen/runtime/erased_model.hpp"
#include "elgen/runtime/parameter_sensitivity.hpp"
#include "elgen/runtime/simulation.hpp"
#include "elgen/runtime/tangent.hpp"

namespace elsim {

struct kept_output;

struct run_request {
  std::vector<double> parameters;  // in the model's order
  std::vector<double> state;       // q then q_dot
  std::vector<double> controls;
  elgen::runtime::run_options options;
  std::string output = "-";  // trajectory CSV path, "-" for standard output
  std::string events;        // event log CSV path, empty for none
  // A Poincare section: the trajectory output has one row per firing of this event (its name),
  // with the time and the post-event state, instead of the samples. Empty: the samples.
  std::string poincare;
  std::function<void(double)> progress;  // called with t at every output row (may be empty)
  // The state transition matrix dy(t)/dy(t_start) as phi:<y_i>:<y_j> columns after the others
  // (NaN from where the linearization stops following the run; run_summary says why).
  bool sensitivity = false;
  // The derivatives dy(t)/dp of these parameters (indices) as phi:<y_i>:<p> columns after those
  // (--sensitivity-to NAME; NaN likewise from where they are not followed).
  std::vector<std::size_t> parameter_sensitivity;
  // Rows kept in memory instead of written (sweeps): the output's values row after row (with a
  // section, every section row; else the last row only), and the columns' names.
  std::vector<double>* capture = nullptr;
  std::vector<std::string>* capture_columns = nullptr;
  // --slack follow: the rope followed through its slack phases (model_entry::run_following).
  bool slack_follow = false;
  // A run kept in memory instead of written (a program that embeds elsim: the Python module):
  // every row of the output and of the event log, with the CSV files' columns.
  kept_output* kept = nullptr;
};

// What a kept run holds: the rows of the output and of the event log as the CSV files would have
// them, row after row.
struct kept_output {
  std::vector<std::string> columns;
  std::vector<double> rows;
  std::vector<std::string> event_columns;  // the event log's header (index, time, event, ...)
  std::vector<std::string> event_labels;   // each event's name
  // Each event's numbers in the header's order without the label: index, time, energy_before,
  // energy_after, the state and controls after, before, zeno_impacts, zeno_remainder (the last
  // two NaN unless it is a Zeno point, whose label starts with "zeno:").
  std::vector<double> event_values;
};

// `elsim --periodic-orbit EVENT`: a fixed point of the K-th return map to EVENT's section.
struct orbit_request {
  std::vector<double> parameters, state, controls;
  elgen::runtime::orbit_options options;
  double t_start = 0;
};

// `elsim --periodic-orbit EVENT --continue NAME=FROM:TO`: the branch through the orbit at FROM.
struct branch_request {
  std::vector<double> parameters, state, controls;
  elgen::runtime::continuation_options options;
  double t_start = 0;
};

struct run_summary {
  elgen::runtime::run_result result;
  double energy_start = 0, energy_end = 0;
  std::size_t rows = 0;
  std::size_t events = 0;
  std::string sensitivity_problem;  // what the linearization did not follow (empty: all of it)
};

struct event_info {
  std::string name;
  int direction = 0;                 // +1 rising, -1 falling, 0 both
  std::vector<std::string> effects;  // set, move, impact, reset, terminal; none: an observer
  bool condition = false;            // has an `if`
};

// A [[constraint]]: its force is a trajectory column; a rope's run ends where it goes slack.
struct constraint_info {
  std::string name;
  bool unilateral = false;
};

struct model_entry {
  std::string name, title;
  std::vector<event_info> events;
  std::vector<constraint_info> constraints;
  std::string hash;  // FNV-1a of the model file the model was generated from
  std::vector<std::string> parameters, coordinates, velocities, controls, outputs;
  std::vector<double> default_parameters, default_state, default_controls;
  bool autonomous = true;     // no explicit t
  bool linearized = false;    // run supports --sensitivity, orbit is set
  bool by_parameter = false;  // run supports --sensitivity-to
  // The integration pairs run has (a model compiled at run time for its own sizes has the one its
  // run asked for).
  bool runs_dopri5 = true, runs_dop853 = true;
  bool runs(elgen::runtime::method m) const { return m == elgen::runtime::method::dopri5 ? runs_dopri5 : runs_dop853; }
  std::function<run_summary(const run_request&)> run;
  // A run with the rope followed through its slack phases (elsim_follow.hpp): only for a model
  // file compiled with its relaxed twin (elsim PATH.toml --slack follow).
  std::function<run_summary(const run_request&)> run_following;
  elgen::runtime::orbit_result (*orbit)(const orbit_request&) = nullptr;
  elgen::runtime::branch_result (*branch)(const branch_request&) = nullptr;  // set with orbit
};

// The event log CSV (`--events`): index,time,event,energy_before,energy_after, the post-event
// state and controls, the pre-event ones (<name>_before), zeno_impacts, zeno_remainder. Nothing
// when no file is asked for.
// Kept in memory instead (run_request::kept): the same rows.
class event_log_writer {
 public:
  event_log_writer(const run_request& request, const std::vector<std::string>& state_names) : kept_(request.kept) {
    if (!kept_ && request.events.empty()) return;
    std::vector<std::string> header{"index", "time", "event", "energy_before", "energy_after"};
    for (const auto& s : state_names) header.push_back(s);
    for (const auto& s : state_names) header.push_back(s + "_before");
    header.push_back("zeno_impacts");
    header.push_back("zeno_remainder");
    if (kept_) {
      kept_->event_columns = header;
      return;
    }
    csv_.emplace(request.events);
    csv_->header(header);
  }
  template <class Record>
  void write(const Record& e, std::size_t n_state, std::size_t n_controls) {
    if (!csv_ && !kept_) return;
    values_.clear();
    for (std::size_t i = 0; i < n_state; ++i) values_.push_back(e.y_after[static_cast<Eigen::Index>(i)]);
    for (std::size_t i = 0; i < n_controls; ++i) values_.push_back(e.u_after[i]);
    for (std::size_t i = 0; i < n_state; ++i) values_.push_back(e.y_before[static_cast<Eigen::Index>(i)]);
    for (std::size_t i = 0; i < n_controls; ++i) values_.push_back(e.u_before[i]);
    const bool zeno = e.label.rfind("zeno:", 0) == 0;
    if (csv_) {
      csv_->event_row(e.index, e.time, e.label, e.energy_before, e.energy_after, values_, zeno, e.zeno_impacts,
                      e.zeno_remainder);
      return;
    }
    const double nan = std::numeric_limits<double>::quiet_NaN();
    kept_->event_labels.push_back(e.label);
    auto& v = kept_->event_values;
    v.insert(v.end(), {static_cast<double>(e.index), e.time, e.energy_before, e.energy_after});
    v.insert(v.end(), values_.begin(), values_.end());
    v.insert(v.end(), {zeno ? static_cast<double>(e.zeno_impacts) : nan, zeno ? e.zeno_remainder : nan});
  }
  void flush() {
    if (csv_) csv_->flush();
  }

 private:
  kept_output* kept_ = nullptr;
  std::optional<elgen::runtime::csv_writer> csv_;
  std::vector<double> values_;
};

// Where a run's rows go: the output CSV file; memory (run_request::kept: every row); or a
// sweep's capture (run_request::capture: the last row, or every row of a section).
class row_writer {
 public:
  explicit row_writer(const run_request& request) : request_(request) {
    if (!request.kept && !request.capture) csv_.emplace(request.output);
  }
  void header(const std::vector<std::string>& columns) {
    if (csv_) csv_->header(columns);
    if (request_.kept) request_.kept->columns = columns;
    if (request_.capture_columns) *request_.capture_columns = columns;
  }
  void row(const double* values, std::size_t n) {
    if (csv_) {
      csv_->row(values, n);
    } else if (request_.kept) {
      request_.kept->rows.insert(request_.kept->rows.end(), values, values + n);
    } else {
      if (request_.poincare.empty()) request_.capture->clear();  // the last row only
      request_.capture->insert(request_.capture->end(), values, values + n);
    }
  }
  void flush() {
    if (csv_) csv_->flush();
  }

 private:
  const run_request& request_;
  std::optional<elgen::runtime::csv_writer> csv_;
};

// A trajectory's columns: time, coordinates, velocities, controls, energy, outputs (constraint
// forces last), and contact_force for a model whose stops can hold a contact (`sticks`: it has).
template <class Model>
std::vector<std::string> trajectory_columns(const Model& model, bool& sticks) {
  std::vector<std::string> columns{"time"};
  for (std::size_t i = 0; i < model.n_coordinates; ++i) columns.emplace_back(model.coordinate_names[i]);
  for (std::size_t i = 0; i < model.n_coordinates; ++i) columns.emplace_back(model.velocity_names[i]);
  for (std::size_t i = 0; i < model.n_controls; ++i) columns.emplace_back(model.control_names[i]);
  columns.emplace_back("energy");
  for (std::size_t i = 0; i < model.n_outputs; ++i) columns.emplace_back(model.output_names[i]);
  sticks = false;
  for (std::size_t k = 0; k < model.n_events; ++k) sticks = sticks || model.event_can_stick[k];
  if (sticks) columns.emplace_back("contact_force");
  return columns;
}

// One run of `model` (a generated model type, or elgen::runtime::erased_model with its table) with
// the pair Stages (dopri5_stages or dop853_stages); `linearized`: with the code of --sensitivity
// (generated models only); `parameter_code`: with the code of --sensitivity-to as well.
template <class Model, template <class> class Stages, bool linearized, bool parameter_code = linearized>
run_summary run_with(const Model& model, const run_request& request) {
  using system_t = elgen::runtime::lagrangian_system<Model>;
  system_t system;
  if constexpr (elgen::runtime::shape<Model>::dynamic) system.model = model;
  for (std::size_t i = 0; i < model.n_parameters; ++i) system.p[i] = request.parameters[i];
  for (std::size_t i = 0; i < model.n_controls; ++i) system.u[i] = request.controls[i];
  const std::size_t N = model.n_state, n_controls = model.n_controls;
  typename system_t::vector y0 = system.zero_state();
  for (std::size_t i = 0; i < N; ++i) y0[static_cast<Eigen::Index>(i)] = request.state[i];

  row_writer csv(request);
  bool sticks = false;
  std::vector<std::string> columns = trajectory_columns(model, sticks);
  std::vector<std::string> state_columns(columns.begin() + 1, columns.begin() + 1 + static_cast<std::ptrdiff_t>(N));
  if (request.sensitivity)
    for (const auto& r : state_columns)
      for (const auto& c : state_columns) columns.push_back("phi:" + r + ":" + c);
  const std::vector<std::size_t>& by_parameter = request.parameter_sensitivity;
  for (const auto& r : state_columns)
    for (const std::size_t j : by_parameter) columns.push_back("phi:" + r + ":" + model.parameter_names[j]);
  csv.header(columns);
  struct no_tracker {};
  using tracker_t = std::conditional_t<linearized, elgen::runtime::state_transition<Model>, no_tracker>;
  constexpr bool with_parameters = linearized && parameter_code;
  using parameter_tracker_t =
      std::conditional_t<with_parameters, elgen::runtime::parameter_transition<Model>, no_tracker>;
  std::optional<tracker_t> tracker;
  std::optional<parameter_tracker_t> parameter_tracker;
  if constexpr (linearized) {
    if (request.sensitivity) tracker.emplace(request.options.integrator, request.options.t_end);
    if constexpr (with_parameters)
      if (!by_parameter.empty()) parameter_tracker.emplace(request.options.integrator, request.options.t_end);
  }

  run_summary summary;
  summary.energy_start = system.energy(request.options.t_start, y0);
  const std::size_t width = 1 + N + n_controls + 1 + model.n_outputs + 1;
  const std::size_t used = width - (sticks ? 0 : 1);
  std::vector<double> row(width + (request.sensitivity ? N * N : 0) + N * by_parameter.size());
  auto write_row = [&](double t, const typename system_t::vector& y, const elgen::runtime::sampled_controls<Model>& u,
                       double contact_force) {
    std::size_t k = 0;
    row[k++] = t;
    for (std::size_t i = 0; i < N; ++i) row[k++] = y[static_cast<Eigen::Index>(i)];
    for (std::size_t i = 0; i < n_controls; ++i) row[k++] = u[i];
    row[k++] = model.energy(t, y.data(), u.data(), system.p.data());
    summary.energy_end = row[k - 1];
    if (model.n_outputs > 0)
      model.outputs(t, y.data(), u.data(), system.p.data(), u.rate.data(), u.acceleration.data(), row.data() + k);
    row[width - 1] = contact_force;
    std::size_t c = used;
    if constexpr (linearized) {
      if (tracker) {  // after the other columns (contact_force moves down when the model has none)
        const auto phi = tracker->phi_at(t);
        const bool trusted = tracker->problem().empty();
        for (std::size_t i = 0; i < N; ++i)
          for (std::size_t j = 0; j < N; ++j)
            row[c++] = trusted ? phi(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j))
                               : std::numeric_limits<double>::quiet_NaN();
      }
      if constexpr (with_parameters)
        if (parameter_tracker) {
          const auto S = parameter_tracker->at(t);
          const bool trusted = parameter_tracker->problem().empty();
          for (std::size_t i = 0; i < N; ++i)
            for (const std::size_t j : by_parameter)
              row[c++] = trusted ? S(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j))
                                 : std::numeric_limits<double>::quiet_NaN();
        }
    }
    csv.row(row.data(), c);
    ++summary.rows;
    if (request.progress) request.progress(t);
  };
  auto sink = [&](double t, const typename system_t::vector& y, const elgen::runtime::sampled_controls<Model>& u,
                  double contact_force) {
    if (request.poincare.empty())
      write_row(t, y, u, contact_force);
    else
      summary.energy_end = model.energy(t, y.data(), u.data(), system.p.data());  // (the last sample's)
  };

  std::vector<std::string> state_names(state_columns);
  for (std::size_t i = 0; i < n_controls; ++i) state_names.emplace_back(model.control_names[i]);
  event_log_writer events(request, state_names);
  auto log = [&](const elgen::runtime::event_record<Model>& e) {
    ++summary.events;
    // A section row: the state just after the event; the contact force is not defined there.
    if (!request.poincare.empty() && e.label == request.poincare) {
      elgen::runtime::sampled_controls<Model> u;
      static_cast<typename system_t::controls&>(u) = e.u_after;
      u.rate = e.u_rate_after, u.acceleration = e.u_acceleration_after;
      write_row(e.time, e.y_after, u, std::numeric_limits<double>::quiet_NaN());
    }
    events.write(e, N, n_controls);
  };
  // Behind std::function: the driver is instantiated once per pair, shared with find_orbit's.
  const elgen::runtime::sample_function<Model> samples = sink;
  const elgen::runtime::event_function<Model> logged = log;
  elgen::runtime::run_observer<Model>* observer = nullptr;
  std::optional<std::conditional_t<with_parameters, elgen::runtime::observer_pair<Model>, no_tracker>> both;
  if constexpr (linearized) {
    if (tracker) observer = &*tracker;
    if constexpr (with_parameters) {
      if (parameter_tracker) observer = &*parameter_tracker;
      if (tracker && parameter_tracker) observer = &both.emplace(*tracker, *parameter_tracker);
    }
  }
  summary.result = elgen::runtime::simulate_pair<Model, Stages>(system, y0, request.options, samples, logged, observer);
  if constexpr (linearized) {
    if (tracker) summary.sensitivity_problem = tracker->problem();
    if constexpr (with_parameters)
      if (parameter_tracker && summary.sensitivity_problem.empty())
        summary.sensitivity_problem = parameter_tracker->problem();
  }
  csv.flush();
  events.flush();
  return summary;
}

// Which integration pairs an entry is compiled with: each pair's driver is a large part of a
// model's compile, so a model compiled at run time gets only the pair its run asks for.
enum class pairs { both, dopri5, dop853 };

// Called only for a pair the entry has (model_entry::runs).
template <class Model, bool linearized, pairs compiled, bool by_parameter>
run_summary run_model(const run_request& request) {
  const Model model{};
  if constexpr (compiled == pairs::dopri5) {
    return run_with<Model, elgen::runtime::dopri5_stages, linearized, by_parameter>(model, request);
  } else if constexpr (compiled == pairs::dop853) {
    return run_with<Model, elgen::runtime::dop853_stages, linearized, by_parameter>(model, request);
  } else {
    if (request.options.integration == elgen::runtime::method::dopri5)
      return run_with<Model, elgen::runtime::dopri5_stages, linearized, by_parameter>(model, request);
    return run_with<Model, elgen::runtime::dop853_stages, linearized, by_parameter>(model, request);
  }
}

// A run of a model given as data, with either pair: the runtime compiled once (erased_runs.cpp,
// part of elsim) for every model that fits its capacities (elgen::runtime::fits_erased_runtime).
run_summary run_erased(const elgen::runtime::erased_model& model, const run_request& request);

// The system and initial state of an orbit's or a branch's request.
template <class Model, class Request>
std::pair<elgen::runtime::lagrangian_system<Model>, typename elgen::runtime::lagrangian_system<Model>::vector>
system_and_start(const Request& request) {
  elgen::runtime::lagrangian_system<Model> system;
  for (std::size_t i = 0; i < Model::n_parameters; ++i) system.p[i] = request.parameters[i];
  for (std::size_t i = 0; i < Model::n_controls; ++i) system.u[i] = request.controls[i];
  typename elgen::runtime::lagrangian_system<Model>::vector y0;
  for (std::size_t i = 0; i < Model::n_state; ++i) y0[static_cast<Eigen::Index>(i)] = request.state[i];
  return {system, y0};
}

template <class Model>
elgen::runtime::orbit_result find_orbit(const orbit_request& request) {
  const auto [system, y0] = system_and_start<Model>(request);
  return elgen::runtime::find_periodic_orbit(system, request.t_start, y0, request.options);
}

template <class Model>
elgen::runtime::branch_result find_branch(const branch_request& request) {
  const auto [system, y0] = system_and_start<Model>(request);
  return elgen::runtime::continue_periodic_orbits(system, request.t_start, y0, request.options);
}

// The model's names, defaults and events; no run function (instantiates no integrator).
inline model_entry entry_info(const elgen::runtime::erased_model& m) {
  model_entry e;
  e.name = m.name;
  e.title = m.title;
  e.hash = m.model_hash;
  e.parameters.assign(m.parameter_names, m.parameter_names + m.n_parameters);
  e.coordinates.assign(m.coordinate_names, m.coordinate_names + m.n_coordinates);
  e.velocities.assign(m.velocity_names, m.velocity_names + m.n_coordinates);
  e.controls.assign(m.control_names, m.control_names + m.n_controls);
  e.outputs.assign(m.output_names, m.output_names + (m.n_outputs - m.n_constraints));
  for (std::size_t i = m.n_outputs - m.n_constraints; i < m.n_outputs; ++i) {
    constraint_info k{m.output_names[i], false};
    for (std::size_t j = 0; j < m.n_events; ++j)
      k.unilateral = k.unilateral || m.event_names[j] == std::string(elgen::runtime::slack_event_prefix) + k.name;
    e.constraints.push_back(k);
  }
  e.default_parameters.assign(m.default_parameters, m.default_parameters + m.n_parameters);
  e.default_state.assign(m.default_state, m.default_state + m.n_state);
  e.default_controls.assign(m.default_controls, m.default_controls + m.n_controls);
  e.autonomous = m.is_autonomous;
  for (std::size_t k = 0; k < m.n_events; ++k) {
    event_info ev;
    ev.name = m.event_names[k];
    ev.direction = m.event_directions[k];
    ev.condition = m.event_has_condition[k];
    if (m.event_has_set[k]) ev.effects.emplace_back(m.event_has_move[k] ? "move" : "set");
    if (m.event_has_impact[k]) ev.effects.emplace_back("impact");
    if (m.event_has_reset[k]) ev.effects.emplace_back("reset");
    if (m.event_terminal[k]) ev.effects.emplace_back("terminal");
    e.events.push_back(ev);
  }
  return e;
}

template <class Model>
model_entry make_entry_info() {
  return entry_info(elgen::runtime::erase_model<Model>());
}

// `linearized`: with --sensitivity and --periodic-orbit (else run refuses --sensitivity and
// orbit is null); only for a model generated with the linearization.
// `branches`: with --continue as well, `by_parameter`: with --sensitivity-to (model files compile
// each only when asked: seconds of compile each).
template <class Model, bool linearized = Model::has_linearization, pairs compiled = pairs::both,
          bool branches = linearized, bool by_parameter = linearized>
model_entry make_entry() {
  model_entry e = make_entry_info<Model>();
  e.run = &run_model < Model, linearized, compiled, linearized && by_parameter > ;
  e.by_parameter = linearized && by_parameter;
  e.runs_dopri5 = compiled != pairs::dop853;
  e.runs_dop853 = compiled != pairs::dopri5;
  if constexpr (linearized) e.orbit = &find_orbit<Model>;
  if constexpr (linearized && branches) e.branch = &find_branch<Model>;
  e.linearized = linearized;
  return e;
}

// A model given as data (its table stays valid for the rest of the program), run by the runtime
// compiled once; both pairs, no linearization. Only for a table that fits (fits_erased_runtime).
inline model_entry make_erased_entry(const elgen::runtime::erased_model* table) {
  model_entry e = entry_info(*table);
  e.run = [table](const run_request& request) { return run_erased(*table, request); };
  return e;
}

// Defined in the registry generated by CMake from models/*.toml.
const std::vector<model_entry>& shipped_models();

}  // namespace elsim

namespace elsim {

inline std::string json_text(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      char buffer[8];
      std::snprintf(buffer, sizeof buffer, "\\u%04x", c);
      out += buffer;
      continue;
    }
    out += c;
  }
  return out + "\"";
}

// The shortest text that reads back as v (0.03, not 0.029999999999999999).
inline std::string number_text(double v) {
  char buffer[64];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, r.ptr);
}

inline const char* direction_text(int d) { return d > 0 ? "rising" : d < 0 ? "falling" : "both"; }

// `elsim MODEL --describe`: what a user can set and what the model records.
inline std::string describe_text(const model_entry& m) {
  std::ostringstream o;
  o << m.name << ": " << m.title << "\n";
  o << "parameters (--param name=value):\n";
  for (std::size_t i = 0; i < m.parameters.size(); ++i)
    o << "  " << m.parameters[i] << " = " << number_text(m.default_parameters[i]) << "\n";
  const std::size_t n = m.coordinates.size();
  o << "coordinates (--initial name=value):\n";
  for (std::size_t i = 0; i < n; ++i)
    o << "  " << m.coordinates[i] << " = " << number_text(m.default_state[i]) << ", " << m.velocities[i] << " = "
      << number_text(m.default_state[n + i]) << "\n";
  o << "controls:" << (m.controls.empty() ? " none" : "") << "\n";
  for (std::size_t i = 0; i < m.controls.size(); ++i)
    o << "  " << m.controls[i] << " = " << number_text(m.default_controls[i]) << "\n";
  o << "events:" << (m.events.empty() ? " none" : "") << "\n";
  for (const auto& e : m.events) {
    o << "  " << e.name << " (" << direction_text(e.direction) << (e.condition ? ", with a condition" : "") << "): ";
    if (e.effects.empty()) o << "observer";
    for (std::size_t i = 0; i < e.effects.size(); ++i) o << (i ? ", " : "") << e.effects[i];
    o << "\n";
  }
  o << "outputs:" << (m.outputs.empty() ? " none" : "") << "\n";
  for (const auto& x : m.outputs) o << "  " << x << "\n";
  o << "constraints (a force each, a trajectory column):" << (m.constraints.empty() ? " none" : "") << "\n";
  for (const auto& k : m.constraints)
    o << "  " << k.name
      << (k.unilateral ? " (a rope: the run ends with outcome slack where it goes slack, event slack:" + k.name + ")"
                       : " (a rod: it may push)")
      << "\n";
  o << "model file hash: " << m.hash << "\n";
  return o.str();
}

// {"q": 0.1, "q_dot": 2} of a state in the model's order.
inline std::string state_json(const model_entry& m, const std::vector<double>& state) {
  std::ostringstream o;
  const std::size_t n = m.coordinates.size();
  o << "{";
  for (std::size_t i = 0; i < 2 * n; ++i)
    o << (i ? ", " : "") << json_text(i < n ? m.coordinates[i] : m.velocities[i - n]) << ": " << number_text(state[i]);
  o << "}";
  return o.str();
}

// [[re, im], ...]
inline std::string multipliers_json(const std::vector<std::complex<double>>& mu) {
  std::ostringstream o;
  o << "[";
  for (std::size_t i = 0; i < mu.size(); ++i)
    o << (i ? ", " : "") << "[" << number_text(mu[i].real()) << ", " << number_text(mu[i].imag()) << "]";
  o << "]";
  return o.str();
}

// `elsim --periodic-orbit`'s answer (one JSON object).
inline std::string orbit_json(const model_entry& m, const std::string& event, std::size_t returns,
                              const elgen::runtime::orbit_result& r) {
  std::ostringstream o;
  o << "{\"event\": " << json_text(event) << ", \"returns\": " << returns << ", \"period\": " << number_text(r.period)
    << ", \"t_section\": " << number_text(r.t_section) << ", \"state\": " << state_json(m, r.state)
    << ", \"multipliers\": " << multipliers_json(r.multipliers) << ", \"eigenvectors\": [";
  for (std::size_t k = 0; k < r.eigenvectors.size(); ++k) {
    o << (k ? ", " : "") << "{";
    const std::size_t n = m.coordinates.size();
    for (std::size_t i = 0; i < r.eigenvectors[k].size(); ++i) {
      const std::string name = i < n ? m.coordinates[i] : i < 2 * n ? m.velocities[i - n] : "t";
      o << (i ? ", " : "") << json_text(name) << ": [" << number_text(r.eigenvectors[k][i].real()) << ", "
        << number_text(r.eigenvectors[k][i].imag()) << "]";
    }
    o << "}";
  }
  o << "], \"residual\": " << number_text(r.residual) << ", \"stable\": " << (r.stable ? "true" : "false")
    << ", \"stability\": " << json_text(r.stability) << ", \"iterations\": " << r.iterations << "}\n";
  return o.str();
}

inline std::string describe_json(const model_entry& m) {
  std::ostringstream o;
  auto names = [&](const std::vector<std::string>& v) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + json_text(v[i]);
    return s + "]";
  };
  o << "{\"name\": " << json_text(m.name) << ", \"title\": " << json_text(m.title)
    << ", \"hash\": " << json_text(m.hash) << ",\n \"parameters\": {";
  for (std::size_t i = 0; i < m.parameters.size(); ++i)
    o << (i ? ", " : "") << json_text(m.parameters[i]) << ": " << number_text(m.default_parameters[i]);
  const std::size_t n = m.coordinates.size();
  o << "},\n \"coordinates\": [";
  for (std::size_t i = 0; i < n; ++i)
    o << (i ? ", " : "") << "{\"name\": " << json_text(m.coordinates[i])
      << ", \"initial\": " << number_text(m.default_state[i]) << ", \"velocity\": " << json_text(m.velocities[i])
      << ", \"initial_velocity\": " << number_text(m.default_state[n + i]) << "}";
  o << "],\n \"controls\": {";
  for (std::size_t i = 0; i < m.controls.size(); ++i)
    o << (i ? ", " : "") << json_text(m.controls[i]) << ": " << number_text(m.default_controls[i]);
  o << "},\n \"events\": [";
  for (std::size_t k = 0; k < m.events.size(); ++k) {
    const auto& e = m.events[k];
    o << (k ? ", " : "") << "{\"name\": " << json_text(e.name)
      << ", \"direction\": " << json_text(direction_text(e.direction))
      << ", \"condition\": " << (e.condition ? "true" : "false") << ", \"effects\": " << names(e.effects) << "}";
  }
  o << "],\n \"outputs\": " << names(m.outputs) << ",\n \"constraints\": [";
  for (std::size_t k = 0; k < m.constraints.size(); ++k)
    o << (k ? ", " : "") << "{\"name\": " << json_text(m.constraints[k].name)
      << ", \"unilateral\": " << (m.constraints[k].unilateral ? "true" : "false") << "}";
  o << "]}\n";
  return o.str();
}

}  // namespace elsim
