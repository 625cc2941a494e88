#pragma once
// Applying one event's effects to the pre-event state, in the order of the model file's
// contract: set (the controls jump; q and q_dot follow from [dL/dq_dot] = 0), impact (Newton's
// law on the relative normal velocity), reset (explicit values from the pre-event state, which
// override what set or impact derived).
//
//   set:     u+ from the event; q+ in closed form or by quadrature of dq/du = −M^-1 B;
//            M(q+, u+) q_dot+ = p(q-, q_dot-, u-) − c(q+, u+)   (momenta continuous)
//   impact:  v = dg/dt = G q_dot + dg/dt|explicit;  q_dot+ = q_dot − (1 + e) v M^-1 G^T / (G M^-1 G^T)
//   reset:   the named variables from their expressions of the pre-event state
// A finite-time move (`move`) only records the move; nothing jumps.

#include <Eigen/Core>
#include <array>
#include <cstddef>

#include "elgen/runtime/events/contact.hpp"
#include "elgen/runtime/integrator.hpp"
#include "elgen/runtime/system.hpp"

namespace elgen::runtime {

template <class Model>
struct jump_result {
  using vector = typename lagrangian_system<Model>::vector;
  using controls = typename lagrangian_system<Model>::controls;
  vector after;
  controls u_after{};
  bool starts_move = false;  // a finite-time move from u to u_after over move_duration
  double move_duration = 0;
  // An impact whose relative normal velocity did not point into the stop (it vanished at the
  // rounding level: impacts have accumulated); the impact was not applied.
  bool not_approaching = false;
  double normal_velocity_before = 0;  // of an impact
};

namespace detail {

// dq/ds of a sudden control move along u(s) = u0 + s (u1 − u0), s in [0, 1].
template <class Model>
struct move_path {
  using system_t = lagrangian_system<Model>;
  static constexpr int n = system_t::n;
  static constexpr int dimension = n, max_dimension = system_t::max_n;
  using vector = typename system_t::coordinates;
  const system_t* s;
  double t;
  typename system_t::controls u0, u1;
  void operator()(double sigma, const vector& q, vector& dq) const {
    const int m = s->coordinate_count();
    const std::size_t nc = s->model.n_controls;
    typename system_t::controls u{};
    for (std::size_t c = 0; c < nc; ++c) u[c] = u0[c] + sigma * (u1[c] - u0[c]);
    typename system_t::vector y = s->zero_state();
    leading<n>(y, m) = q;
    typename system_t::matrix M = s->new_matrix();
    s->model.mass_matrix(t, y.data(), u.data(), s->p.data(), M.data());
    // B (n x n_controls) row-major when n_controls > 1, as generated: B_ic at [i * nc + c].
    std::array<double, shape<Model>::max_n * shape<Model>::controls + 1> B{};
    s->model.control_coupling(t, y.data(), u.data(), s->p.data(), B.data());
    vector B_du = s->new_coordinates();
    for (int i = 0; i < m; ++i) {
      double sum = 0;  // in index order (the same bits for fixed and run-time sizes)
      for (std::size_t c = 0; c < nc; ++c) sum += B[static_cast<std::size_t>(i) * nc + c] * (u1[c] - u0[c]);
      B_du[i] = sum;
    }
    dq = -spd_solver<n, system_t::max_n>(M).solve(B_du);
  }
};

}  // namespace detail

// The configuration after a sudden move of the controls from u_before to u_after where no
// closed form was derived: dq/ds integrated with the 8(5,3) pair at tight tolerance.
template <class Model>
typename lagrangian_system<Model>::coordinates move_configuration(
    const lagrangian_system<Model>& s, double t, const typename lagrangian_system<Model>::vector& y,
    const typename lagrangian_system<Model>::controls& u_before,
    const typename lagrangian_system<Model>::controls& u_after) {
  constexpr int n = lagrangian_system<Model>::n;
  using path = detail::move_path<Model>;
  const path p{&s, t, u_before, u_after};
  integrator_options o;
  o.rtol = o.atol = 1e-13;
  integrator<path, dop853_stages> ode(p, o);
  ode.start(0.0, leading<n>(y, s.coordinate_count()), 1.0);
  while (ode.step() == step_status::accepted) {
  }
  return ode.y();
}

// q_dot+ from continuous momenta after a sudden move u -> u_after, with q+ = q_after.
template <class Model>
typename lagrangian_system<Model>::vector continuous_momenta(
    const lagrangian_system<Model>& s, double t, const typename lagrangian_system<Model>::vector& before,
    const typename lagrangian_system<Model>::controls& u, const typename lagrangian_system<Model>::coordinates& q_after,
    const typename lagrangian_system<Model>::controls& u_after) {
  using system_t = lagrangian_system<Model>;
  constexpr int n = system_t::n;
  const int m = s.coordinate_count();
  using vector = typename system_t::vector;
  std::array<double, shape<Model>::max_n> p_before{}, c_after{};
  s.model.momenta(t, before.data(), u.data(), s.p.data(), p_before.data());
  vector at_rest = s.zero_state();
  leading<n>(at_rest, m) = q_after;
  s.model.momenta(t, at_rest.data(), u_after.data(), s.p.data(), c_after.data());
  typename system_t::matrix M = s.zero_matrix();
  s.model.mass_matrix(t, at_rest.data(), u_after.data(), s.p.data(), M.data());
  typename system_t::coordinates rhs = s.new_coordinates();
  for (int i = 0; i < m; ++i) rhs[i] = p_before[static_cast<std::size_t>(i)] - c_after[static_cast<std::size_t>(i)];
  vector after = s.new_state();
  leading<n>(after, m) = q_after;
  trailing<n>(after, m) = spd_solver<n, system_t::max_n>(M).solve(rhs);
  return after;
}

// The set of event k: the controls jump (or a move starts), and unless a move starts the
// configuration and the velocities follow from [dL/dq_dot] = 0.
template <class Model>
void apply_set(const lagrangian_system<Model>& s, std::size_t k, double t,
               const typename lagrangian_system<Model>::vector& state,
               const typename lagrangian_system<Model>::controls& u, jump_result<Model>& out) {
  constexpr int n = lagrangian_system<Model>::n;
  const auto& model = s.model;
  if (k >= model.n_events) return;  // (GCC cannot otherwise see the bounds of the event tables)
  model.event_controls(k, t, state.data(), u.data(), s.p.data(), out.u_after.data());
  if (model.event_has_move[k]) {
    out.move_duration = model.event_move_duration(k, t, state.data(), u.data(), s.p.data());
    out.starts_move = out.move_duration > 0;
  }
  if (out.starts_move) return;
  typename lagrangian_system<Model>::coordinates q_after = leading<n>(state, s.coordinate_count());
  if (model.event_configuration_jumps[k]) {
    if (model.event_configuration_closed_form[k])
      model.event_configuration(k, t, state.data(), u.data(), s.p.data(), q_after.data());
    else
      q_after = move_configuration<Model>(s, t, state, u, out.u_after);
  }
  out.after = continuous_momenta<Model>(s, t, state, u, q_after, out.u_after);
}

// The impact of event k on out.after (after the set): Newton's law on the relative normal
// velocity, when the guard approaches from side `from`.
template <class Model>
void apply_impact(const lagrangian_system<Model>& s, std::size_t k, double t,
                  const typename lagrangian_system<Model>::controls& u, int from, jump_result<Model>& out) {
  constexpr int n = lagrangian_system<Model>::n;
  if (k >= s.model.n_events) return;  // (as in apply_set)
  lagrangian_system<Model> at = s;    // the geometry after the set, with the controls after it
  at.move.active = false;
  at.u = out.starts_move ? u : out.u_after;
  const guard_geometry<Model> geometry(at);
  const double v = geometry.normal_velocity(k, t, out.after);
  out.normal_velocity_before = v;
  if (!(from * v < 0)) {
    out.not_approaching = true;
    return;
  }
  const double e = s.model.event_restitution(k, t, out.after.data(), at.u.data(), s.p.data());
  trailing<n>(out.after, s.coordinate_count()) -= (1 + e) * v * geometry.impulse_direction(k, t, out.after);
}

// Impacts at several stops at one instant (or at a stop while others are held): the stops `stops`
// (count c, allowed sides s_i, restitutions e_i; a held stop has e_i = 0) take impulses P_i >= 0
// along s_i G_i that solve the complementarity problem
//   w = (1 + e) s v- + A P >= 0,  P >= 0,  P_i w_i = 0     (A = S G M^-1 G^T S, v = dg/dt)
// Newton's law at every stop that takes an impulse, and none left approaching its stop. For one
// stop alone this is apply_impact's law. y's velocities are changed; false (y unchanged) when
// the problem has no solution within rounding.
template <class Model>
bool apply_joint_impacts(const lagrangian_system<Model>& s, double t, typename lagrangian_system<Model>::vector& y,
                         const std::size_t* stops, const int* sides, const double* e, std::size_t c) {
  constexpr int n = lagrangian_system<Model>::n;
  const guard_geometry<Model> geometry(s);
  const auto coupling = geometry.couple(stops, sides, c, t, y);
  std::array<double, max_complementarity_size> b{}, P{};
  for (std::size_t i = 0; i < c; ++i) b[i] = (1 + e[i]) * sides[i] * geometry.normal_velocity(stops[i], t, y);
  if (!solve_complementarity(coupling.A.data(), b.data(), static_cast<int>(c), P.data(), coupling.symmetric))
    return false;
  auto velocities = trailing<n>(y, s.coordinate_count());
  for (std::size_t i = 0; i < c; ++i) velocities += P[i] * coupling.w[i];
  return true;
}

// Event k at t on `state` with controls u (their values at t), crossing from side `from`.
// The system's own controls are not read (a move may be under way); `s` supplies M, p and the
// parameters, and must hold u in its controls only when no move is active.
template <class Model>
jump_result<Model> apply_jump(const lagrangian_system<Model>& s, std::size_t k, double t,
                              const typename lagrangian_system<Model>::vector& state,
                              const typename lagrangian_system<Model>::controls& u, int from) {
  const auto& model = s.model;
  jump_result<Model> out;
  out.after = state;
  out.u_after = u;
  if (k >= model.n_events) return out;  // no such event (and GCC can see the bounds)
  if constexpr (shape<Model>::controls > 0)
    if (model.event_has_set[k]) apply_set<Model>(s, k, t, state, u, out);
  if (model.event_has_impact[k]) apply_impact<Model>(s, k, t, u, from, out);
  if (model.event_has_reset[k]) model.event_reset(k, t, state.data(), u.data(), s.p.data(), out.after.data());
  return out;
}

}  // namespace elgen::runtime
