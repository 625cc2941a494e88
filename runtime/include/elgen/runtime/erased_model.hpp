#pragma once
// A generated model as data: its sizes, names and event facts, and its functions as pointers,
// under the names of the generated header's static members. The runtime reads a model only
// through those names (system.hpp), so lagrangian_system<erased_model> and the hybrid driver for
// it are compiled once (into elsim) and run any model whose sizes fit the capacities below: a
// model compiled at run time (elsim PATH.toml) then compiles only its own functions, in a
// fraction of a second, instead of the runtime's templates for its sizes.
//
// The run is the same computation as the built-in model's (the same generated functions, the
// same operations in the same order), only with sizes known at run time: the same bits.

#include <cstddef>

namespace elgen::runtime {

// What the runtime compiled for erased_model holds (no allocation): a larger model is compiled
// for its own sizes instead.
inline constexpr int erased_max_coordinates = 16;
inline constexpr std::size_t erased_max_controls = 8, erased_max_events = 16, erased_max_parameters = 64;

struct erased_model {
  static constexpr bool runtime_sizes = true;
  // This struct's size where the table was made: a table from code compiled against other
  // runtime headers is not read (fits_erased_runtime).
  std::size_t layout = sizeof(erased_model);

  const char* name = "";
  const char* title = "";
  const char* model_hash = "";
  std::size_t n_coordinates = 0, n_state = 0, n_controls = 0, n_parameters = 0, n_outputs = 0, n_events = 0;
  std::size_t n_constraints = 0;  // the last n_constraints outputs are constraint forces
  bool has_accelerations = false, is_autonomous = true, has_linearization = false;
  bool guard_rates_read_accelerations = true;

  const char* const* coordinate_names = nullptr;
  const char* const* velocity_names = nullptr;
  const char* const* control_names = nullptr;
  const char* const* parameter_names = nullptr;
  const char* const* output_names = nullptr;
  const double* default_parameters = nullptr;
  const double* default_state = nullptr;
  const double* default_controls = nullptr;

  const char* const* event_names = nullptr;
  const int* event_directions = nullptr;
  const bool* event_terminal = nullptr;
  const bool* event_has_condition = nullptr;
  const bool* event_has_set = nullptr;
  const bool* event_has_impact = nullptr;
  const bool* event_has_reset = nullptr;
  const bool* event_configuration_jumps = nullptr;
  const bool* event_configuration_closed_form = nullptr;
  const bool* event_is_observer = nullptr;
  const bool* event_has_move = nullptr;
  const bool* event_guard_moves = nullptr;
  const bool* event_can_stick = nullptr;

  // (t, y, u, p, out...): the generated functions' own signatures.
  using values_fn = void (*)(double, const double*, const double*, const double*, double*);
  using scalar_fn = double (*)(double, const double*, const double*, const double*);
  // (t, y, u, p, u_dot, u_ddot, out): of the state and the controls' rates.
  using moving_values_fn = void (*)(double, const double*, const double*, const double*, const double*, const double*,
                                    double*);
  // (t, y, u, p, dydt, u_dot, u_ddot, u_dddot, out).
  using rates_fn = void (*)(double, const double*, const double*, const double*, const double*, const double*,
                            const double*, const double*, double*);
  using event_values_fn = void (*)(std::size_t, double, const double*, const double*, const double*, double*);
  using event_scalar_fn = double (*)(std::size_t, double, const double*, const double*, const double*);

  values_fn mass_matrix = nullptr;
  void (*mass_matrix_and_forcing)(double, const double*, const double*, const double*, double*, double*) = nullptr;
  void (*forcing_moving)(double, const double*, const double*, const double*, const double*, const double*,
                         double*) = nullptr;
  values_fn accelerations = nullptr;  // null unless has_accelerations
  values_fn momenta = nullptr;
  scalar_fn energy = nullptr;
  moving_values_fn outputs = nullptr;
  moving_values_fn guards = nullptr;
  rates_fn guard_rates = nullptr;
  moving_values_fn guard_scales = nullptr;
  values_fn control_coupling = nullptr;
  bool (*event_condition)(std::size_t, double, const double*, const double*, const double*) = nullptr;
  event_values_fn event_controls = nullptr;
  event_values_fn event_configuration = nullptr;
  event_values_fn guard_gradient = nullptr;
  event_scalar_fn event_restitution = nullptr;
  double (*guard_curvature)(std::size_t, double, const double*, const double*, const double*, const double*,
                            const double*) = nullptr;  // (k, t, y, u, p, u_dot, u_ddot)
  event_values_fn event_reset = nullptr;
  event_scalar_fn event_move_duration = nullptr;
};

// Whether the table was made by code of this layout of erased_model.
inline bool same_erased_layout(const erased_model& m) { return m.layout == sizeof(erased_model); }

// Whether the runtime compiled for erased_model can hold the model.
inline bool fits_erased_runtime(const erased_model& m) {
  return same_erased_layout(m) && m.n_coordinates >= 1 &&
         m.n_coordinates <= static_cast<std::size_t>(erased_max_coordinates) && m.n_state == 2 * m.n_coordinates &&
         m.n_controls <= erased_max_controls && m.n_events <= erased_max_events &&
         m.n_parameters <= erased_max_parameters;
}

// The generated model Model as data (its arrays are static: the pointers stay valid).
template <class Model>
erased_model erase_model() {
  erased_model m;
  m.name = Model::name;
  m.title = Model::title;
  m.model_hash = Model::model_hash;
  m.n_coordinates = Model::n_coordinates;
  m.n_state = Model::n_state;
  m.n_controls = Model::n_controls;
  m.n_parameters = Model::n_parameters;
  m.n_outputs = Model::n_outputs;
  m.n_constraints = Model::n_constraints;
  m.n_events = Model::n_events;
  m.has_accelerations = Model::has_accelerations;
  m.is_autonomous = Model::is_autonomous;
  m.has_linearization = Model::has_linearization;
  m.coordinate_names = Model::coordinate_names.data();
  m.velocity_names = Model::velocity_names.data();
  m.control_names = Model::control_names.data();
  m.parameter_names = Model::parameter_names.data();
  m.output_names = Model::output_names.data();
  m.default_parameters = Model::default_parameters.data();
  m.default_state = Model::default_state.data();
  m.default_controls = Model::default_controls.data();
  m.event_names = Model::event_names.data();
  m.event_directions = Model::event_directions.data();
  m.event_terminal = Model::event_terminal.data();
  m.event_has_condition = Model::event_has_condition.data();
  m.event_has_set = Model::event_has_set.data();
  m.event_has_impact = Model::event_has_impact.data();
  m.event_has_reset = Model::event_has_reset.data();
  m.event_configuration_jumps = Model::event_configuration_jumps.data();
  m.event_configuration_closed_form = Model::event_configuration_closed_form.data();
  m.event_is_observer = Model::event_is_observer.data();
  m.event_has_move = Model::event_has_move.data();
  m.event_guard_moves = Model::event_guard_moves.data();
  m.event_can_stick = Model::event_can_stick.data();
  m.guard_rates_read_accelerations = Model::guard_rates_read_accelerations;
  m.mass_matrix = &Model::mass_matrix;
  m.mass_matrix_and_forcing = &Model::mass_matrix_and_forcing;
  m.forcing_moving = &Model::forcing_moving;
  if constexpr (Model::has_accelerations) m.accelerations = &Model::accelerations;
  m.momenta = &Model::momenta;
  m.energy = &Model::energy;
  m.outputs = &Model::outputs;
  m.guards = &Model::guards;
  m.guard_rates = &Model::guard_rates;
  m.guard_scales = &Model::guard_scales;
  m.control_coupling = &Model::control_coupling;
  m.event_condition = &Model::event_condition;
  m.event_controls = &Model::event_controls;
  m.event_configuration = &Model::event_configuration;
  m.guard_gradient = &Model::guard_gradient;
  m.event_restitution = &Model::event_restitution;
  m.guard_curvature = &Model::guard_curvature;
  m.event_reset = &Model::event_reset;
  m.event_move_duration = &Model::event_move_duration;
  return m;
}

}  // namespace elgen::runtime
