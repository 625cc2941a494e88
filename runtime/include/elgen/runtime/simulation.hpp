#pragma once
// A run of a generated model: integrate from the initial state to t_end, handing the state to
// a sink every sample_dt (from the dense output) and at the end, and handling the model's
// events. Numerical failures end the run with an outcome and a message; what was computed until
// then has been delivered.
//
// Events (see docs in README): after every accepted step each guard g_k is examined on the
// dense output over a few pieces of the step, with its rate dg_k/dt, so that two crossings
// inside one step and tangential touches are seen, not only sign changes at the step ends.
// Crossings are located by bracketing to a few ulps of t. Crossings closer than a few ulps are
// simultaneous and applied in the order of the model file, each on the state left by the one
// before and only if its `if` holds there. After an event its guard's side is taken from the
// post-event state (from the guard's rate where the guard is zero there), so an event never
// re-fires on the state its own reset produced.

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "elgen/runtime/integrator.hpp"
#include "elgen/runtime/system.hpp"

namespace elgen::runtime {

enum class outcome {
  completed,
  terminal_event,
  step_size_underflow,
  non_finite,
  too_many_steps,
  singular_mass_matrix,
  too_many_events,
  event_storm,
  zeno,            // impacts accumulate: the run stops at the estimated accumulation time
};

const char* outcome_name(outcome o);

struct run_options {
  double t_start = 0;
  double t_end = 10;
  double sample_dt = 0.01;  // <= 0: one row per accepted step
  method integration = method::dop853;
  integrator_options integrator;
  std::size_t max_events = 1'000'000;
  // An event storm: this many consecutive events less than 1000 ulps of t apart.
  std::size_t storm_events = 20;
  // Zeno detection: a stop's impacts form a geometric sequence (flight times and rebound speeds
  // shrinking by consistent ratios) whose remaining tail is below zeno_tail * rtol * max(1, |t|).
  double zeno_tail = 100;
  // At a Zeno point: follow (hold the stop's guard at zero until its contact force changes
  // sign, then release) or stop the run there.
  bool zeno_follow = true;
};

struct run_result {
  outcome status = outcome::completed;
  std::string message;  // empty when completed
  double t_stop = 0;    // where the run ended
  std::size_t events = 0;
  integrator_stats stats;
  // For outcome::zeno: the event, how many impacts of its geometric sequence were resolved, the
  // estimated remainder t_inf − t_last and a bound on its error.
  std::size_t zeno_event = 0, zeno_impacts = 0;
  double zeno_remainder = 0, zeno_error = 0;
};

// Validates options; returns an empty string when they are usable, else what is wrong.
std::string check_run_options(const run_options& o);

// One row of the event log.
template <class Model>
struct event_record {
  using vector = typename lagrangian_system<Model>::vector;
  using controls = typename lagrangian_system<Model>::controls;
  std::size_t index = 0;  // 1, 2, ... over the run
  double time = 0;
  std::size_t event = 0;  // index into Model::event_names
  std::string label;      // the event's name, or "grazing:<name>"
  double energy_before = 0, energy_after = 0;
  vector y_before, y_after;
  controls u_before{}, u_after{};
  // For zeno:<event> rows: the impacts of the geometric sequence resolved before the limit, and
  // the estimated remainder t_inf − t_last.
  std::size_t zeno_impacts = 0;
  double zeno_remainder = 0;
};

namespace detail {

inline int sign_of(double x) { return x > 0 ? 1 : x < 0 ? -1 : 0; }

template <class Model>
class event_engine {
 public:
  using system_t = lagrangian_system<Model>;
  using vector = typename system_t::vector;
  static constexpr std::size_t K = Model::n_events;
  static constexpr int n = system_t::n;
  static constexpr int pieces = 4;  // per step, for crossings and touches inside a step

  explicit event_engine(system_t& s) : s_(s) {}

  void guards(double t, const vector& y, std::array<double, K>& g) const {
    Model::guards(t, y.data(), s_.u.data(), s_.p.data(), g.data());
  }
  void rates(double t, const vector& y, std::array<double, K>& r) const {
    vector dy;
    s_(t, y, dy);
    Model::guard_rates(t, y.data(), s_.u.data(), s_.p.data(), dy.data(), r.data());
  }

  // The side of each guard at (t, y): its sign, or its rate's where it is (nearly) zero.
  void sides(double t, const vector& y, std::array<int, K>& side) const {
    std::array<double, K> g{}, r{};
    guards(t, y, g);
    rates(t, y, r);
    for (std::size_t k = 0; k < K; ++k) side[k] = side_of(g[k], r[k], t);
  }

  static int side_of(double g, double rate, double t) {
    const double tiny = 1e3 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(t)) * std::abs(rate);
    if (std::abs(g) > tiny || rate == 0.0) return sign_of(g);
    return sign_of(rate);
  }

 private:
  system_t& s_;
};

// The configuration after a sudden move of the controls from u (in the system) to u_after,
// where no closed form was derived: dq/ds = −M(q, u(s))^-1 B(q, u(s)) (u_after − u) along
// u(s) = u + s (u_after − u), s in [0, 1], integrated with the 8(5,3) pair at tight tolerance.
// The right-hand side dq/ds of a sudden control move (see move_configuration).
template <class Model>
struct move_path {
  static constexpr int n = static_cast<int>(Model::n_coordinates);
  static constexpr int nc = static_cast<int>(Model::n_controls);
  static constexpr int dimension = n;
  using vector = Eigen::Matrix<double, n, 1>;
  const lagrangian_system<Model>* s;
  double t;
  typename lagrangian_system<Model>::controls u0, u1;
  void operator()(double sigma, const vector& q, vector& dq) const {
    typename lagrangian_system<Model>::controls u{};
    for (std::size_t c = 0; c < Model::n_controls; ++c) u[c] = u0[c] + sigma * (u1[c] - u0[c]);
    typename lagrangian_system<Model>::vector y = lagrangian_system<Model>::vector::Zero();
    y.template head<n>() = q;
    Eigen::Matrix<double, n, n> M;
    Model::mass_matrix(t, y.data(), u.data(), s->p.data(), M.data());
    Eigen::Matrix<double, n, nc, (nc > 1 ? Eigen::RowMajor : Eigen::ColMajor)> B;
    Model::control_coupling(t, y.data(), u.data(), s->p.data(), B.data());
    Eigen::Matrix<double, nc, 1> du;
    for (std::size_t c = 0; c < Model::n_controls; ++c) du[static_cast<Eigen::Index>(c)] = u1[c] - u0[c];
    dq = -spd_solver<n>(M).solve(B * du);
  }
};

// The configuration after a sudden move of the controls from u (in the system) to u_after,
// where no closed form was derived: dq/ds = −M(q, u(s))^-1 B(q, u(s)) (u_after − u) along
// u(s) = u + s (u_after − u), s in [0, 1], integrated with the 8(5,3) pair at tight tolerance.
template <class Model>
Eigen::Matrix<double, static_cast<int>(Model::n_coordinates), 1> move_configuration(
    const lagrangian_system<Model>& s, double t, const typename lagrangian_system<Model>::vector& y,
    const typename lagrangian_system<Model>::controls& u_after) {
  constexpr int n = static_cast<int>(Model::n_coordinates);
  using path = move_path<Model>;
  const path p{&s, t, s.u, u_after};
  integrator_options o;
  o.rtol = o.atol = 1e-13;
  integrator<path, dop853_stages> ode(p, o);
  ode.start(0.0, y.template head<n>(), 1.0);
  while (ode.step() == step_status::accepted) {
  }
  return ode.y();
}

}  // namespace detail

// Sink: void(double t, const vector& y, const controls& u) for each sample, in increasing t.
// Log: void(const event_record<Model>&) for each event applied or observed, and each grazing.
template <class Model, template <class> class Stages, class Sink, class Log>
run_result simulate_with(const lagrangian_system<Model>& initial_system,
                         const typename lagrangian_system<Model>::vector& y0,
                         const run_options& options, Sink&& sink, Log&& log) {
  using system_t = lagrangian_system<Model>;
  using vector = typename system_t::vector;
  constexpr std::size_t K = Model::n_events;
  constexpr int n = system_t::n;
  system_t system = initial_system;  // controls change at events
  run_result result;
  result.t_stop = options.t_start;
  if (!system.mass_matrix_positive_definite(options.t_start, y0)) {
    result.status = outcome::singular_mass_matrix;
    result.message = "the mass matrix is singular or not positive definite at the initial state";
    return result;
  }
  integrator<system_t, Stages> ode(system, options.integrator);
  ode.start(options.t_start, y0, options.t_end);
  const double dt = options.sample_dt;
  std::size_t next_sample = 1;
  vector y;
  auto emit = [&](double t, const vector& state, const typename system_t::controls& u) {
    const double lambda = system.contact.active ? system.contact_force(t, state) : 0.0;
    if constexpr (std::is_invocable_v<Sink&, double, const vector&, const typename system_t::controls&, double>)
      sink(t, state, u, lambda);
    else
      sink(t, state, u);
  };
  auto controls_now = [&](double t) {
    typename system_t::controls value{}, rate{}, acceleration{};
    system.controls_at(t, value, rate, acceleration);
    return value;
  };
  auto samples_before = [&](double t_limit, bool inclusive) {
    if (dt <= 0) return;
    while (true) {
      const double ts = options.t_start + static_cast<double>(next_sample) * dt;
      if (ts > t_limit || (!inclusive && ts >= t_limit) || ts >= options.t_end) break;
      ode.dense(ts, y);
      emit(ts, y, controls_now(ts));
      ++next_sample;
    }
  };

  emit(options.t_start, y0, system.u);
  detail::event_engine<Model> engine(system);
  int contact_side = 0;  // the allowed side of the stop in contact
  std::array<int, K> side{};
  if constexpr (K > 0) engine.sides(options.t_start, y0, side);
  std::size_t storm_run = 0;
  // Guard values and rates at the end of the last step scanned without events.
  double t_carry = std::numeric_limits<double>::quiet_NaN();
  std::array<double, K> g_carry{}, r_carry{};
  // Per stop event: times and rebound speeds of its consecutive firings.
  std::array<std::vector<std::pair<double, double>>, K> firings{};
  double last_event_time = -std::numeric_limits<double>::infinity();
  // The stop last released from and when: the body leaves it with zero velocity towards it, up
  // to a rounding residue of either sign, which is no touch of the stop.
  std::size_t released_from = K;
  double released_at = -std::numeric_limits<double>::infinity();
  bool stopped = false;

  while (!stopped) {
    const step_status st = ode.step();
    if (st == step_status::finished) {
      if constexpr (Model::n_controls > 0) {
        if (system.move.active && ode.t() < options.t_end) {
          // The end of a finite-time move: the controls stay at their new values.
          samples_before(ode.t(), false);
          system.u = system.move.to;
          system.move.active = false;
          const vector state = ode.y();
          ode.restart(ode.t(), state, ode.next_step_size(), options.t_end);
          if constexpr (K > 0) engine.sides(ode.t(), state, side);
          continue;
        }
      }
      break;
    }
    if (st != step_status::accepted) {
      std::ostringstream m;
      m.precision(17);
      switch (st) {
        case step_status::step_size_underflow:
          result.status = outcome::step_size_underflow;
          m << "step size underflow at t = " << ode.t() << " (step " << ode.next_step_size() << ")";
          break;
        case step_status::non_finite:
          result.status = outcome::non_finite;
          m << "the state or its derivative became NaN or infinite after t = " << ode.t();
          break;
        default:
          result.status = outcome::too_many_steps;
          m << "more than " << options.integrator.max_steps << " steps before t = " << ode.t();
          break;
      }
      result.message = m.str();
      break;
    }

    bool moving = false;
    if constexpr (Model::n_controls > 0) moving = system.move.active;
    if constexpr (K > 0) if (!moving) {
      // Scan (a, b] of this step for the earliest crossing or touch of any guard.
      double a = ode.t_previous();
      const double b = ode.t();
      bool restarted = false;
      while (!restarted && !stopped) {
        struct found {
          double time;
          std::size_t k;
          bool grazing;
        };
        std::optional<found> first;
        auto guard_at = [&](std::size_t k, double t) {
          ode.dense(t, y);
          std::array<double, K> g{};
          engine.guards(t, y, g);
          return g[k];
        };
        auto rate_at = [&](std::size_t k, double t) {
          ode.dense(t, y);
          std::array<double, K> r{};
          engine.rates(t, y, r);
          return r[k];
        };
        // Locates the sign change of f in [lo, hi] (f(lo) on side s, f(hi) not) to a few ulps;
        // returns the right end (the first point on the far side or at zero).
        auto locate = [&](auto&& f, double lo, double hi, int s) {
          double flo = f(lo), fhi = f(hi);
          for (int it = 0; it < 200; ++it) {
            if (!(hi - lo > 2 * std::numeric_limits<double>::epsilon() * std::max(std::abs(lo), std::abs(hi)) &&
                  hi - lo > std::numeric_limits<double>::min()))
              break;
            // Illinois-style secant with a bisection every third iteration.
            double mid = (it % 3 == 2 || flo == fhi) ? 0.5 * (lo + hi) : hi - fhi * (hi - lo) / (fhi - flo);
            if (!(mid > lo && mid < hi)) mid = 0.5 * (lo + hi);
            if (!(mid > lo && mid < hi)) break;
            const double fm = f(mid);
            if (detail::sign_of(fm) == s) {
              lo = mid;
              flo = fm;
            } else {
              hi = mid;
              fhi = fm;
            }
          }
          return hi;
        };
        std::array<double, K> g_prev{}, r_prev{};
        double t_prev_piece = a;
        if (a == t_carry) {
          // The previous step ended here with nothing to apply: its last values still hold.
          g_prev = g_carry;
          r_prev = r_carry;
        } else {
          ode.dense(a, y);
          engine.guards(a, y, g_prev);
          engine.rates(a, y, r_prev);
        }
        for (int piece = 1; piece <= detail::event_engine<Model>::pieces && !first; ++piece) {
          const double tp = piece == detail::event_engine<Model>::pieces
                                ? b
                                : a + (b - a) * piece / detail::event_engine<Model>::pieces;
          if (!(tp > t_prev_piece)) continue;
          std::array<double, K> g{}, r{};
          ode.dense(tp, y);
          engine.guards(tp, y, g);
          engine.rates(tp, y, r);
          for (std::size_t k = 0; k < K; ++k) {
            const int s = side[k];
            if (s == 0) continue;
            std::optional<found> here;
            if (detail::sign_of(g[k]) != s) {
              double lo = t_prev_piece;
              if (detail::sign_of(g_prev[k]) != s) {
                // The piece starts numerically on the far side (a guard at zero after an event,
                // its side taken from the rate): the crossing follows the turn of g, if any.
                lo = -1;
                if (r_prev[k] * s > 0 && r[k] * s < 0) {
                  const double tm = locate([&](double t) { return rate_at(k, t); }, t_prev_piece, tp, s);
                  if (detail::sign_of(guard_at(k, tm)) == s) lo = tm;
                }
              }
              if (lo >= 0) {
                const double tc = locate([&](double t) { return guard_at(k, t); }, lo, tp, s);
                here = found{tc, k, false};
              }
            } else if (r_prev[k] * s < 0 && r[k] * s > 0 && !(k == released_from && t_prev_piece == released_at)) {
              // Moving towards zero and away again: a minimum of |g| inside; find it.
              const double tm = locate([&](double t) { return rate_at(k, t); }, t_prev_piece, tp, -s);
              const double gm = guard_at(k, tm);
              const double tiny = 1e3 * std::numeric_limits<double>::epsilon() *
                                  std::max({1.0, std::abs(g_prev[k]), std::abs(g[k])});
              if (detail::sign_of(gm) != s && std::abs(gm) > tiny) {
                const double tc = locate([&](double t) { return guard_at(k, t); }, t_prev_piece, tm, s);
                here = found{tc, k, false};
              } else if (std::abs(gm) <= tiny) {
                here = found{tm, k, true};
              }
            }
            if (here && (!first || here->time < first->time)) first = here;
          }
          if (system.contact.active) {
            // Release where the contact force stops pushing the body onto the allowed side.
            auto push = [&](double t) {
              ode.dense(t, y);
              return contact_side * system.contact_force(t, y);
            };
            if (push(tp) <= 0 && push(t_prev_piece) > 0) {
              const double tr = locate(push, t_prev_piece, tp, 1);
              if (!first || tr < first->time) first = found{tr, K, false};
            }
          }
          g_prev = g;
          r_prev = r;
          t_prev_piece = tp;
        }
        if (!first) {
          t_carry = b;
          g_carry = g_prev;
          r_carry = r_prev;
          break;  // nothing more in this step
        }

        const double te = first->time;
        samples_before(te, false);
        ode.dense(te, y);
        if (first->k == K) {
          // Release: free flight again from the stop, on its allowed side.
          const std::size_t kc = system.contact.event;
          event_record<Model> rel;
          rel.index = ++result.events;
          rel.time = te;
          rel.event = kc;
          rel.label = std::string("release:") + Model::event_names[kc];
          rel.y_before = rel.y_after = y;
          rel.u_before = rel.u_after = system.u;
          rel.energy_before = rel.energy_after = system.energy(te, y);
          log(rel);
          system.contact.active = false;
          firings[kc].clear();
          released_from = kc;
          released_at = te;
          const vector state = y;
          ode.restart(te, state, ode.next_step_size(), options.t_end);
          engine.sides(te, state, side);
          side[kc] = contact_side;
          restarted = true;
          continue;
        }
        // Everything crossing within a few ulps of te is simultaneous, in model-file order.
        const double window = 8 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(te));
        std::array<bool, K> crossing{};
        crossing[first->k] = !first->grazing;
        if (first->grazing) {
          event_record<Model> rec;
          rec.index = ++result.events;
          rec.time = te;
          rec.event = first->k;
          rec.label = std::string("grazing:") + Model::event_names[first->k];
          rec.y_before = rec.y_after = y;
          rec.u_before = rec.u_after = system.u;
          rec.energy_before = rec.energy_after = system.energy(te, y);
          log(rec);
        }
        {
          std::array<double, K> g{};
          engine.guards(te, y, g);
          for (std::size_t k = 0; k < K; ++k)
            if (k != first->k && side[k] != 0 && detail::sign_of(g[k]) != side[k]) crossing[k] = true;
          // Crossings just after te, inside the window, are simultaneous too.
          if (te + window <= b) {
            vector y2;
            ode.dense(std::min(b, te + window), y2);
            std::array<double, K> g2{};
            engine.guards(te + window, y2, g2);
            for (std::size_t k = 0; k < K; ++k)
              if (side[k] != 0 && detail::sign_of(g2[k]) != side[k] && detail::sign_of(g[k]) == side[k])
                crossing[k] = true;
          }
        }
        vector state = y;
        bool changed = false;
        double t_restart = te;  // a Zeno point moves the restart to the accumulation time
        for (std::size_t k = 0; k < K && !stopped; ++k) {
          if (!crossing[k]) continue;
          const int from = side[k];
          const int dir = Model::event_directions[k];
          const bool rising = from < 0;
          if ((dir == 1 && !rising) || (dir == -1 && rising)) continue;
          if (Model::event_has_condition[k] &&
              !Model::event_condition(k, te, state.data(), system.u.data(), system.p.data()))
            continue;
          event_record<Model> rec;
          rec.index = ++result.events;
          rec.time = te;
          rec.event = k;
          rec.label = Model::event_names[k];
          rec.y_before = state;
          rec.u_before = system.u;
          rec.energy_before = system.energy(te, state);
          vector after = state;
          auto u_after = system.u;
          bool starts_move = false;
          if constexpr (Model::n_controls > 0) if (Model::event_has_set[k] && Model::event_has_move[k]) {
            Model::event_controls(k, te, state.data(), system.u.data(), system.p.data(), u_after.data());
            const double duration = Model::event_move_duration(k, te, state.data(), system.u.data(), system.p.data());
            if (duration > 0) {
              system.move.active = true;
              system.move.t0 = te;
              system.move.duration = duration;
              system.move.from = system.u;
              system.move.to = u_after;
              starts_move = true;
            }
          }
          if constexpr (Model::n_controls > 0) if (Model::event_has_set[k] && !starts_move) {
            Model::event_controls(k, te, state.data(), system.u.data(), system.p.data(), u_after.data());
            Eigen::Matrix<double, n, 1> q_after = state.template head<n>();
            if (Model::event_configuration_jumps[k]) {
              if (Model::event_configuration_closed_form[k]) {
                Model::event_configuration(k, te, state.data(), system.u.data(), system.p.data(), q_after.data());
              } else {
                q_after = detail::move_configuration<Model>(system, te, state, u_after);
              }
            }
            // Momenta are continuous: M(q+, u+) q_dot+ = p- − c(q+, u+).
            std::array<double, n> p_before{}, c_after{};
            Model::momenta(te, state.data(), system.u.data(), system.p.data(), p_before.data());
            vector at_rest = vector::Zero();
            at_rest.template head<n>() = q_after;
            Model::momenta(te, at_rest.data(), u_after.data(), system.p.data(), c_after.data());
            Eigen::Matrix<double, n, n> M = Eigen::Matrix<double, n, n>::Zero();
            Model::mass_matrix(te, at_rest.data(), u_after.data(), system.p.data(), M.data());
            Eigen::Matrix<double, n, 1> rhs;
            for (int i = 0; i < n; ++i) rhs[i] = p_before[static_cast<std::size_t>(i)] - c_after[static_cast<std::size_t>(i)];
            after.template head<n>() = q_after;
            after.template tail<n>() = spd_solver<n>(M).solve(rhs);
          }
          if (Model::event_has_impact[k]) {
            // Newton's law along G = dg/dq: q_dot+ = q_dot- − (1+e)(G q_dot-) M^-1 G^T / (G M^-1 G^T).
            Eigen::Matrix<double, n, 1> G = Eigen::Matrix<double, n, 1>::Zero();
            Model::guard_gradient(k, te, after.data(), u_after.data(), system.p.data(), G.data());
            const double e = Model::event_restitution(k, te, after.data(), u_after.data(), system.p.data());
            Eigen::Matrix<double, n, n> M = Eigen::Matrix<double, n, n>::Zero();
            Model::mass_matrix(te, after.data(), u_after.data(), system.p.data(), M.data());
            const Eigen::Matrix<double, n, 1> w = spd_solver<n>(M).solve(G);
            const Eigen::Matrix<double, n, 1> v = after.template tail<n>();
            if (!(from * G.dot(v) < 0)) {
              // The normal velocity vanished or points away: impacts have accumulated (a Zeno
              // point); applying Newton's law would send the body through the stop.
              result.status = outcome::event_storm;
              std::ostringstream m;
              m.precision(17);
              m << "impacts of '" << Model::event_names[k] << "' accumulate at t = " << te
                << ": the normal velocity " << G.dot(v)
                << " no longer approaches the stop (a Zeno point); the run stops here";
              result.message = m.str();
              stopped = true;
              break;
            }
            after.template tail<n>() = v - (1 + e) * G.dot(v) / G.dot(w) * w;
          }
          if (Model::event_has_reset[k])
            Model::event_reset(k, te, state.data(), system.u.data(), system.p.data(), after.data());
          if (!starts_move) system.u = u_after;
          if ((Model::event_has_reset[k] || Model::event_has_impact[k]) && dir != 0) {
            // A stop (reset or impact with a direction) must send the motion back: if the state
            // it produced goes on through the guard, impacts have accumulated (a Zeno point) and
            // integrating on would pass through the stop.
            std::array<double, K> g_after{}, r_after{};
            engine.guards(te, after, g_after);
            engine.rates(te, after, r_after);
            if (detail::event_engine<Model>::side_of(g_after[k], r_after[k], te) == -from) {
              result.status = outcome::event_storm;
              std::ostringstream m;
              m.precision(17);
              m << "after '" << Model::event_names[k] << "' at t = " << te
                << " the motion goes on through its guard: impacts accumulate here (a Zeno point); "
                   "the run stops rather than pass through the stop";
              result.message = m.str();
              stopped = true;
              break;
            }
          }
          rec.y_after = after;
          rec.u_after = u_after;
          rec.energy_after = system.energy(te, after);
          state = after;
          if ((Model::event_has_reset[k] || Model::event_has_impact[k]) && dir != 0) {
            // Zeno: the firings of this stop, uninterrupted by others, shrinking geometrically.
            for (std::size_t j = 0; j < K; ++j)
              if (j != k) firings[j].clear();
            std::array<double, K> r_after{};
            engine.rates(te, after, r_after);
            auto& f = firings[k];
            f.emplace_back(te, std::abs(r_after[k]));
            if (f.size() > 6) f.erase(f.begin());
            if (f.size() == 6) {
              bool geometric = true;
              double rho_last = 0, rho_spread = 0;
              for (std::size_t i = 2; i < f.size(); ++i) {
                const double d0 = f[i - 1].first - f[i - 2].first, d1 = f[i].first - f[i - 1].first;
                const double rho = d1 / d0, sigma = f[i].second / f[i - 1].second;
                geometric = geometric && d0 > 0 && rho > 0 && rho < 0.999 && sigma > 0 && sigma < 0.999;
                if (i > 2) rho_spread = std::max(rho_spread, std::abs(rho - rho_last));
                rho_last = rho;
              }
              geometric = geometric && rho_spread <= 0.05 * rho_last;
              const double last_flight = f[5].first - f[4].first;
              const double remainder = last_flight * rho_last / (1 - rho_last);
              const double limit = options.zeno_tail * options.integrator.rtol * std::max(1.0, std::abs(te));
              if (geometric && remainder <= limit) {
                // Step to the limit: rebound speed zero (an M-orthogonal projection of the
                // velocity onto the stop's tangent space), configuration continuous.
                Eigen::Matrix<double, n, 1> G = Eigen::Matrix<double, n, 1>::Zero();
                vector probe = after;
                for (int i = 0; i < n; ++i) {
                  // dg/dq by the guard's rate along unit velocities (works for resets and impacts).
                  probe.template tail<n>().setZero();
                  probe[n + i] = 1.0;
                  vector dy;
                  system(te, probe, dy);
                  dy.template head<n>() = probe.template tail<n>();
                  std::array<double, K> rate{};
                  Model::guard_rates(te, probe.data(), system.u.data(), system.p.data(), dy.data(), rate.data());
                  vector rest = probe;
                  rest.template tail<n>().setZero();
                  vector dy0;
                  system(te, rest, dy0);
                  dy0.template head<n>().setZero();
                  std::array<double, K> rate0{};
                  Model::guard_rates(te, rest.data(), system.u.data(), system.p.data(), dy0.data(), rate0.data());
                  G[i] = rate[k] - rate0[k];
                }
                Eigen::Matrix<double, n, n> M;
                Model::mass_matrix(te, after.data(), system.u.data(), system.p.data(), M.data());
                const Eigen::Matrix<double, n, 1> w = spd_solver<n>(M).solve(G);
                const Eigen::Matrix<double, n, 1> v = after.template tail<n>();
                vector limit_state = after;
                limit_state.template tail<n>() = v - G.dot(v) / G.dot(w) * w;
                const double t_inf = te + remainder;
                event_record<Model> z;
                z.index = ++result.events;
                z.time = t_inf;
                z.event = k;
                z.label = std::string("zeno:") + Model::event_names[k];
                z.y_before = after;
                z.y_after = limit_state;
                z.u_before = z.u_after = system.u;
                z.energy_before = rec.energy_after;
                z.energy_after = system.energy(t_inf, limit_state);
                z.zeno_impacts = rec.index;
                z.zeno_remainder = remainder;
                log(rec);
                log(z);
                if (options.zeno_follow && Model::event_can_stick[k]) {
                  // Hold the guard at zero from the accumulation time on, unless the contact
                  // force would pull: then the body leaves at once.
                  state = limit_state;
                  t_restart = t_inf;
                  contact_side = from;
                  system.contact.active = true;
                  system.contact.event = k;
                  if (!(contact_side * system.contact_force(t_inf, limit_state) > 0)) {
                    system.contact.active = false;
                    event_record<Model> rel = z;
                    rel.index = ++result.events;
                    rel.label = std::string("release:") + Model::event_names[k];
                    rel.y_before = limit_state;
                    rel.energy_before = rel.energy_after;
                    rel.zeno_impacts = 0;
                    rel.zeno_remainder = 0;
                    log(rel);
                  }
                  f.clear();
                  changed = true;
                  break;
                }
                result.status = outcome::zeno;
                result.zeno_event = k;
                result.zeno_impacts = rec.index;
                result.zeno_remainder = remainder;
                result.zeno_error = remainder * rho_spread / (1 - rho_last);
                std::ostringstream m;
                m.precision(12);
                m << "impacts of '" << Model::event_names[k] << "' accumulate (Zeno) at t = " << t_inf
                  << " after " << rec.index << " events; estimated remainder " << remainder
                  << " (ratio " << rho_last << ", error below " << result.zeno_error << ")";
                result.message = m.str();
                result.t_stop = t_inf;
                result.stats = ode.stats();
                emit(t_inf, limit_state, system.u);
                return result;
              }
            }
          }
          changed = changed || !Model::event_is_observer[k];
          log(rec);
          // Storms and limits.
          if (te - last_event_time <= 125 * window) {
            if (++storm_run >= options.storm_events) {
              result.status = outcome::event_storm;
              std::ostringstream m;
              m.precision(17);
              m << options.storm_events << " events less than 1000 ulps apart up to t = " << te
                << ": events come faster than the integrator can resolve (last: " << Model::event_names[k] << ")";
              result.message = m.str();
              stopped = true;
            }
          } else {
            storm_run = 0;
          }
          last_event_time = te;
          if (!stopped && result.events >= options.max_events) {
            result.status = outcome::too_many_events;
            result.message = "more than --max-events = " + std::to_string(options.max_events) + " events";
            stopped = true;
          }
          if (!stopped && Model::event_terminal[k]) {
            result.status = outcome::terminal_event;
            result.message = std::string("terminal event '") + Model::event_names[k] + "'";
            stopped = true;
          }
        }
        if (stopped) {
          result.t_stop = te;
          result.stats = ode.stats();
          emit(te, state, system.u);
          return result;
        }
        if (changed) {
          // Restart the integration from the post-event state.
          if (t_restart >= options.t_end) {
            result.t_stop = t_restart;
            result.stats = ode.stats();
            emit(t_restart, state, system.u);
            return result;
          }
          double end = options.t_end;
          if constexpr (Model::n_controls > 0)
            if (system.move.active) end = std::min(end, system.move.t0 + system.move.duration);
          ode.restart(t_restart, state, ode.next_step_size(), end);
          engine.sides(t_restart, state, side);
          if (system.contact.active) side[system.contact.event] = 0;  // held at zero
          restarted = true;
        } else {
          // Nothing changed the state: go on scanning the rest of the step.
          std::array<double, K> g{}, r{};
          engine.guards(te, y, g);
          engine.rates(te, y, r);
          for (std::size_t k = 0; k < K; ++k)
            if (crossing[k] || (first->grazing && k == first->k))
              side[k] = first->grazing && k == first->k ? side[k] : detail::event_engine<Model>::side_of(g[k], r[k], te);
          a = te;
          if (!(a < b)) break;
        }
      }
      if (restarted) continue;
    }
    samples_before(ode.t(), false);
    if (dt <= 0 && ode.t() < options.t_end) emit(ode.t(), ode.y(), system.u);
  }
  result.t_stop = ode.t();
  result.stats = ode.stats();
  // Always a last row where the run ended (t_end when completed).
  emit(ode.t(), ode.y(), system.u);
  return result;
}

template <class Model, class Sink, class Log>
run_result simulate(const lagrangian_system<Model>& system,
                    const typename lagrangian_system<Model>::vector& y0, const run_options& options,
                    Sink&& sink, Log&& log) {
  if (options.integration == method::dopri5)
    return simulate_with<Model, dopri5_stages>(system, y0, options, sink, log);
  return simulate_with<Model, dop853_stages>(system, y0, options, sink, log);
}

// Without an event log; the sink may take (t, y) or (t, y, u).
template <class Model, class Sink>
run_result simulate(const lagrangian_system<Model>& system,
                    const typename lagrangian_system<Model>::vector& y0, const run_options& options,
                    Sink&& sink) {
  auto adapted = [&](double t, const auto& y, const auto& u) {
    if constexpr (std::is_invocable_v<Sink&, double, decltype(y), decltype(u)>) sink(t, y, u);
    else sink(t, y);
  };
  return simulate(system, y0, options, adapted, [](const auto&) {});
}

}  // namespace elgen::runtime
