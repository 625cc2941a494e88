#include "events.hpp"

#include <sstream>

#include "antiderivative.hpp"
#include "model_error.hpp"
#include "printer.hpp"

namespace elgen {
namespace {

// The first term of `e` (expanded) that contains any of `symbols`.
std::string offending_term(const GiNaC::ex& e, const std::vector<GiNaC::ex>& symbols) {
  const GiNaC::ex x = GiNaC::expand(e);
  auto has_any = [&](const GiNaC::ex& t) {
    for (const auto& s : symbols)
      if (t.has(s)) return true;
    return false;
  };
  if (GiNaC::is_a<GiNaC::add>(x)) {
    std::string best;
    for (std::size_t i = 0; i < x.nops(); ++i)
      if (has_any(x.op(i))) {
        const std::string t = to_text(x.op(i));
        if (best.empty() || t < best) best = t;
      }
    return best;
  }
  return to_text(x);
}

}  // namespace

GiNaC::ex guard_scale(const model& m, const GiNaC::ex& guard) {
  // |c x| as |c| |x| for a numeric factor c: std::fabs(theta_star), not std::fabs(-theta_star).
  auto abs = [](const GiNaC::ex& term) {
    GiNaC::ex rest = term;
    GiNaC::numeric c = 1;
    if (GiNaC::is_a<GiNaC::mul>(term)) {
      const GiNaC::ex last = term.op(term.nops() - 1);
      if (GiNaC::is_a<GiNaC::numeric>(last)) {
        c = GiNaC::ex_to<GiNaC::numeric>(last);
        rest = term / last;
      }
    } else if (GiNaC::is_a<GiNaC::numeric>(term)) {
      return GiNaC::ex(GiNaC::abs(GiNaC::ex_to<GiNaC::numeric>(term)));
    }
    return GiNaC::abs(c) * GiNaC::abs(rest);
  };
  GiNaC::ex scale = 0;
  const GiNaC::ex x = GiNaC::expand(guard);
  if (GiNaC::is_a<GiNaC::add>(x)) {
    for (std::size_t i = 0; i < x.nops(); ++i) scale += abs(x.op(i));
  } else {
    scale += abs(x);
  }
  auto propagated = [&](const GiNaC::ex& v) {
    if (!guard.has(v)) return;
    const GiNaC::ex d = GiNaC::expand(v * guard.diff(GiNaC::ex_to<GiNaC::symbol>(v)));
    if (GiNaC::is_a<GiNaC::add>(d)) {
      for (std::size_t i = 0; i < d.nops(); ++i) scale += abs(d.op(i));
    } else {
      scale += abs(d);
    }
  };
  propagated(m.t);
  for (const auto& c : m.coordinates) propagated(c.q), propagated(c.q_dot);
  for (const auto& c : m.controls) propagated(c.u), propagated(c.u_dot);
  return scale;
}

namespace {

// d2L/dq_dot du_dot: how the controls' rates couple into the momenta (B).
GiNaC::matrix control_coupling(const model& m) {
  const std::size_t n = m.n(), nc = m.controls.size();
  GiNaC::matrix coupling(n, nc);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t c = 0; c < nc; ++c)
      coupling(i, c) = simplify_trigonometry(m.lagrangian.diff(m.coordinates[i].q_dot).diff(m.controls[c].u_dot));
  return coupling;
}

// The guard's rate, gradient, scale and normal velocity; whether its stop can hold a contact
// (a guard of the configuration, an impact or a reset with a direction, no set), and then the
// curvature term of its second derivative.
void guard_facts(const model& m, const event& ev, event_derivation& ed) {
  // A guard may read u_ddot (a rope's force during a move): its rate then reads the jerk too.
  GiNaC::ex rate = total_time_derivative(m, ev.guard);
  for (const auto& c : m.controls)
    if (ev.guard.has(c.u_ddot)) rate += ev.guard.diff(c.u_ddot) * c.u_dddot;
  ed.guard_rate = simplify_trigonometry(rate);
  for (const auto& c : m.coordinates) ed.guard_gradient.push_back(simplify_trigonometry(ev.guard.diff(c.q)));
  ed.guard_scale = guard_scale(m, ev.guard);
  GiNaC::exmap between_events;  // the controls are constant between events
  for (const auto& c : m.controls)
    between_events[c.u_dot] = 0, between_events[c.u_ddot] = 0, between_events[c.u_dddot] = 0;
  ed.normal_velocity = ed.guard_rate.subs(between_events);
  bool configuration_guard = true;
  for (const auto& c : m.coordinates) configuration_guard = configuration_guard && !ev.guard.has(c.q_dot);
  for (const auto& c : m.controls) configuration_guard = configuration_guard && !ev.guard.has(c.u_dot);
  ed.can_stick =
      configuration_guard && (ev.has_impact || (!ev.reset.empty() && ev.direction != crossing::both)) && ev.set.empty();
  if (!ed.can_stick) return;
  ed.guard_moves = ev.guard.has(m.t);
  for (const auto& c : m.controls) ed.guard_moves = ed.guard_moves || ev.guard.has(c.u);
  // (The controls' rates stay: during a finite-time move a stop on a control moves with it.)
  GiNaC::exmap no_acceleration;
  for (const auto& c : m.coordinates) no_acceleration[c.q_ddot] = 0;
  ed.curvature = simplify_trigonometry(total_time_derivative(m, ed.guard_rate).subs(no_acceleration));
}

// Whether the event's set moves a control that couples into the momenta (the configuration
// jumps too).
bool couples(const model& m, const event& ev, const GiNaC::matrix& coupling) {
  bool coupled = false;
  for (const auto& [k, value] : ev.set)
    for (std::size_t i = 0; i < m.n(); ++i) coupled = coupled || !coupling(i, k).is_zero();
  return coupled;
}

// The jump condition [dL/dq_dot] = 0 holds only if dL/dq (and the forces) stay bounded during the
// vanishing move: during it q_dot = w - A^-1 B u_dot with w bounded; substituted, nothing may
// contain u_dot (or, when A^-1 B has no closed form, q_dot). Refused with the offending term.
void check_bounded_during_move(const model& m, const derivation& d, const event& ev, const GiNaC::matrix& coupling,
                               bool coupled) {
  std::vector<GiNaC::ex> unbounded;
  for (const auto& [k, value] : ev.set) unbounded.push_back(m.controls[k].u_dot);
  GiNaC::exmap during;
  if (coupled) {
    std::vector<GiNaC::ex> Bu(m.n(), GiNaC::ex(0));
    for (std::size_t i = 0; i < m.n(); ++i)
      for (const auto& [k, value] : ev.set) Bu[i] += coupling(i, k) * m.controls[k].u_dot;
    if (const auto drift = solve_symbolic(d.mass_matrix, Bu))
      for (std::size_t i = 0; i < m.n(); ++i) during[m.coordinates[i].q_dot] = m.coordinates[i].q_dot - (*drift)[i];
    else
      for (const auto& c : m.coordinates) unbounded.push_back(c.q_dot);  // sufficient check
  }
  const auto check = [&](const GiNaC::ex& e, const std::string& what) {
    const GiNaC::ex x = GiNaC::normal(e.subs(during));
    for (const auto& s : unbounded) {
      if (!x.has(s)) continue;
      std::string moved;
      for (std::size_t j = 0; j < ev.set.size(); ++j)
        moved += (j ? ", '" : "'") + m.controls[ev.set[j].first].name + "'";
      throw model_error(m.file, ev.line, "event '" + ev.name + "'",
                        what + " contains " + offending_term(e.subs(during), unbounded) +
                            ", which is unbounded during a sudden move of " + moved +
                            ": the jump condition [dL/dq_dot] = 0 does not hold; use an explicit 'reset' "
                            "or a finite-time move");
    }
  };
  for (std::size_t i = 0; i < m.n(); ++i) {
    check(m.lagrangian.diff(m.coordinates[i].q), "dL/d" + m.coordinates[i].name);
    check(m.generalized_forces[i], "the force on " + m.coordinates[i].name);
    check(m.dissipation.diff(m.coordinates[i].q_dot), "dD/d" + m.coordinates[i].name + "_dot");
  }
}

// q+ of coordinate i after a move with configuration rate `rate` (dq/ds along the straight path
// in the controls, s from 0 to 1): GiNaC's integral, or for one moved control an antiderivative
// of dq/du (atan, log, ... that GiNaC's integrator does not find). False when neither exists.
bool configuration_after(const model& m, const event& ev, event_derivation& ed, std::size_t i, const GiNaC::ex& rate,
                         const GiNaC::realsymbol& s, const GiNaC::exmap& path, const GiNaC::exmap& deltas) {
  const GiNaC::ex integral = GiNaC::integral(s, 0, 1, rate.subs(path)).eval_integ();
  if (!GiNaC::is_a<GiNaC::integral>(integral) && !integral.has(s)) {
    ed.q_after[i] = m.coordinates[i].q + simplify_trigonometry(GiNaC::normal(integral.subs(deltas)));
    return true;
  }
  if (ev.set.size() != 1 || ed.dq_du.empty()) return false;
  const auto& [k, value] = ev.set[0];
  const auto F = antiderivative(ed.dq_du[i], m.controls[k].u);
  if (!F) return false;
  GiNaC::exmap after_move;
  after_move[m.controls[k].u] = value;
  ed.q_after[i] = m.coordinates[i].q + simplify_trigonometry(F->subs(after_move) - *F);
  return true;
}

// The configuration after a coupled move: dq/ds along u(s) = u- + s (u+ - u-) is -A^-1 B du, in
// closed form where A^-1 B does not depend on q; dq/du kept for one moved control (a quadrature
// in the runtime, and checks, where q+ has no closed form).
void configuration_jump(const model& m, const derivation& d, const event& ev, const GiNaC::matrix& coupling,
                        event_derivation& ed) {
  const std::size_t n = m.n();
  // The control differences as placeholders, so that the path substitution leaves them alone.
  GiNaC::realsymbol s("s_");
  std::vector<GiNaC::realsymbol> delta(m.controls.size());
  GiNaC::exmap deltas, path;
  for (const auto& [k, value] : ev.set) deltas[delta[k]] = value - m.controls[k].u;
  std::vector<GiNaC::ex> rhs(n, GiNaC::ex(0));
  for (std::size_t i = 0; i < n; ++i)
    for (const auto& [k, value] : ev.set) rhs[i] -= coupling(i, k) * delta[k];
  const auto rate = solve_symbolic(d.mass_matrix, rhs);
  bool depends_on_q = !rate.has_value();
  if (rate)
    for (const auto& r : *rate)
      for (const auto& c : m.coordinates) depends_on_q = depends_on_q || r.has(c.q);
  if (depends_on_q) {
    ed.closed_form = false;
    return;
  }
  for (const auto& [k, value] : ev.set) path[m.controls[k].u] = m.controls[k].u + s * delta[k];
  if (ev.set.size() == 1) {
    const std::size_t k = ev.set[0].first;
    std::vector<GiNaC::ex> rates(n);
    bool free_of_delta = true;
    for (std::size_t i = 0; i < n; ++i) {
      rates[i] = GiNaC::normal((*rate)[i] / delta[k]);
      free_of_delta = free_of_delta && !rates[i].has(delta[k]);
    }
    if (free_of_delta) {
      ed.dq_du = rates;
      ed.moved_control = k;
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    if (!configuration_after(m, ev, ed, i, (*rate)[i], s, path, deltas)) ed.closed_form = false;
}

// The jump of a sudden move: the controls, the configuration (when it has a closed form) and the
// velocities, A(q+, u+)^-1 (p- - c(q+, u+)): the momenta are continuous.
void move_jump(const model& m, const derivation& d, const event& ev, const std::vector<GiNaC::ex>& u_after,
               event_derivation& ed) {
  const std::size_t n = m.n();
  GiNaC::exmap after;
  for (std::size_t c = 0; c < m.controls.size(); ++c) after[m.controls[c].u] = u_after[c];
  if (ed.closed_form)
    for (std::size_t i = 0; i < n; ++i) after[m.coordinates[i].q] = ed.q_after[i];
  GiNaC::exmap rest;
  for (const auto& c : m.coordinates) rest[c.q_dot] = 0;
  std::vector<GiNaC::ex> rhs;
  for (std::size_t i = 0; i < n; ++i)
    rhs.push_back(d.momenta[i] - d.momenta[i].subs(rest).subs(after, GiNaC::subs_options::no_pattern));
  GiNaC::matrix A(n, n);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) A(i, j) = d.mass_matrix(i, j).subs(after, GiNaC::subs_options::no_pattern);
  for (const auto& [k, value] : ev.set) ed.jump.emplace_back(m.controls[k].name, value);
  if (!ed.closed_form) return;
  for (std::size_t i = 0; i < n; ++i)
    if (!ed.q_after[i].is_equal(m.coordinates[i].q)) ed.jump.emplace_back(m.coordinates[i].name, ed.q_after[i]);
  if (const auto v = solve_symbolic(A, rhs)) {
    for (std::size_t i = 0; i < n; ++i) {
      const GiNaC::ex vi = simplify_trigonometry(GiNaC::normal((*v)[i]));
      if (!GiNaC::normal(vi - m.coordinates[i].q_dot).is_zero())
        ed.jump.emplace_back(m.coordinates[i].name + "_dot", vi);
    }
  } else {
    ed.notes.push_back("the velocities after the move solve M(q+, u+) q_dot+ = p- - c(q+, u+)");
  }
}

// A set without a finite duration: the vanishing move's jump conditions.
void sudden_move(const model& m, const derivation& d, const event& ev, const GiNaC::matrix& coupling,
                 event_derivation& ed) {
  const bool coupled = couples(m, ev, coupling);
  ed.configuration_jumps = coupled;
  check_bounded_during_move(m, d, ev, coupling, coupled);
  ed.q_after.clear();
  for (const auto& c : m.coordinates) ed.q_after.push_back(c.q);
  if (coupled) {
    configuration_jump(m, d, ev, coupling, ed);
    if (!ed.closed_form)
      ed.notes.push_back("the configuration after the move comes from a quadrature of dq/du = -M^-1 B in the runtime");
  }
  std::vector<GiNaC::ex> u_after;  // the set controls' values after the event (of the pre-event state)
  for (const auto& c : m.controls) u_after.push_back(c.u);
  for (const auto& [k, value] : ev.set) u_after[k] = value;
  move_jump(m, d, ev, u_after, ed);
}

// Newton's law on the relative normal velocity v = dg/dt = G q_dot + dg/dt|explicit (a moving
// stop): v+ = -e v-, the impulse along M^-1 G^T: q_dot+ = q_dot- - (1+e) v- M^-1 G^T / (G M^-1 G^T).
void impact_jump(const model& m, const derivation& d, const event& ev, event_derivation& ed) {
  const auto MiG = solve_symbolic(d.mass_matrix, ed.guard_gradient);
  if (!MiG) {
    ed.notes.push_back("impact: q_dot+ = q_dot- - (1+e) v- M^-1 G^T / (G M^-1 G^T), G = dg/dq, v = dg/dt");
    return;
  }
  GiNaC::ex GMiG = 0;
  const GiNaC::ex Gv = ed.normal_velocity;
  for (std::size_t i = 0; i < m.n(); ++i) GMiG += ed.guard_gradient[i] * (*MiG)[i];
  for (std::size_t i = 0; i < m.n(); ++i) {
    const GiNaC::ex vi = GiNaC::normal(m.coordinates[i].q_dot - (1 + ev.restitution) * Gv * (*MiG)[i] / GMiG);
    if (!GiNaC::normal(vi - m.coordinates[i].q_dot).is_zero()) ed.jump.emplace_back(m.coordinates[i].name + "_dot", vi);
  }
}

// An explicit reset overrides what set or impact derived for its variables.
void reset_jump(const model& m, const event& ev, event_derivation& ed) {
  for (const auto& [k, value] : ev.reset) {
    const std::string name = k < m.n() ? m.coordinates[k].name : m.coordinates[k - m.n()].name + "_dot";
    bool replaced = false;
    for (auto& [var, expr] : ed.jump)
      if (var == name) expr = value, replaced = true;
    if (!replaced) ed.jump.emplace_back(name, value);
  }
}

}  // namespace

events_derivation derive_events(const model& m, const derivation& d) {
  events_derivation out;
  out.coupling = control_coupling(m);
  for (const event& ev : m.events) {
    event_derivation ed;
    guard_facts(m, ev, ed);
    if (ev.has_move) {
      // A finite-time move: the controls follow a smooth profile and the equations of motion
      // keep their u_dot and u_ddot terms; nothing jumps.
      for (const auto& [k, value] : ev.set) ed.jump.emplace_back(m.controls[k].name, value);
      ed.notes.push_back("a finite move over " + to_text(ev.move_duration) +
                         " (quintic smoothstep profile); q and q_dot do not jump");
    } else if (!ev.set.empty()) {
      sudden_move(m, d, ev, out.coupling, ed);
    }
    if (ev.has_impact) impact_jump(m, d, ev, ed);
    reset_jump(m, ev, ed);
    out.events.push_back(std::move(ed));
  }
  return out;
}

}  // namespace elgen
