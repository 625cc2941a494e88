#pragma once
// The geometry of a model's guards, as the event engine needs it: values, rates and rounding
// bounds for the scanner; for a stop (a guard of q and t) its gradient G = dg/dq, the relative
// normal velocity v = dg/dt = G q_dot + dg/dt|explicit (a moving stop has dg/dt|explicit != 0),
// the normal acceleration of the free motion; and the contact mode's projections:
//   limit_velocity:  q_dot -> q_dot − v D / (G D)   (v = 0, the Zeno limit),
//   project_onto:    q -> q − g D / (G D) (Newton), then limit_velocity,
// so that a contact holds g = 0 and dg/dt = 0 including the stop's own motion. D is the stop's
// law (lagrangian_system::stop_direction): M^-1 G^T for an impact, the direction of its own
// velocity changes for a reset; so the summed effect of an accumulating tail of impacts, the
// normal velocity removed along D, is the tail's under the event's own law.

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

#include "elgen/runtime/complementarity.hpp"
#include "elgen/runtime/events/guard_scan.hpp"
#include "elgen/runtime/system.hpp"

namespace elgen::runtime {

// eps times the guard's scale (generated: sum |term| + sum |x dg/dx|) times this bounds the
// rounding error of a guard evaluated in double precision (a few operations per term, and the
// rounding of the state and of t it reads).
inline constexpr double guard_rounding_factor = 16;

template <class Model>
class guard_geometry {
 public:
  using system_t = lagrangian_system<Model>;
  using vector = typename system_t::vector;
  using controls = typename system_t::controls;
  static constexpr std::size_t K = shape<Model>::events;  // the per-event arrays' length
  static constexpr int n = system_t::n;
  using coordinates = typename system_t::coordinates;

  explicit guard_geometry(const system_t& s) : s_(s), needs_motion_(needs_motion(s.model)) {}

  // The controls at t (they move only during a finite-time move).
  controls controls_at(double t) const {
    controls u{}, ud{}, udd{};
    s_.controls_at(t, u, ud, udd);
    return u;
  }

  // Everything the scanner samples at (t, y); push: each held stop's force towards its side.
  void values(double t, const vector& y, guard_values<K>& v) const {
    if constexpr (K > 0) {
      vector dy;
      if (s_.contact.active()) {
        typename system_t::held_solution held;
        held_motion(t, y, dy, held);
        values_along(t, y, dy, v);
        pushes(t, y, dy, held, v);
        return;
      }
      if (needs_motion_)
        s_(t, y, dy);
      else
        velocities_only(y, dy);
      values_along(t, y, dy, v);
    }
  }

  // The guards' values, rates (along dy = dy/dt), bounds and accelerations at (t, y); no pushes.
  void values_along(double t, const vector& y, const vector& dy, guard_values<K>& v) const {
    controls u{}, ud{}, udd{}, uddd{};
    s_.controls_at(t, u, ud, udd, &uddd);
    s_.model.guards(t, y.data(), u.data(), s_.p.data(), ud.data(), udd.data(), v.g.data());
    s_.model.guard_rates(t, y.data(), u.data(), s_.p.data(), dy.data(), ud.data(), udd.data(), uddd.data(),
                         v.rate.data());
    s_.model.guard_scales(t, y.data(), u.data(), s_.p.data(), ud.data(), udd.data(), v.bound.data());
    const std::size_t count = std::min<std::size_t>(s_.model.n_events, K);  // (an erased model's K is a maximum)
    for (std::size_t k = 0; k < count; ++k)
      v.bound[k] *= guard_rounding_factor * std::numeric_limits<double>::epsilon();
    accelerations(t, y, u, ud, udd, dy, v);
    std::fill_n(v.push.begin(), count, 0.0);
    std::fill_n(v.push_rate.begin(), count, 0.0);
  }

  // Whether sampling the guards needs the equations of motion: a guard's rate reads the
  // accelerations, or a moving stop's d2g/dt2 is watched (else a sample costs no evaluation).
  static bool needs_motion(const Model& model) {
    bool moving_stop = false;
    for (std::size_t k = 0; k < model.n_events; ++k)
      moving_stop = moving_stop || (model.event_can_stick[k] && model.event_guard_moves[k]);
    return model.guard_rates_read_accelerations || moving_stop;
  }

  // dy/dt where nothing reads the accelerations: the velocities, the accelerations NaN.
  void velocities_only(const vector& y, vector& dy) const {
    const int m = s_.coordinate_count();
    dy = s_.zero_state();
    leading<n>(dy, m) = trailing<n>(y, m);
    trailing<n>(dy, m).setConstant(std::numeric_limits<double>::quiet_NaN());
  }

  // dy/dt in contact and the held forces, from one solve (what s_(t, y, dy) computes in contact).
  void held_motion(double t, const vector& y, vector& dy, typename system_t::held_solution& held) const {
    const int m = s_.coordinate_count();
    dy = s_.zero_state();
    leading<n>(dy, m) = trailing<n>(y, m);
    coordinates q_ddot = s_.zero_coordinates();
    s_.contact_force(t, y, &q_ddot, nullptr, &held);
    trailing<n>(dy, m) = q_ddot;
  }

  // d2g/dt2 along the motion (dy/dt = dy) of each moving stop's guard of q and t: G q_ddot +
  // curvature (NaN for the others: a fixed stop's guard is resolved by its rate alone).
  void accelerations(double t, const vector& y, const controls& u, const controls& ud, const controls& udd,
                     const vector& dy, guard_values<K>& v) const {
    const int m = s_.coordinate_count();
    for (std::size_t k = 0; k < s_.model.n_events && k < K; ++k) {
      v.acceleration[k] = std::numeric_limits<double>::quiet_NaN();
      if (!s_.model.event_can_stick[k] || !s_.model.event_guard_moves[k]) continue;
      coordinates G = s_.zero_coordinates();
      s_.model.guard_gradient(k, t, y.data(), u.data(), s_.p.data(), G.data());
      v.acceleration[k] = ordered_dot(G, trailing<n>(dy, m)) +
                          s_.model.guard_curvature(k, t, y.data(), u.data(), s_.p.data(), ud.data(), udd.data());
    }
  }

  // Each held stop's force towards its allowed side (`now`: the solve at (t, y)), and its rate
  // along the flow (lagrangian_system::held_force_rates: the scanner's shape test needs a few
  // digits of it).
  void pushes(double t, const vector& y, const vector& dy, const typename system_t::held_solution& now,
              guard_values<K>& v) const {
    typename system_t::contact_forces rate{};
    s_.held_force_rates(t, y, dy, now, rate);
    for (std::size_t i = 0; i < s_.contact.count; ++i) {
      const std::size_t k = s_.contact.events[i];
      const int side = s_.contact.sides[i];
      if (k >= K) continue;
      v.push[k] = side * now.lambda[i];
      v.push_rate[k] = side * rate[i];
    }
  }

  double guard(std::size_t k, double t, const vector& y) const {
    std::array<double, K> g{};
    controls u{}, ud{}, udd{};
    s_.controls_at(t, u, ud, udd);
    s_.model.guards(t, y.data(), u.data(), s_.p.data(), ud.data(), udd.data(), g.data());
    return g[k];
  }

  double bound(std::size_t k, double t, const vector& y) const {
    std::array<double, K> b{};
    controls u{}, ud{}, udd{};
    s_.controls_at(t, u, ud, udd);
    s_.model.guard_scales(t, y.data(), u.data(), s_.p.data(), ud.data(), udd.data(), b.data());
    return guard_rounding_factor * std::numeric_limits<double>::epsilon() * b[k];
  }

  coordinates gradient(std::size_t k, double t, const vector& y) const {
    coordinates G = s_.zero_coordinates();
    const controls u = controls_at(t);
    s_.model.guard_gradient(k, t, y.data(), u.data(), s_.p.data(), G.data());
    return G;
  }

  // dg/dt of a guard of q and t at (t, y): G q_dot + dg/dt|explicit.
  double normal_velocity(std::size_t k, double t, const vector& y) const {
    controls u{}, ud{}, udd{}, uddd{};
    s_.controls_at(t, u, ud, udd, &uddd);
    const int m = s_.coordinate_count();
    vector dy = s_.zero_state();
    leading<n>(dy, m) = trailing<n>(y, m);  // a guard of q and t reads no q_ddot
    std::array<double, K> r{};
    s_.model.guard_rates(t, y.data(), u.data(), s_.p.data(), dy.data(), ud.data(), udd.data(), uddd.data(), r.data());
    return r[k];
  }

  // d²g/dt² of the free motion (no contact force) at (t, y).
  double normal_acceleration(std::size_t k, double t, const vector& y) const {
    system_t free = s_;
    free.contact.clear();
    vector dy;
    free(t, y, dy);
    const coordinates G = gradient(k, t, y);
    controls u{}, ud{}, udd{};
    s_.controls_at(t, u, ud, udd);
    const double gamma = s_.model.guard_curvature(k, t, y.data(), u.data(), s_.p.data(), ud.data(), udd.data());
    return ordered_dot(G, trailing<n>(dy, s_.coordinate_count())) + gamma;
  }

  // M^-1 G^T / (G M^-1 G^T): the direction of an impulse along the guard's normal, scaled so
  // that G times it is 1.
  coordinates impulse_direction(std::size_t k, double t, const vector& y) const {
    typename system_t::matrix M = s_.new_matrix();
    const controls u = controls_at(t);
    s_.model.mass_matrix(t, y.data(), u.data(), s_.p.data(), M.data());
    const coordinates G = gradient(k, t, y);
    const coordinates w = spd_solver<n, system_t::max_n>(M).solve(G);
    return w / ordered_dot(G, w);
  }

  // The direction of stop k's law, D / (G D) (impulse_direction for an impact).
  coordinates law_direction(std::size_t k, double t, const vector& y) const {
    if (!s_.reset_law(k)) return impulse_direction(k, t, y);
    typename system_t::matrix M = s_.new_matrix();
    const controls u = controls_at(t);
    s_.model.mass_matrix(t, y.data(), u.data(), s_.p.data(), M.data());
    const coordinates G = gradient(k, t, y);
    const coordinates D = s_.stop_direction(k, t, y, G, spd_solver<n, system_t::max_n>(M).solve(G));
    return D / ordered_dot(G, D);
  }

  // The Zeno limit: the relative normal velocity removed along the stop's law.
  vector limit_velocity(std::size_t k, double t, const vector& y) const {
    vector out = y;
    trailing<n>(out, s_.coordinate_count()) -= normal_velocity(k, t, y) * law_direction(k, t, y);
    return out;
  }

  // Back onto g = 0 (a few Newton steps along the law's direction) and dg/dt = 0.
  // The positions alone onto every held stop at once (g_i = 0), the velocities as they are: a
  // state that leaves some of them (a joint jump's separation) put back on them.
  vector positions_onto_held(double t, const vector& y) const {
    const auto& c = s_.contact;
    vector out = y;
    const int m = s_.coordinate_count();
    for (int it = 0; it < 3; ++it) {
      std::array<double, max_complementarity_size> r{};
      bool zero = true;
      for (std::size_t i = 0; i < c.count; ++i) {
        r[i] = c.sides[i] * guard(c.events[i], t, out);
        zero = zero && r[i] == 0.0;
      }
      if (zero) break;
      leading<n>(out, m) -= held_correction(t, out, r);
    }
    return out;
  }

  vector project_onto(std::size_t k, double t, const vector& y) const {
    vector out = y;
    for (int it = 0; it < 3; ++it) {
      const double g = guard(k, t, out);
      if (g == 0.0) break;
      leading<n>(out, s_.coordinate_count()) -= g * law_direction(k, t, out);
    }
    return limit_velocity(k, t, out);
  }

  // The stops `stops` (count c): A_ij = s_i G_i D_j s_j at (t, y), and D_i s_i (D of the stop's
  // law: M^-1 G_i^T for an impact, when A is symmetric).
  struct coupling {
    std::array<double, max_complementarity_size * max_complementarity_size> A{};
    std::array<coordinates, max_complementarity_size> w;
    bool symmetric = true;
  };
  coupling couple(const std::size_t* stops, const int* sides, std::size_t c, double t, const vector& y) const {
    coupling out;
    typename system_t::matrix M = s_.new_matrix();
    const controls u = controls_at(t);
    s_.model.mass_matrix(t, y.data(), u.data(), s_.p.data(), M.data());
    const spd_solver<n, system_t::max_n> solver(M);
    std::array<coordinates, max_complementarity_size> G;
    for (std::size_t i = 0; i < c; ++i) {
      G[i] = sides[i] * gradient(stops[i], t, y);
      out.w[i] = s_.stop_direction(stops[i], t, y, G[i], solver.solve(G[i]));
      out.symmetric = out.symmetric && !s_.reset_law(stops[i]);
    }
    for (std::size_t i = 0; i < c; ++i)
      for (std::size_t j = 0; j < c; ++j) out.A[i + c * j] = ordered_dot(G[i], out.w[j]);
    return out;
  }

  // Onto every held stop at once (g_i = 0, then dg_i/dt = 0) along the stops' laws (for
  // impacts the M-orthogonal projection); with one stop held, project_onto.
  vector project_onto_held(double t, const vector& y) const {
    const auto& c = s_.contact;
    if (c.count == 1) return project_onto(c.events[0], t, y);
    vector out = positions_onto_held(t, y);
    const int m = s_.coordinate_count();
    std::array<double, max_complementarity_size> v{};
    for (std::size_t i = 0; i < c.count; ++i) v[i] = c.sides[i] * normal_velocity(c.events[i], t, out);
    trailing<n>(out, m) -= held_correction(t, out, v);
    return out;
  }

 private:
  // sum_i D_i s_i x_i with A x = r (A of the held stops): the change of q or q_dot along the
  // stops' laws (for impacts the least M-norm one) that changes their s_i g_i (or rates) by r.
  coordinates held_correction(double t, const vector& y, const std::array<double, max_complementarity_size>& r) const {
    const auto& c = s_.contact;
    const coupling k = couple(c.events.data(), c.sides.data(), c.count, t, y);
    std::array<double, max_complementarity_size> minus_r{}, x{};
    for (std::size_t i = 0; i < c.count; ++i) minus_r[i] = -r[i];
    solve_held(k.A.data(), minus_r.data(), static_cast<int>(c.count), x.data(), k.symmetric);
    coordinates d = s_.zero_coordinates();
    for (std::size_t i = 0; i < c.count; ++i) d += x[i] * k.w[i];
    return d;
  }

 private:
  const system_t& s_;
  bool needs_motion_;
};

}  // namespace elgen::runtime
