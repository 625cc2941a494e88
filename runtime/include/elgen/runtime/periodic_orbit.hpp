#pragma once
// Periodic orbits of hybrid runs: a fixed point of the K-th return map to an event's section,
// found by Newton's method with the section map's derivative from the linearization
// (tangent.hpp), and its multipliers.
//
//   return map:  from (t0, y0), run until the K-th firing of the section event; X_K is the state
//                just after it (with its time, for models with explicit time), D = dX_K/dX0.
//   residual:    r = X_K - X0 - (0, T) (T: the orbit's period, for models with explicit time).
//   Newton:      (D - I) dX = -r, solved in the least-squares sense (conservative models have a
//                family of orbits: D - I is singular along it); the step is halved while the
//                residual does not decrease, and when halving fails the map's own iterate X_K
//                is taken (it converges towards stable orbits).
//   safeguards:  steps no longer than the start's scale (a trust region), iterates that go far
//                from the start, and an equilibrium reached instead of an orbit are failures.
//   multipliers: D annihilates the flow direction F(X0) (moving the start along the flow does
//                not move the section point); the multipliers are the eigenvalues of D on a
//                complement of F, the trivial one left out.

#include <Eigen/Core>
#include <algorithm>
#include <complex>
#include <sstream>
#include <string>
#include <vector>

#include "elgen/runtime/dense_algebra.hpp"
#include "elgen/runtime/events/contact.hpp"
#include "elgen/runtime/simulation.hpp"
#include "elgen/runtime/tangent.hpp"

namespace elgen::runtime {

struct orbit_options {
  std::size_t event = 0;    // the section's event
  std::size_t returns = 1;  // K
  double period = 0;        // T, required (> 0) for models with explicit time; unused otherwise
  double t_limit = 1000;    // the longest one return map may take
  std::size_t max_iterations = 40;
  double tolerance = 1e-9;  // on max |r| / max(1, max |X|)
  run_options run;          // integrator tolerances and event limits
};

struct orbit_result {
  bool converged = false;
  std::string message;        // why not, when not converged
  std::vector<double> state;  // y just after the section event
  double t_section = 0;       // its time
  double period = 0;          // time between two passes (K returns)
  std::vector<std::complex<double>> multipliers;
  // Each multiplier's eigenvector of the return map's derivative, in the state's order (then the
  // time, for models with explicit time), its largest component 1: a direction along the section.
  std::vector<std::vector<std::complex<double>>> eigenvectors;
  double residual = 0;  // max |r| / max(1, max |X|) at the last evaluation
  bool stable = false;  // every multiplier inside the unit circle (beyond the rounding band)
  // "stable", "unstable" (a multiplier outside the circle) or "neutral" (none outside, one on it
  // to within the band the integration's accuracy allows: |1 - |mu|| <= neutral_band; the e = 1
  // bouncing ball, where every height is periodic).
  std::string stability;
  std::size_t iterations = 0;  // Newton steps taken
};

namespace detail {

// How far from the unit circle a multiplier may be and still be on it: the variational
// equations are integrated to rtol, Newton stops at its tolerance.
inline double neutral_band(const orbit_options& o) {
  return std::max({1e-9, 1e3 * o.run.integrator.rtol, 10 * o.tolerance});
}

// "unstable" if a multiplier lies outside the circle by more than `band`, else "neutral" if one
// lies on it to within `band`, else "stable".
inline std::string stability_of(const std::vector<std::complex<double>>& multipliers, double band) {
  bool on_circle = false;
  for (const auto& m : multipliers) {
    if (std::abs(m) > 1.0 + band) return "unstable";
    on_circle = on_circle || std::abs(m) >= 1.0 - band;
  }
  return on_circle ? "neutral" : "stable";
}

template <class Model>
struct return_map_value {
  bool ok = false;
  std::string problem;
  tangent_vector<Model> X;  // after K returns
  tangent_matrix<Model> D;
  double t_end = 0;
  std::vector<std::size_t> firings;  // each event's firings over the K returns
  // The K section points (the section event's firings) in time order: their times and the
  // states just after them (the last is X's).
  std::vector<double> section_times;
  std::vector<typename lagrangian_system<Model>::vector> section_states;
};

// A start a little beyond the section's stop (on the side it forbids) but leaving it, which a
// run refuses: a fixed point lies on the guard and Newton's iterates (and a branch's predictors)
// on either side. Such a start is moved along the flow to just inside the allowed side (a few
// Newton steps on the guard): the return map is extended by the flow, P(X) = P(flow_tau(X)),
// its fixed points are those of P (they lie on the guard, tau = 0), and its derivative is D to
// first order in tau (D F = 0: a start moved along the flow reaches the same section point).
// A start deep inside the stop, or not leaving it, is left for the run to refuse.
template <class Model>
tangent_vector<Model> onto_allowed_side(const lagrangian_system<Model>& s, const tangent_vector<Model>& X_start,
                                        const orbit_options& o) {
  constexpr int N = static_cast<int>(Model::n_state);
  const std::size_t k = o.event;
  if constexpr (shape<Model>::events == 0) {
    return X_start;
  } else {
    if (!detail::forbids_a_side(s.model, k)) return X_start;
    const int dir = Model::event_directions[k];
    const double near = 1e-2 * std::max(1.0, X_start.cwiseAbs().maxCoeff());
    tangent_vector<Model> X = X_start;
    for (int step = 0; step < 6; ++step) {
      const double t = Model::is_autonomous ? 0.0 : X[N];
      const typename lagrangian_system<Model>::vector y = X.template head<N>();
      guard_values<shape<Model>::events> v;
      guard_geometry<Model>(s).values(t, y, v);
      const double margin = 4 * v.bound[k];
      if (!(dir * v.g[k] > -margin)) return X;  // on the allowed side
      if (dir * v.g[k] > near || !(dir * v.rate[k] < 0)) return X_start;
      X += (-dir * 2 * margin - v.g[k]) / v.rate[k] * extended_field(s, t, y);
    }
    return X_start;
  }
}

// The K-th return of the run from X0 to the section, with its derivative.
template <class Model>
return_map_value<Model> return_map(const lagrangian_system<Model>& s, const tangent_vector<Model>& X_start,
                                   const orbit_options& o) {
  const tangent_vector<Model> X0 = onto_allowed_side(s, X_start, o);
  constexpr int N = static_cast<int>(Model::n_state);
  return_map_value<Model> out;
  const double t0 = Model::is_autonomous ? 0.0 : X0[tangent_dimension<Model> - 1];
  const typename lagrangian_system<Model>::vector y0 = X0.template head<N>();
  run_options ro = o.run;
  ro.t_start = t0;
  ro.t_end = t0 + o.t_limit;
  ro.sample_dt = 0;
  state_transition<Model> tracker(ro.integrator, ro.t_end, o.event, o.returns);
  const sample_function<Model> no_samples = [](double, const auto&, const auto&, double) {};
  const event_function<Model> no_log = [](const auto&) {};
  const run_result r = simulate_pair<Model, dop853_stages>(s, y0, ro, no_samples, no_log, &tracker);
  out.firings.assign(shape<Model>::events, 0);
  for (const auto& e : tracker.events()) {
    ++out.firings[e.event];
    if (e.event != o.event) continue;
    out.section_times.push_back(e.time);
    out.section_states.push_back(e.y_after);
  }
  const std::size_t firings = shape<Model>::events > 0 ? out.firings[o.event] : 0;
  std::ostringstream m;
  m.precision(17);
  if (!tracker.problem().empty()) {
    m << "the linearization does not follow the run: " << tracker.problem();
  } else if (firings < o.returns) {
    m << "'" << Model::event_names[o.event] << "' fired " << firings << " time" << (firings == 1 ? "" : "s") << " of "
      << o.returns << " from t = " << t0 << " (the run ended at t = " << r.t_stop << ": "
      << (r.message.empty() ? "t_limit reached" : r.message) << ")";
  } else {
    const tangent_event<Model>& last = tracker.events().back();
    if (last.controls_after != s.u) {
      m << "the controls after " << o.returns << " return" << (o.returns == 1 ? "" : "s")
        << " differ from those at the start: no periodic orbit with these returns (try another --returns)";
    } else {
      out.ok = true;
      out.X.template head<N>() = last.y_after;
      if constexpr (!Model::is_autonomous) out.X[N] = last.time;
      out.D = last.section;
      out.t_end = last.time;
    }
  }
  out.problem = m.str();
  return out;
}

template <class Model>
double scaled_norm(const tangent_vector<Model>& r, const tangent_vector<Model>& X) {
  // The state's size scales the residual; the time (of a model with explicit time) does not: it
  // is a phase, and an orbit found from t = 32 must be as accurate as one found from t = 0.
  constexpr int N = static_cast<int>(Model::n_state);
  return r.cwiseAbs().maxCoeff() / std::max(1.0, X.template head<N>().cwiseAbs().maxCoeff());
}

// The eigenvalues of D on a complement of the flow direction F (D F = 0).
template <class Model>
std::vector<std::complex<double>> section_multipliers(const tangent_matrix<Model>& D, const tangent_vector<Model>& F) {
  constexpr int d = tangent_dimension<Model>;
  // A Householder reflection taking e_1 to F/|F|: its columns 2..d span a complement of F.
  tangent_matrix<Model> basis = tangent_matrix<Model>::Identity();
  tangent_vector<Model> w = F.normalized();
  w[0] -= 1.0;
  if (w.norm() > 1e-14) basis -= 2.0 * w * w.transpose() / w.squaredNorm();
  const tangent_matrix<Model> B = basis.transpose() * D * basis;
  std::vector<std::complex<double>> out;
  if constexpr (d > 1) {
    const Eigen::Matrix<double, d - 1, d - 1> block = B.template bottomRightCorner<d - 1, d - 1>();
    out = eigenvalues(block.data(), d - 1);
  }
  return out;
}

// A model with explicit time: a section point X of an orbit (P(X_0) = X + T from the start X_0
// before it) returns again after another T, P(X) = X + T, as every point of a periodic orbit of
// a T-periodic model does. A T that is no period of the model's forcing gives a point that
// returns once and then not: that is no periodic orbit. Empty when X repeats (to Newton's
// tolerance, allowing for its growth through D), else why not.
template <class Model>
std::string repeat_problem(const lagrangian_system<Model>& s, const return_map_value<Model>& found,
                           const tangent_vector<Model>& shift, const orbit_options& o) {
  if constexpr (Model::is_autonomous) {
    return "";
  } else {
    const return_map_value<Model> again = return_map(s, found.X, o);
    if (!again.ok) return "the orbit does not repeat after another period: " + again.problem;
    const double r = scaled_norm<Model>(again.X - found.X - shift, found.X);
    const double growth = std::max(1.0, found.D.cwiseAbs().rowwise().sum().maxCoeff());
    if (r <= 10 * o.tolerance * growth) return "";
    std::ostringstream m;
    m.precision(6);
    m << "the motion returns to the section point after T = " << o.period << " but not after another T (residual " << r
      << "): T is not a period of the model's forcing (give a multiple of the forcing's period; for a branch in a "
         "forcing frequency or period, --period-scales)";
    return m.str();
  }
}

}  // namespace detail

// From the start (t0, y0) with the controls and parameters of s.
template <class Model>
orbit_result find_periodic_orbit(const lagrangian_system<Model>& s, double t0,
                                 const typename lagrangian_system<Model>::vector& y0, const orbit_options& o) {
  constexpr int N = static_cast<int>(Model::n_state);
  constexpr int d = tangent_dimension<Model>;
  using X_t = tangent_vector<Model>;
  orbit_result out;
  if (!Model::is_autonomous && !(o.period > 0)) {
    out.message =
        "the model depends on time explicitly: the orbit's period must be given (a multiple of the forcing's)";
    return out;
  }
  X_t shift = X_t::Zero();
  if constexpr (!Model::is_autonomous) shift[N] = o.period;
  X_t X;
  X.template head<N>() = y0;
  if constexpr (!Model::is_autonomous) X[N] = t0;
  const X_t start = X;
  X_t scale = X;
  if constexpr (!Model::is_autonomous) scale[N] = 0;  // the start time is no length scale
  const double reach = std::max(1.0, scale.cwiseAbs().maxCoeff());
  detail::return_map_value<Model> value = detail::return_map(s, X, o);
  for (std::size_t iteration = 0;; ++iteration) {
    if (!value.ok) {
      out.message = (iteration > 0 ? "after " + std::to_string(iteration) + " Newton step" +
                                         (iteration == 1 ? "" : "s") + ", from the iterate: "
                                   : std::string()) +
                    value.problem;
      return out;
    }
    const X_t r = value.X - X - shift;
    out.residual = detail::scaled_norm<Model>(r, X);
    if (out.residual <= o.tolerance) break;
    if (iteration >= o.max_iterations) {
      std::ostringstream m;
      m << "Newton's method did not converge in " << o.max_iterations << " steps (residual " << out.residual << ")";
      out.message = m.str();
      return out;
    }
    const tangent_matrix<Model> J = value.D - tangent_matrix<Model>::Identity();
    const std::vector<double> solved = least_squares_solve(J.data(), r.data(), d);
    X_t step = -Eigen::Map<const X_t>(solved.data());
    // A trust region: no step longer than the start's own scale (a nearly singular D - I would
    // otherwise throw the iterate far from where the user started).
    const double longest = step.cwiseAbs().maxCoeff();
    if (longest > reach) step *= reach / longest;
    bool improved = false;
    for (double lambda = 1.0; lambda >= 1.0 / 256; lambda /= 2) {
      const X_t trial = X + lambda * step;
      detail::return_map_value<Model> v = detail::return_map(s, trial, o);
      if (v.ok && detail::scaled_norm<Model>(v.X - trial - shift, trial) < out.residual) {
        X = trial;
        value = v;
        improved = true;
        break;
      }
    }
    if (!improved) {  // the map's own iterate (on the section)
      X = value.X - shift;
      value = detail::return_map(s, X, o);
    }
    out.iterations = iteration + 1;
    if ((X - start).cwiseAbs().maxCoeff() > 1e3 * reach) {
      out.message = "Newton's iterates went far from the start (no orbit near it)";
      return out;
    }
  }
  if (const std::string problem = detail::repeat_problem(s, value, shift, o); !problem.empty()) {
    out.message = problem;
    return out;
  }
  // Converged: report the section point X_K (the start moved onto the section).
  out.converged = true;
  out.state.assign(value.X.data(), value.X.data() + N);
  // Autonomous: each return map starts at t = 0, and the orbit has no phase of its own.
  out.t_section = Model::is_autonomous ? 0.0 : value.t_end;
  out.period = Model::is_autonomous ? value.t_end : o.period;
  const typename lagrangian_system<Model>::vector y = X.template head<N>();
  const X_t F = extended_field(s, Model::is_autonomous ? 0.0 : X[d - 1], y);
  // An equilibrium on the section is no orbit: the flow has no direction there to leave out,
  // and the returns are rounding noise (events firing on a state at rest).
  const double motion = F.template head<N>().cwiseAbs().maxCoeff();
  if (!(motion > 1e-6 * std::max(1.0, y.cwiseAbs().maxCoeff()))) {
    out.converged = false;
    std::ostringstream m;
    m << "Newton's method converged to an equilibrium (the state at the section barely moves: |dy/dt| = " << motion
      << "), not to a periodic orbit; start elsewhere";
    out.message = m.str();
    return out;
  }
  out.multipliers = detail::section_multipliers<Model>(value.D, F);
  out.eigenvectors = eigenvectors_for(value.D.data(), d, out.multipliers);
  out.stability = detail::stability_of(out.multipliers, detail::neutral_band(o));
  out.stable = out.stability == "stable";
  return out;
}

}  // namespace elgen::runtime
