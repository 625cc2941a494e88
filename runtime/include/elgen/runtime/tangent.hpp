#pragma once
// Linearization of a hybrid run: the state transition matrix Phi(t) = dy(t)/dy(t_start) along
// the run, and at each event the derivative of the section map (for Poincare maps and periodic
// orbits).
//
//   between events:  Phi' = A Phi, A = dF/dy = [[0, I], [M^-1 dr/dq, M^-1 dr/dq_dot]] from the
//                    generated residual Jacobian (r = f - M a at a = q_ddot)
//   at an event:     Phi+ = S Phi-, with the saltation matrix of the jump y+ = R(t, y-) on the
//                    guard g(t, y) = 0 (Aizerman–Gantmacher; di Bernardo et al., Piecewise-smooth
//                    Dynamical Systems, 2008, section 2.5):
//                      S = R_y + (F+ - R_y F- - R_t) g_y / (dg/dt)
//                    with F-, F+ the vector fields before and after and dg/dt along F-.
//   on a section:    the state just after the event as a function of the start, the event's time
//                    left free: D = Phi+ + F+ dtau, dtau = -g_y Phi- / (dg/dt).
//
// For a model with explicit time the state is extended by theta = t (theta' = 1), so that the
// same formulas give the derivatives with respect to the start time as well; Phi is then
// (2n + 1) x (2n + 1) with theta last.
//
// R's derivatives are those of the runtime's own jump (apply_jump: set with the configuration
// jump and continuous momenta, impact, reset), taken by central differences extrapolated to
// fourth order (Richardson); g_y is the generated guard Jacobian. What the linearization does not
// follow (a grazing touch, accumulating impacts and contact, a finite-time move, controls set from
// the state, two state-changing events at one time) is reported in `problem()`; the matrices are
// then not the run's derivative.

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "elgen/runtime/events/jump.hpp"
#include "elgen/runtime/integrator.hpp"
#include "elgen/runtime/simulation.hpp"
#include "elgen/runtime/system.hpp"

namespace elgen::runtime {

// The linearization's Jacobians are generated only where asked: `elgen generate --linearization`,
// elgen_add_model(<target> MODEL <file> LINEARIZATION).
#define ELGEN_REQUIRE_LINEARIZATION(Model)                                                     \
  static_assert(Model::has_linearization,                                                      \
                "this model was generated without the linearization: generate it with `elgen " \
                "generate --linearization` (CMake: elgen_add_model(... LINEARIZATION))")

// The extended state's size: 2n, plus theta = t for models with explicit time.
template <class Model>
constexpr int tangent_dimension = static_cast<int>(Model::n_state) + (Model::is_autonomous ? 0 : 1);

template <class Model>
using tangent_matrix = Eigen::Matrix<double, tangent_dimension<Model>, tangent_dimension<Model>>;
template <class Model>
using tangent_vector = Eigen::Matrix<double, tangent_dimension<Model>, 1>;

// ---- the vector field and its Jacobian ------------------------------------------------------

// F(t, y) of the extended state (theta' = 1 last for models with explicit time) in s's mode.
template <class Model>
tangent_vector<Model> extended_field(const lagrangian_system<Model>& s, double t,
                                     const typename lagrangian_system<Model>::vector& y) {
  constexpr int N = static_cast<int>(Model::n_state);
  typename lagrangian_system<Model>::vector f;
  s(t, y, f);
  tangent_vector<Model> F;
  F.template head<N>() = f;
  if constexpr (!Model::is_autonomous) F[N] = 1.0;
  return F;
}

// A = dF/dX of the extended state at (t, y) with dydt = F(t, y), in s's mode (not in contact):
// [[0, I, 0], [M^-1 dr/dq, M^-1 dr/dq_dot, M^-1 dr/dt], [0, 0, 0]]. `also` (when given) is
// called with M's solver and the controls there, for other derivatives that need them
// (parameter_sensitivity.hpp), so that M is factorized once.
template <class Model, class Also = std::nullptr_t>
tangent_matrix<Model> field_jacobian(const lagrangian_system<Model>& s, double t,
                                     const typename lagrangian_system<Model>::vector& y,
                                     const typename lagrangian_system<Model>::vector& dydt,
                                     const Also& also = nullptr) {
  ELGEN_REQUIRE_LINEARIZATION(Model);
  constexpr int n = static_cast<int>(Model::n_coordinates);
  constexpr int N = static_cast<int>(Model::n_state);
  typename lagrangian_system<Model>::controls u{}, rate{}, acceleration{};
  s.controls_at(t, u, rate, acceleration);
  Eigen::Matrix<double, n, N, (N > 1 ? Eigen::RowMajor : Eigen::ColMajor)> J;
  Model::residual_jacobian(t, y.data(), u.data(), s.p.data(), dydt.data(), rate.data(), acceleration.data(), J.data());
  Eigen::Matrix<double, n, n> M;
  Model::mass_matrix(t, y.data(), u.data(), s.p.data(), M.data());
  const spd_solver<n> solver(M);
  tangent_matrix<Model> A = tangent_matrix<Model>::Zero();
  A.template block<n, n>(0, n).setIdentity();
  for (int j = 0; j < N; ++j) A.template block<n, 1>(n, j) = solver.solve(J.col(j));
  if constexpr (!Model::is_autonomous) {
    Eigen::Matrix<double, n, 1> rt;
    Model::residual_time_derivative(t, y.data(), u.data(), s.p.data(), dydt.data(), rate.data(), acceleration.data(),
                                    rt.data());
    A.template block<n, 1>(n, N) = solver.solve(rt);
  }
  if constexpr (!std::is_same_v<Also, std::nullptr_t>) also(solver, u, rate, acceleration);
  return A;
}

// The variational system: the state and Phi (column-major) together, in one mode.
template <class Model>
struct variational_system {
  static constexpr int N = static_cast<int>(Model::n_state);
  static constexpr int D = tangent_dimension<Model>;
  static constexpr int dimension = N + D * D;
  using vector = Eigen::Matrix<double, dimension, 1>;
  lagrangian_system<Model> s;

  void operator()(double t, const vector& x, vector& dxdt) const {
    const typename lagrangian_system<Model>::vector y = x.template head<N>();
    typename lagrangian_system<Model>::vector f;
    s(t, y, f);
    dxdt.template head<N>() = f;
    const tangent_matrix<Model> A = field_jacobian(s, t, y, f);
    Eigen::Map<const tangent_matrix<Model>> Phi(x.data() + N);
    Eigen::Map<tangent_matrix<Model>> dPhi(dxdt.data() + N);
    dPhi.noalias() = A * Phi;
  }
};

// ---- the jump ---------------------------------------------------------------------------------

// dg_k/dX of the extended state at (t, y) (the guard's explicit t-derivative last): from the
// generated guard Jacobian and the guard's rate along `field` (dg/dt = g_y F + g_t).
template <class Model>
Eigen::Matrix<double, 1, tangent_dimension<Model>> guard_gradient_extended(
    const lagrangian_system<Model>& s, std::size_t k, double t, const typename lagrangian_system<Model>::vector& y,
    const tangent_vector<Model>& field, double& rate) {
  ELGEN_REQUIRE_LINEARIZATION(Model);
  constexpr int N = static_cast<int>(Model::n_state);
  constexpr std::size_t K = Model::n_events;
  Eigen::Matrix<double, 1, tangent_dimension<Model>> g = Eigen::Matrix<double, 1, tangent_dimension<Model>>::Zero();
  rate = 0;
  if constexpr (K > 0) {  // (instantiated without guards too, never called there)
    typename lagrangian_system<Model>::controls u{}, ud{}, udd{}, uddd{};
    s.controls_at(t, u, ud, udd, &uddd);
    Eigen::Matrix<double, static_cast<int>(K), N, Eigen::RowMajor> Gy;
    Model::guard_jacobian(t, y.data(), u.data(), s.p.data(), Gy.data());
    std::array<double, K> rates{};
    const typename lagrangian_system<Model>::vector f = field.template head<N>();
    Model::guard_rates(t, y.data(), u.data(), s.p.data(), f.data(), ud.data(), udd.data(), uddd.data(), rates.data());
    rate = rates[k];
    g.template head<N>() = Gy.row(static_cast<Eigen::Index>(k));
    if constexpr (!Model::is_autonomous) g[N] = rate - Gy.row(static_cast<Eigen::Index>(k)).dot(f);
  }
  return g;
}

// The jump of event k and its derivative with respect to the extended pre-event state.
template <class Model>
struct jump_derivative {
  tangent_matrix<Model> R;  // dR/dX (R_t in the theta column; theta+ = theta)
  bool controls_depend_on_state = false;
  bool changed_side = false;  // a perturbed state was not an approach (the jump is not smooth there)
};

// d/dx of a vector function by central differences at h and h/2 extrapolated to fourth order.
template <class Function>
auto extrapolated_difference(const Function& f, double h) {
  const auto d1 = ((f(h) - f(-h)) / (2 * h)).eval();
  const auto d2 = ((f(h / 2) - f(-h / 2)) / h).eval();
  return ((4 * d2 - d1) / 3).eval();
}

template <class Model>
jump_derivative<Model> jump_jacobian(const lagrangian_system<Model>& before, std::size_t k, double t, int from,
                                     const typename lagrangian_system<Model>::vector& y) {
  constexpr int N = static_cast<int>(Model::n_state);
  using vector = typename lagrangian_system<Model>::vector;
  jump_derivative<Model> out;
  out.R.setIdentity();
  if (Model::event_is_observer[k]) return out;
  typename lagrangian_system<Model>::controls u{}, ud{}, udd{};
  before.controls_at(t, u, ud, udd);
  const jump_result<Model> nominal = apply_jump<Model>(before, k, t, y, u, from);
  auto jump_at = [&](double te, const vector& x) {
    const jump_result<Model> j = apply_jump<Model>(before, k, te, x, u, from);
    if (j.u_after != nominal.u_after) out.controls_depend_on_state = true;
    if (j.not_approaching != nominal.not_approaching) out.changed_side = true;
    return j.after;
  };
  for (int j = 0; j < N; ++j) {
    const double h = 1e-4 * std::max(1.0, std::abs(y[j]));
    out.R.template block<N, 1>(0, j) = extrapolated_difference(
        [&](double d) {
          vector x = y;
          x[j] += d;
          return jump_at(t, x);
        },
        h);
  }
  if constexpr (!Model::is_autonomous) {
    const double h = 1e-4 * std::max(1.0, std::abs(t));
    out.R.template block<N, 1>(0, N) = extrapolated_difference([&](double d) { return jump_at(t + d, y); }, h);
  }
  return out;
}

// What a linearization needs of event k at t (the state y_before in the mode `before`, y_after
// in `after`): the fields on both sides, the guard's gradient and rate, the jump's derivative,
// and what it does not follow there (empty: all of it; `last_jump_time` notes simultaneous
// state-changing events).
template <class Model>
struct event_linearization {
  tangent_vector<Model> F_before, F_after;
  Eigen::Matrix<double, 1, tangent_dimension<Model>> g;
  double rate = 0;
  jump_derivative<Model> R;
  std::string problem;
  // F+ - R_X F-: how the state after the event moves with the event's time.
  tangent_vector<Model> kick() const { return F_after - R.R * F_before; }
  tangent_matrix<Model> saltation() const { return R.R + kick() * g / rate; }
};

template <class Model>
event_linearization<Model> linearize_event(const lagrangian_system<Model>& before, std::size_t k, double t, int from,
                                           const typename lagrangian_system<Model>::vector& y_before,
                                           const lagrangian_system<Model>& after,
                                           const typename lagrangian_system<Model>::vector& y_after,
                                           double& last_jump_time) {
  event_linearization<Model> e;
  e.F_before = extended_field(before, t, y_before);
  e.F_after = extended_field(after, t, y_after);
  e.g = guard_gradient_extended(before, k, t, y_before, e.F_before, e.rate);
  e.R = jump_jacobian<Model>(before, k, t, from, y_before);
  if (e.R.controls_depend_on_state)
    e.problem = std::string("event '") + Model::event_names[k] + "' sets controls from the state";
  else if (e.R.changed_side)
    e.problem = std::string("event '") + Model::event_names[k] + "' fired at a grazing approach";
  if (!Model::event_is_observer[k]) {
    if (t == last_jump_time && e.problem.empty())
      e.problem = "two state-changing events at the same time (the flow is not differentiable there)";
    last_jump_time = t;
  }
  return e;
}

// ---- following a run ----------------------------------------------------------------------------

// One firing of an event as the linearization saw it.
template <class Model>
struct tangent_event {
  std::size_t event = 0;
  double time = 0;
  typename lagrangian_system<Model>::vector y_after;
  typename lagrangian_system<Model>::controls controls_after{};
  tangent_matrix<Model> phi_after;  // Phi just after the jump
  tangent_matrix<Model> section;    // D: the post-event state on the section, its time free
};

// Follows a run (as its run_observer): integrates the variational equations beside it, applies
// the saltation matrix at every event, and gives Phi at any time reached so far.
template <class Model, template <class> class Stages = dop853_stages>
class state_transition final : public run_observer<Model> {
  ELGEN_REQUIRE_LINEARIZATION(Model);

 public:
  using system_t = lagrangian_system<Model>;
  using vector = typename system_t::vector;
  using matrix = tangent_matrix<Model>;
  static constexpr int N = static_cast<int>(Model::n_state);
  static constexpr int D = tangent_dimension<Model>;

  // `stop_after`: end the run at the stop_after-th firing of event `section_event` (0: never).
  state_transition(const integrator_options& o, double t_end, std::size_t section_event = 0, std::size_t stop_after = 0)
      : t_end_(t_end), ode_(field_, o), section_event_(section_event), stop_after_(stop_after) {}

  void restarted(double t, const vector& y, const system_t& s) override;
  bool jumped(std::size_t k, double t, int from, const system_t& before, const vector& y_before, const system_t& after,
              const vector& y_after) override;
  void not_differentiable(double t, const std::string& why) override { note(t, why); }

  // Phi at t, between the last restart and the furthest point integrated (t only increases).
  matrix phi_at(double t);

  const std::vector<tangent_event<Model>>& events() const { return events_; }
  // Empty when the matrices are the run's derivative; else the first thing they do not follow.
  const std::string& problem() const { return problem_; }

 private:
  void note(double t, const std::string& why);
  void start(double t, const vector& y, const system_t& s, const matrix& phi);

  double t_end_;
  variational_system<Model> field_;
  integrator<variational_system<Model>, Stages> ode_;
  std::size_t section_event_, stop_after_, firings_ = 0;
  bool started_ = false;
  double t0_ = 0, last_jump_time_ = std::numeric_limits<double>::quiet_NaN();
  matrix phi0_ = matrix::Identity();
  std::vector<tangent_event<Model>> events_;
  std::string problem_;
};

// The members compiled where the state transition is instantiated (not inline: a unit that only
// declares the model's (ELGEN_DECLARE_LINEARIZED_RUNS) compiles none of them).
template <class Model, template <class> class Stages>
void state_transition<Model, Stages>::restarted(double t, const vector& y, const system_t& s) {
  const matrix phi = started_ ? phi_at(t) : matrix::Identity();
  if (s.move.active) note(t, "a finite-time control move (its dependence on the start time is not followed)");
  if (s.contact.active()) note(t, "a persistent contact");
  start(t, y, s, phi);
}

template <class Model, template <class> class Stages>
bool state_transition<Model, Stages>::jumped(std::size_t k, double t, int from, const system_t& before,
                                             const vector& y_before, const system_t& after, const vector& y_after) {
  const matrix phi_before = phi_at(t);
  const event_linearization<Model> L = linearize_event(before, k, t, from, y_before, after, y_after, last_jump_time_);
  if (!L.problem.empty()) note(t, L.problem);
  const matrix S = L.saltation();
  tangent_event<Model> e;
  e.event = k;
  e.time = t;
  e.y_after = y_after;
  e.controls_after = after.u;
  e.phi_after = S * phi_before;
  e.section = e.phi_after - L.F_after * (L.g * phi_before) / L.rate;
  start(t, y_after, after, e.phi_after);
  const bool go_on = !(stop_after_ > 0 && k == section_event_ && ++firings_ >= stop_after_);
  events_.push_back(std::move(e));
  return go_on;
}

template <class Model, template <class> class Stages>
typename state_transition<Model, Stages>::matrix state_transition<Model, Stages>::phi_at(double t) {
  if (t == t0_) return phi0_;
  while (ode_.t() < t) {
    const step_status st = ode_.step();
    if (st != step_status::accepted) {
      note(ode_.t(), "the variational equations' integration failed");
      break;
    }
  }
  typename variational_system<Model>::vector x;
  ode_.dense(std::min(t, ode_.t()), x);
  return Eigen::Map<const matrix>(x.data() + N);
}

template <class Model, template <class> class Stages>
void state_transition<Model, Stages>::note(double t, const std::string& why) {
  if (!problem_.empty()) return;
  std::ostringstream m;
  m.precision(17);
  m << why << " at t = " << t;
  problem_ = m.str();
}

template <class Model, template <class> class Stages>
void state_transition<Model, Stages>::start(double t, const vector& y, const system_t& s, const matrix& phi) {
  field_.s = s;
  typename variational_system<Model>::vector x;
  x.template head<N>() = y;
  Eigen::Map<matrix>(x.data() + N) = phi;
  t0_ = t;
  phi0_ = phi;
  if (!started_)
    ode_.start(t, x, t_end_);
  else
    ode_.restart(t, x, ode_.next_step_size(), t_end_);
  started_ = true;
}

}  // namespace elgen::runtime
