#pragma once
// Parameter sensitivities of a hybrid run: S(t) = dX(t)/dp for every parameter p of the model,
// X the extended state of tangent.hpp (theta = t last for a model with explicit time; its row
// stays 0: the time does not depend on p).
//
//   between events:  S' = A S + B, A as for Phi and B = dF/dp = [[0], [M^-1 dr/dp], [0]] from the
//                    generated residual_parameter_jacobian (r = f - M a at a = q_ddot)
//   at an event:     the event's time moves, dtau/dp = -(g_X S- + g_p) / (dg/dt), and
//                      S+ = Sal S- + R_p + (F+ - R_X F-) g_p / (dg/dt)
//                    with Sal the saltation matrix of tangent.hpp, R_p the jump's derivative in
//                    the parameters (the runtime's own jump, central differences extrapolated to
//                    fourth order, as R_X) and g_p the guard's (the same differences of the
//                    generated guards).
//
// What it does not follow is what the state transition does not follow (a grazing touch, a
// persistent contact, a finite-time move, controls set from the state, two state-changing events
// at one time): `problem()` says so, and the columns are then not the run's derivative.

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstddef>
#include <string>

#include "elgen/runtime/tangent.hpp"

namespace elgen::runtime {

template <class Model>
using parameter_matrix = Eigen::Matrix<double, tangent_dimension<Model>, static_cast<int>(Model::n_parameters)>;

// B = dF/dp of the extended state at (t, y) with dydt = F(t, y), in s's mode (not in contact),
// with the mass matrix's `solver` and the controls (u, rate, acceleration) there.
template <class Model, class Solver, class Controls>
parameter_matrix<Model> parameter_field(const lagrangian_system<Model>& s, double t,
                                        const typename lagrangian_system<Model>::vector& y,
                                        const typename lagrangian_system<Model>::vector& dydt, const Solver& solver,
                                        const Controls& u, const Controls& rate, const Controls& acceleration) {
  ELGEN_REQUIRE_LINEARIZATION(Model);
  constexpr int n = static_cast<int>(Model::n_coordinates);
  constexpr int P = static_cast<int>(Model::n_parameters);
  parameter_matrix<Model> B = parameter_matrix<Model>::Zero();
  if constexpr (P > 0) {
    Eigen::Matrix<double, n, P, (P > 1 ? Eigen::RowMajor : Eigen::ColMajor)> Jp;
    Model::residual_parameter_jacobian(t, y.data(), u.data(), s.p.data(), dydt.data(), rate.data(), acceleration.data(),
                                       Jp.data());
    for (int j = 0; j < P; ++j) B.template block<n, 1>(n, j) = solver.solve(Jp.col(j));
  }
  return B;
}

// The variational system of the parameters: the state and S (column-major) together, in one mode.
template <class Model>
struct parameter_variational_system {
  static constexpr int N = static_cast<int>(Model::n_state);
  static constexpr int D = tangent_dimension<Model>;
  static constexpr int dimension = N + D * static_cast<int>(Model::n_parameters);
  using vector = Eigen::Matrix<double, dimension, 1>;
  lagrangian_system<Model> s;

  void operator()(double t, const vector& x, vector& dxdt) const {
    const typename lagrangian_system<Model>::vector y = x.template head<N>();
    typename lagrangian_system<Model>::vector f;
    s(t, y, f);
    dxdt.template head<N>() = f;
    Eigen::Map<const parameter_matrix<Model>> S(x.data() + N);
    Eigen::Map<parameter_matrix<Model>> dS(dxdt.data() + N);
    parameter_matrix<Model> B;
    const tangent_matrix<Model> A =
        field_jacobian(s, t, y, f, [&](const auto& solver, const auto& u, const auto& rate, const auto& acceleration) {
          B = parameter_field(s, t, y, f, solver, u, rate, acceleration);
        });
    dS.noalias() = A * S;
    dS += B;
  }
};

// The jump's and the guard's derivatives in the parameters at event k (y the state before it).
template <class Model>
struct parameter_jump_derivative {
  parameter_matrix<Model> R_p = parameter_matrix<Model>::Zero();
  Eigen::Matrix<double, 1, static_cast<int>(Model::n_parameters)> g_p =
      Eigen::Matrix<double, 1, static_cast<int>(Model::n_parameters)>::Zero();
};

template <class Model>
parameter_jump_derivative<Model> parameter_jump_jacobian(const lagrangian_system<Model>& before, std::size_t k,
                                                         double t, int from,
                                                         const typename lagrangian_system<Model>::vector& y) {
  constexpr int N = static_cast<int>(Model::n_state);
  constexpr std::size_t K = Model::n_events;
  parameter_jump_derivative<Model> out;
  if constexpr (K > 0) {
    typename lagrangian_system<Model>::controls u{}, ud{}, udd{};
    before.controls_at(t, u, ud, udd);
    for (std::size_t j = 0; j < Model::n_parameters; ++j) {
      const double h = 1e-4 * std::max(1.0, std::abs(before.p[j]));
      const auto jc = static_cast<Eigen::Index>(j);
      out.g_p(0, jc) = extrapolated_difference(
          [&](double d) {
            auto p = before.p;
            p[j] += d;
            std::array<double, K> g{};
            Model::guards(t, y.data(), u.data(), p.data(), ud.data(), udd.data(), g.data());
            return Eigen::Matrix<double, 1, 1>(g[k]);
          },
          h)(0, 0);
      if (Model::event_is_observer[k]) continue;
      out.R_p.template block<N, 1>(0, jc) = extrapolated_difference(
          [&](double d) {
            lagrangian_system<Model> s = before;
            s.p[j] += d;
            return apply_jump<Model>(s, k, t, y, u, from).after;
          },
          h);
    }
  }
  return out;
}

// Follows a run (as its run_observer) with S beside it, as state_transition follows Phi.
template <class Model, template <class> class Stages = dop853_stages>
class parameter_transition final : public run_observer<Model> {
  ELGEN_REQUIRE_LINEARIZATION(Model);

 public:
  using system_t = lagrangian_system<Model>;
  using vector = typename system_t::vector;
  using matrix = parameter_matrix<Model>;
  static constexpr int N = static_cast<int>(Model::n_state);
  static constexpr int D = tangent_dimension<Model>;

  parameter_transition(const integrator_options& o, double t_end) : t_end_(t_end), ode_(field_, o) {}

  void restarted(double t, const vector& y, const system_t& s) override {
    const matrix S = started_ ? at(t) : matrix::Zero();
    if (s.move.active) note(t, "a finite-time control move (its dependence on the parameters is not followed)");
    if (s.contact.active()) note(t, "a persistent contact");
    start(t, y, s, S);
  }

  bool jumped(std::size_t k, double t, int from, const system_t& before, const vector& y_before, const system_t& after,
              const vector& y_after) override {
    const matrix S_before = at(t);
    const event_linearization<Model> L = linearize_event(before, k, t, from, y_before, after, y_after, last_jump_time_);
    if (!L.problem.empty()) note(t, L.problem);
    const parameter_jump_derivative<Model> Rp = parameter_jump_jacobian<Model>(before, k, t, from, y_before);
    const matrix S_after = L.saltation() * S_before + Rp.R_p + L.kick() * Rp.g_p / L.rate;
    start(t, y_after, after, S_after);
    return true;
  }

  void not_differentiable(double t, const std::string& why) override { note(t, why); }

  // S at t, between the last restart and the furthest point integrated (t only increases).
  matrix at(double t) {
    if (t == t0_) return S0_;
    while (ode_.t() < t) {
      if (ode_.step() != step_status::accepted) {
        note(ode_.t(), "the parameters' variational equations' integration failed");
        break;
      }
    }
    typename parameter_variational_system<Model>::vector x;
    ode_.dense(std::min(t, ode_.t()), x);
    return Eigen::Map<const matrix>(x.data() + N);
  }

  // Empty when S is the run's derivative; else the first thing it does not follow.
  const std::string& problem() const { return problem_; }

 private:
  void note(double t, const std::string& why) {
    if (!problem_.empty()) return;
    std::ostringstream m;
    m.precision(17);
    m << why << " at t = " << t;
    problem_ = m.str();
  }

  void start(double t, const vector& y, const system_t& s, const matrix& S) {
    field_.s = s;
    typename parameter_variational_system<Model>::vector x;
    x.template head<N>() = y;
    Eigen::Map<matrix>(x.data() + N) = S;
    t0_ = t;
    S0_ = S;
    if (!started_)
      ode_.start(t, x, t_end_);
    else
      ode_.restart(t, x, ode_.next_step_size(), t_end_);
    started_ = true;
  }

  double t_end_;
  parameter_variational_system<Model> field_;
  integrator<parameter_variational_system<Model>, Stages> ode_;
  bool started_ = false;
  double t0_ = 0, last_jump_time_ = std::numeric_limits<double>::quiet_NaN();
  matrix S0_ = matrix::Zero();
  std::string problem_;
};

// Two observers of one run (the state transition and the parameters' sensitivities together).
template <class Model>
class observer_pair final : public run_observer<Model> {
 public:
  using system_t = lagrangian_system<Model>;
  using vector = typename system_t::vector;
  observer_pair(run_observer<Model>& a, run_observer<Model>& b) : a_(a), b_(b) {}
  void restarted(double t, const vector& y, const system_t& s) override {
    a_.restarted(t, y, s);
    b_.restarted(t, y, s);
  }
  bool jumped(std::size_t k, double t, int from, const system_t& before, const vector& y_before, const system_t& after,
              const vector& y_after) override {
    const bool a = a_.jumped(k, t, from, before, y_before, after, y_after);
    const bool b = b_.jumped(k, t, from, before, y_before, after, y_after);
    return a && b;
  }
  void not_differentiable(double t, const std::string& why) override {
    a_.not_differentiable(t, why);
    b_.not_differentiable(t, why);
  }

 private:
  run_observer<Model>& a_;
  run_observer<Model>& b_;
};

}  // namespace elgen::runtime
