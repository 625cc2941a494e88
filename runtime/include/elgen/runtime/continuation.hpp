#pragma once
// Branches of periodic orbits: pseudo-arclength continuation of a fixed point of the K-th return
// map (periodic_orbit.hpp) in one parameter, with its multipliers at every point and the
// bifurcations between points located.
//
//   unknowns:    Z = (X, lambda / scale), X the section point (with its time for models with
//                explicit time), scale = |TO - FROM| (so that the parameter's range has length 1).
//   residual:    G(Z) = P(X; lambda) - X - (0, T), P the K-th return map.
//   predictor:   Z + h tau, tau the unit tangent (first: the kernel of [D - I, G_lambda] oriented
//                towards TO; then the secant through the last two points).
//   corrector:   Newton's method on [G(Z); tau . (Z - Z_pred)] = 0 with the Jacobian
//                [[D - I, G_lambda], [tau^T]]: D from the linearization, G_lambda by central
//                differences in lambda (taken once per point: a chord in that column; the
//                converged point satisfies G = 0 to Newton's tolerance whatever the column's error).
//   step:        longer after a corrector that converged in a few iterations, shorter after one
//                that needed many, halved when it failed (down to step_min: the branch ends there).
//   bifurcations between two points, by test functions of the multipliers mu_i:
//                fold             prod (mu_i - 1)           changes sign (a multiplier through +1)
//                period doubling  prod (mu_i + 1)           changes sign (through -1)
//                Neimark-Sacker   prod_{i<j} (mu_i mu_j - 1) changes sign with a complex pair on
//                                 the circle (a pair of real multipliers whose product passes 1 is
//                                 no bifurcation: a neutral saddle, not labelled)
//                each located by regula falsi (Illinois) along the secant, the corrected point
//                inserted in the branch with its label.
//   switching:   at a period doubling (when asked) the branch goes on along the doubled one: the
//                2K-th return map's fixed points, from the doubling point along the eigenvector of
//                the multiplier -1 (the doubled branch's tangent there, the parameter's component 0).
//   grazing:     a stop the orbit does not hit has a clearance (its guard's smallest value on
//                its allowed side along the orbit, by a sampled run); where the branch cannot go
//                on (no corrected point, or the orbit's events change) and a clearance heads to
//                zero, the grazing point is extrapolated from the last two points and the branch
//                ends there (it is not followed through the grazing yet).

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "elgen/runtime/dense_algebra.hpp"
#include "elgen/runtime/periodic_orbit.hpp"

namespace elgen::runtime {

struct continuation_options {
  orbit_options orbit;        // the section, K, T, integration and Newton's tolerance
  std::size_t parameter = 0;  // the continued parameter's index in p (or in u, with `control`)
  // The continued value is a control's (held between events; an event that sets it makes the
  // orbits' controls differ from the start, and no orbit is found), not a parameter's.
  bool control = false;
  double from = 0, to = 1;  // its range: the branch starts at FROM and ends where it leaves the range
  double step = 0.02;       // the first arclength step, in units of the range (|TO - FROM| = 1)
  double step_min = 1e-6;   // shorter steps end the branch
  double step_max = 0.1;    // the longest step
  std::size_t max_points = 2000;
  std::size_t corrector_iterations = 8;
  // At the first period doubling go on along the doubled branch (2K returns, period 2T).
  bool switch_at_doubling = false;
  // A model with explicit time whose forcing's period changes with the parameter: the orbit's
  // period is orbit.period (its value at FROM) times (parameter / FROM)^period_exponent: -1 for
  // a forcing frequency (sin(w t)), 1 for a forcing period; 0: fixed.
  int period_exponent = 0;
};

struct branch_point {
  double parameter = 0;
  std::vector<double> state;  // y just after the section event
  double t_section = 0;       // its time (models with explicit time)
  double period = 0;
  std::size_t returns = 1;  // K of the return map the point is a fixed point of
  std::vector<std::complex<double>> multipliers;
  std::string stability;  // stable, unstable, neutral (periodic_orbit.hpp)
  bool stable = false;
  std::string label;           // "", fold, period_doubling, neimark_sacker, end
  std::size_t iterations = 0;  // corrector iterations
  // Each of the orbit's K returns to the section in time order: its time (from the start of the
  // period for an autonomous model), then the state just after it (the last is `state`).
  std::vector<std::vector<double>> section_points;
};

struct branch_result {
  bool started = false;   // the orbit at FROM was found
  std::string message;    // how the branch ended: TO reached, the range left, or why it stopped
  bool reached = false;   // it ended at TO (or at FROM after turning back: left the range)
  bool switched = false;  // it went on along a doubled branch at a period doubling
  std::vector<branch_point> points;
};

namespace detail {

template <class Model>
using branch_vector = Eigen::Matrix<double, tangent_dimension<Model> + 1, 1>;
template <class Model>
using branch_matrix = Eigen::Matrix<double, tangent_dimension<Model> + 1, tangent_dimension<Model> + 1>;

// One point of the continuation: Z, the return map there and what follows from it.
template <class Model>
struct branch_state {
  branch_vector<Model> Z;
  return_map_value<Model> map;
  double residual = 0;
  std::vector<std::complex<double>> multipliers;
  // Each stop's smallest guard value on its allowed side along the orbit (NaN for the other
  // events and for stops the orbit hits): a grazing is where one reaches zero.
  std::vector<double> clearance;
  std::size_t iterations = 0;
};

// The test functions of the multipliers (the header's table), in this order.
enum test_function { fold_test = 0, period_doubling_test = 1, neimark_sacker_test = 2 };
constexpr const char* test_labels[] = {"fold", "period_doubling", "neimark_sacker"};

inline double test_value(const std::vector<std::complex<double>>& mu, int which) {
  std::complex<double> product = 1.0;
  if (which == fold_test || which == period_doubling_test) {
    const double shift = which == fold_test ? -1.0 : 1.0;
    for (const auto& m : mu) product *= m + shift;
  } else {
    for (std::size_t i = 0; i < mu.size(); ++i)
      for (std::size_t j = i + 1; j < mu.size(); ++j) product *= mu[i] * mu[j] - 1.0;
  }
  return product.real();  // (complex pairs contribute |.|^2: the product is real)
}

// A complex pair on the unit circle to within `band` (a Neimark-Sacker point, not a neutral saddle).
inline bool has_complex_pair_on_circle(const std::vector<std::complex<double>>& mu, double band) {
  for (const auto& m : mu)
    if (std::abs(m.imag()) > std::sqrt(band) && std::abs(std::abs(m) - 1.0) <= std::sqrt(band)) return true;
  return false;
}

template <class Model>
class continuer {
 public:
  static constexpr int d = tangent_dimension<Model>;
  static constexpr int N = static_cast<int>(Model::n_state);
  using Z_t = branch_vector<Model>;
  using X_t = tangent_vector<Model>;

  continuer(const lagrangian_system<Model>& s, const continuation_options& o)
      : system_(s), o_(o), scale_(std::abs(o.to - o.from)), direction_(o.to >= o.from ? 1.0 : -1.0) {}

  // The orbit's period at `parameter` (models with explicit time; continuation_options).
  double period_at(double parameter) const {
    return o_.period_exponent == 0 ? o_.orbit.period
                                   : o_.orbit.period * std::pow(parameter / o_.from, o_.period_exponent);
  }
  // The residual's shift in time, T(parameter) (zero for an autonomous model).
  X_t shift_at(double parameter) const {
    X_t shift = X_t::Zero();
    if constexpr (!Model::is_autonomous) shift[N] = period_at(parameter);
    return shift;
  }

  double parameter_of(const Z_t& Z) const { return Z[d] * scale_; }

  // The return map at Z, with the residual's scaled norm.
  branch_state<Model> evaluate(const Z_t& Z) const {
    branch_state<Model> out;
    out.Z = Z;
    out.map = return_map(at(parameter_of(Z)), X_t(Z.template head<d>()), o_.orbit);
    if (out.map.ok) out.residual = scaled_norm<Model>(residual(out), X_t(Z.template head<d>()));
    return out;
  }

  // G_lambda by central differences (one-sided where one side's map fails).
  bool parameter_column(const branch_state<Model>& at_point, X_t& column, std::string& problem) const {
    const double h = 1e-6;  // in units of the range
    Z_t plus = at_point.Z, minus = at_point.Z;
    plus[d] += h, minus[d] -= h;
    const branch_state<Model> p = evaluate(plus), m = evaluate(minus);
    if (p.map.ok && m.map.ok)
      column = (p.map.X - shift_of(p) - m.map.X + shift_of(m)) / (2 * h);
    else if (p.map.ok)
      column = (p.map.X - shift_of(p) - at_point.map.X + shift_of(at_point)) / h;
    else if (m.map.ok)
      column = (at_point.map.X - shift_of(at_point) - m.map.X + shift_of(m)) / h;
    else {
      problem = "the return map fails on both sides of the parameter: " + p.map.problem;
      return false;
    }
    return true;
  }

  // The unit kernel of [D - I, G_lambda] nearest to `orientation`.
  bool tangent(const branch_state<Model>& at_point, const Z_t& orientation, Z_t& tau, std::string& problem) const {
    X_t column;
    if (!parameter_column(at_point, column, problem)) return false;
    branch_matrix<Model> A;
    A.template topLeftCorner<d, d>() = at_point.map.D - tangent_matrix<Model>::Identity();
    A.template topRightCorner<d, 1>() = column;
    A.template bottomRows<1>() = orientation.transpose();
    Z_t rhs = Z_t::Zero();
    rhs[d] = 1;
    const std::vector<double> solved = least_squares_solve(A.data(), rhs.data(), d + 1);
    tau = Eigen::Map<const Z_t>(solved.data());
    if (!(tau.norm() > 0) || !tau.allFinite()) {
      problem = "the branch's tangent is not defined (the Jacobian [D - I, dG/dparameter] is degenerate)";
      return false;
    }
    tau.normalize();
    if (tau.dot(orientation) < 0) tau = -tau;
    return true;
  }

  // Newton's method from the predictor on G = 0 and tau . (Z - predictor) = 0.
  bool correct(const Z_t& predictor, const Z_t& tau, branch_state<Model>& out, std::string& problem) const {
    branch_state<Model> point = evaluate(predictor);
    X_t column;
    for (std::size_t iteration = 0;; ++iteration) {
      if (!point.map.ok) {
        problem = point.map.problem;
        return false;
      }
      const double along = tau.dot(point.Z - predictor);
      if (point.residual <= o_.orbit.tolerance && std::abs(along) <= 1e-3 * o_.step_min) {
        orbit_options at_point = o_.orbit;
        at_point.period = period_at(parameter_of(point.Z));
        problem = detail::repeat_problem(at(parameter_of(point.Z)), point.map, shift_of(point), at_point);
        if (!problem.empty()) return false;
        point.iterations = iteration;
        out = point;
        return true;
      }
      if (iteration >= o_.corrector_iterations) {
        std::ostringstream m;
        m << "the corrector did not converge in " << o_.corrector_iterations << " iterations (residual "
          << point.residual << ")";
        problem = m.str();
        return false;
      }
      if (iteration == 0 && !parameter_column(point, column, problem)) return false;
      branch_matrix<Model> A;
      A.template topLeftCorner<d, d>() = point.map.D - tangent_matrix<Model>::Identity();
      A.template topRightCorner<d, 1>() = column;
      A.template bottomRows<1>() = tau.transpose();
      Z_t rhs;
      rhs.template head<d>() = residual(point);
      rhs[d] = along;
      const std::vector<double> solved = least_squares_solve(A.data(), rhs.data(), d + 1);
      Z_t step = -Eigen::Map<const Z_t>(solved.data());
      if (!step.allFinite()) {
        problem = "the corrector's linear system is singular";
        return false;
      }
      point = evaluate(point.Z + step);
    }
  }

  // The point's multipliers (its section map's eigenvalues, the flow's direction left out).
  void classify(branch_state<Model>& point) const {
    const lagrangian_system<Model> s = at(parameter_of(point.Z));
    const typename lagrangian_system<Model>::vector y = point.Z.template head<N>();
    const X_t F = extended_field(s, Model::is_autonomous ? 0.0 : point.Z[d - 1], y);
    point.multipliers = section_multipliers<Model>(point.map.D, F);
    point.clearance = clearance(s, point);
  }

  // The stops' clearances along the orbit at `point` (branch_state::clearance): a run over one
  // period sampled 2048 times, each interior minimum refined by the parabola through its
  // neighbours.
  std::vector<double> clearance(const lagrangian_system<Model>& s, const branch_state<Model>& point) const {
    constexpr std::size_t K = shape<Model>::events;
    std::vector<double> out(K, std::numeric_limits<double>::quiet_NaN());
    if constexpr (K > 0) {
      std::vector<int> side(K, 0);  // +1: the allowed side is g >= 0
      bool any = false;
      for (std::size_t k = 0; k < K; ++k)
        if (detail::forbids_a_side(s.model, k) && point.map.firings[k] == 0) {
          side[k] = -Model::event_directions[k];
          any = true;
        }
      if (!any) return out;
      const X_t X = onto_allowed_side(s, X_t(point.Z.template head<d>()), o_.orbit);
      run_options ro = o_.orbit.run;
      ro.t_start = Model::is_autonomous ? 0.0 : X[d - 1];
      const double period = Model::is_autonomous ? point.map.t_end : period_at(parameter_of(point.Z));
      ro.t_end = ro.t_start + period;
      ro.sample_dt = period / 2048;
      const guard_geometry<Model> geometry(s);
      std::vector<double> lowest(K, std::numeric_limits<double>::infinity()), before(K), last(K);
      std::size_t samples = 0;
      const sample_function<Model> sink = [&](double t, const auto& y, const auto&, double) {
        guard_values<K> v;
        geometry.values(t, y, v);
        for (std::size_t k = 0; k < K; ++k) {
          if (side[k] == 0) continue;
          const double now = side[k] * v.g[k];
          if (samples >= 2 && last[k] < before[k] && last[k] <= now) {  // a minimum at the last sample
            const double curvature = now - 2 * last[k] + before[k];
            const double vertex =
                curvature > 0 ? last[k] - (now - before[k]) * (now - before[k]) / (8 * curvature) : last[k];
            lowest[k] = std::min(lowest[k], vertex);
          }
          lowest[k] = std::min(lowest[k], now);
          before[k] = last[k], last[k] = now;
        }
        ++samples;
      };
      const event_function<Model> no_log = [](const auto&) {};
      typename lagrangian_system<Model>::vector y = X.template head<N>();
      const run_result r = simulate_pair<Model, dop853_stages>(s, y, ro, sink, no_log, nullptr);
      if (r.status != outcome::completed) return out;
      for (std::size_t k = 0; k < K; ++k)
        if (side[k] != 0) out[k] = lowest[k];
    }
    return out;
  }

  // A stop whose clearance falls to zero between the last two points and beyond: the grazing
  // point by linear extrapolation of the clearance and of Z from them (the clearance is smooth on
  // the side where the stop is not hit). False when no stop's clearance heads to zero within two
  // more steps of the same length.
  bool grazing_beyond(const branch_state<Model>& previous, const branch_state<Model>& here, branch_point& found,
                      std::size_t& event) const {
    if (previous.clearance.size() != here.clearance.size()) return false;
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < here.clearance.size(); ++k) {
      const double a = previous.clearance[k], b = here.clearance[k];
      if (!std::isfinite(a) || !std::isfinite(b) || !(b < a)) continue;
      const double part = b / (a - b);  // steps (of the last one's length) until zero
      if (part > 2 || part >= best) continue;
      best = part, event = k;
    }
    if (!std::isfinite(best)) return false;
    branch_state<Model> at = here;
    at.Z = here.Z + best * (here.Z - previous.Z);
    at.map.X = here.map.X + best * (here.map.X - previous.map.X);
    at.map.t_end = here.map.t_end + best * (here.map.t_end - previous.map.t_end);
    if (previous.map.section_states.size() == here.map.section_states.size())
      for (std::size_t k = 0; k < here.map.section_states.size(); ++k) {
        at.map.section_times[k] += best * (here.map.section_times[k] - previous.map.section_times[k]);
        at.map.section_states[k] += best * (here.map.section_states[k] - previous.map.section_states[k]);
      }
    found = report(at, "grazing");
    return true;
  }

  branch_point report(const branch_state<Model>& point, const std::string& label) const {
    branch_point b;
    b.parameter = parameter_of(point.Z);
    b.state.assign(point.map.X.data(), point.map.X.data() + N);
    b.t_section = Model::is_autonomous ? 0.0 : point.map.t_end;
    b.period = Model::is_autonomous ? point.map.t_end : period_at(b.parameter);
    b.returns = o_.orbit.returns;
    b.multipliers = point.multipliers;
    b.stability = stability_of(point.multipliers, neutral_band(o_.orbit));
    b.stable = b.stability == "stable";
    b.label = label;
    b.iterations = point.iterations;
    for (std::size_t k = 0; k < point.map.section_states.size(); ++k) {
      std::vector<double> row{point.map.section_times[k]};  // an autonomous run starts at 0
      row.insert(row.end(), point.map.section_states[k].data(), point.map.section_states[k].data() + N);
      b.section_points.push_back(std::move(row));
    }
    return b;
  }

  // Where test function `which` changes sign between a and b: the corrected point of regula falsi
  // (Illinois) along the secant, or false when the corrector fails there.
  bool locate(const branch_state<Model>& a, const branch_state<Model>& b, int which, branch_state<Model>& found) const {
    const Z_t chord = b.Z - a.Z;
    const double length = chord.norm();
    const Z_t tau = chord / length;
    double s_lo = 0, s_hi = length;
    double f_lo = test_value(a.multipliers, which), f_hi = test_value(b.multipliers, which);
    int kept = 0;  // which end stayed twice in a row (Illinois halves its value)
    branch_state<Model> best = std::abs(f_lo) < std::abs(f_hi) ? a : b;
    for (int iteration = 0; iteration < 60 && s_hi - s_lo > 1e-13 * std::max(1.0, length); ++iteration) {
      double s = (s_lo * f_hi - s_hi * f_lo) / (f_hi - f_lo);
      if (!(s > s_lo && s < s_hi)) s = (s_lo + s_hi) / 2;
      branch_state<Model> point;
      std::string problem;
      if (!correct(a.Z + s * tau, tau, point, problem)) return false;
      classify(point);
      const double f = test_value(point.multipliers, which);
      best = point;
      if (f == 0) break;
      if ((f < 0) == (f_lo < 0)) {
        s_lo = s, f_lo = f;
        if (kept == -1) f_hi /= 2;
        kept = -1;
      } else {
        s_hi = s, f_hi = f;
        if (kept == 1) f_lo /= 2;
        kept = 1;
      }
    }
    found = best;
    return true;
  }

  // The orbit at a fixed parameter value from a nearby Z (the branch's end at TO or FROM): the
  // corrector with the parameter held (the constraint e_lambda . (Z - predictor) = 0).
  bool settle(const Z_t& near, double parameter, branch_state<Model>& out, std::string& problem) const {
    Z_t predictor = near, held = Z_t::Zero();
    predictor[d] = parameter / scale_;
    held[d] = 1;
    if (!correct(predictor, held, out, problem)) return false;
    classify(out);
    return true;
  }

  // The first orbit, at FROM, by find_periodic_orbit from the user's start (which need not be on it).
  bool first(const X_t& start, branch_state<Model>& out, std::string& problem) const {
    const orbit_result r =
        find_periodic_orbit(at(o_.from), Model::is_autonomous ? 0.0 : start[d - 1], start.template head<N>(), o_.orbit);
    if (!r.converged) {
      problem = r.message;
      return false;
    }
    Z_t Z;
    for (int i = 0; i < N; ++i) Z[i] = r.state[static_cast<std::size_t>(i)];
    if constexpr (!Model::is_autonomous) Z[N] = r.t_section;
    Z[d] = o_.from / scale_;
    return settle(Z, o_.from, out, problem);
  }

  branch_result run(const X_t& start) const;
  void follow(branch_state<Model> here, Z_t tau, bool quiet_first, branch_result& out) const;
  void follow_doubled(const branch_state<Model>& doubling, branch_result& out) const;
  void end_at_bound(const branch_state<Model>& here, const branch_state<Model>& next, branch_result& out) const;
  void end_where_stuck(const std::optional<branch_state<Model>>& previous, const branch_state<Model>& here,
                       const std::string& why, branch_result& out) const;

 private:
  lagrangian_system<Model> at(double parameter) const {
    lagrangian_system<Model> s = system_;
    if (o_.control)
      s.u[o_.parameter] = parameter;
    else
      s.p[o_.parameter] = parameter;
    return s;
  }
  X_t residual(const branch_state<Model>& point) const {
    return point.map.X - X_t(point.Z.template head<d>()) - shift_of(point);
  }
  X_t shift_of(const branch_state<Model>& point) const { return shift_at(parameter_of(point.Z)); }
  // Whether the orbits at a and b fire their state-changing events (observers aside) differently.
  static bool events_changed(const branch_state<Model>& a, const branch_state<Model>& b) {
    for (std::size_t k = 0; k < a.map.firings.size() && k < b.map.firings.size(); ++k)
      if (!Model::event_is_observer[k] && a.map.firings[k] != b.map.firings[k]) return true;
    return false;
  }

  // Which bifurcations lie between a and b.
  std::vector<int> crossings(const branch_state<Model>& a, const branch_state<Model>& b) const {
    std::vector<int> out;
    const double band = neutral_band(o_.orbit);
    for (int which : {fold_test, period_doubling_test, neimark_sacker_test}) {
      const double fa = test_value(a.multipliers, which), fb = test_value(b.multipliers, which);
      if (!((fa < 0) != (fb < 0)) || fa == 0 || fb == 0) continue;
      // A conservative family (a multiplier on +1 all along) changes sign by rounding.
      if (stability_of(a.multipliers, band) == "neutral" && stability_of(b.multipliers, band) == "neutral") continue;
      out.push_back(which);
    }
    return out;
  }
  bool inside(double parameter) const {
    return (parameter - o_.from) * direction_ >= 0 && (o_.to - parameter) * direction_ >= 0;
  }

  lagrangian_system<Model> system_;
  continuation_options o_;
  double scale_, direction_;
};

template <class Model>
branch_result continuer<Model>::run(const X_t& start) const {
  branch_result out;
  branch_state<Model> here;
  std::string problem;
  if (!first(start, here, problem)) {
    out.message = "no periodic orbit found at the start of the branch: " + problem;
    return out;
  }
  out.started = true;
  out.points.push_back(report(here, ""));
  // A multiplier 1 at the start: the orbit lies in a family of periodic orbits (a conservative
  // model's energy levels, the elastic ball's heights), along which D - I is singular; the branch
  // in the parameter is not defined (the continuation would wander along the family).
  for (const auto& mu : here.multipliers)
    if (std::abs(mu - 1.0) <= neutral_band(o_.orbit)) {
      std::ostringstream m;
      m << "the orbit at the start has the multiplier " << mu.real()
        << " (1 to within the computation's accuracy): it lies in a family of periodic orbits (each "
           "member has its own branch) or at a fold, where the branch's direction in the parameter is "
           "not defined; start away from the fold, or make the model dissipative";
      out.message = m.str();
      return out;
    }
  Z_t orientation = Z_t::Zero();
  orientation[d] = direction_;
  Z_t tau;
  if (!tangent(here, orientation, tau, problem)) {
    out.message = problem;
    return out;
  }
  follow(here, tau, false, out);
  return out;
}

// The doubled branch from a period doubling of the K-return branch (this continuer has 2K
// returns): the period-doubling point is a fixed point of the 2K-th return map too, where the
// doubled branch crosses the K one in the direction of the multiplier -1's eigenvector v (a
// pitchfork of the 2K map); the first predictor goes along (v, 0).
template <class Model>
void continuer<Model>::follow_doubled(const branch_state<Model>& doubling, branch_result& out) const {
  const std::vector<std::vector<std::complex<double>>> v = eigenvectors_for(doubling.map.D.data(), d, {-1.0});
  Z_t tau = Z_t::Zero();
  for (int i = 0; i < d; ++i) tau[i] = v[0][static_cast<std::size_t>(i)].real();
  const branch_state<Model> here = evaluate(doubling.Z);
  if (!here.map.ok || !(tau.norm() > 0)) {
    out.message = "the doubled branch could not start at the period doubling: " + here.map.problem;
    return;
  }
  follow(here, tau.normalized(), true, out);
}

// From `here` along `tau` to the range's end; `quiet_first`: no bifurcation looked for on the
// first step (a switched branch starts at a multiplier +1 of its map).
template <class Model>
void continuer<Model>::follow(branch_state<Model> here, Z_t tau, bool quiet_first, branch_result& out) const {
  std::string problem;
  double h = std::clamp(o_.step, o_.step_min, o_.step_max);
  bool first_step = true;
  std::optional<branch_state<Model>> previous;
  while (out.points.size() < o_.max_points) {
    branch_state<Model> next;
    if (!correct(here.Z + h * tau, tau, next, problem)) {
      h /= 2;
      if (h < o_.step_min) {
        std::ostringstream m;
        m.precision(10);
        m << "no corrected point at steps down to " << o_.step_min << " (" << problem << ")";
        end_where_stuck(previous, here, m.str(), out);
        return;
      }
      continue;
    }
    classify(next);
    if (events_changed(here, next)) {  // the orbit's events changed: a grazing between
      end_where_stuck(previous, here,
                      "the orbit's events change before the next point (a grazing or a new event not located)", out);
      return;
    }
    std::vector<branch_state<Model>> found;  // the bifurcations between here and next, in order
    std::vector<int> labels;
    for (int which : (quiet_first && first_step) ? std::vector<int>{} : crossings(here, next)) {
      branch_state<Model> point;
      if (!locate(here, next, which, point) || !inside(parameter_of(point.Z))) continue;
      if (which == neimark_sacker_test && !has_complex_pair_on_circle(point.multipliers, neutral_band(o_.orbit)))
        continue;  // a neutral saddle
      std::size_t k = 0;
      while (k < found.size() && (found[k].Z - here.Z).norm() < (point.Z - here.Z).norm()) ++k;
      found.insert(found.begin() + static_cast<std::ptrdiff_t>(k), point);
      labels.insert(labels.begin() + static_cast<std::ptrdiff_t>(k), which);
    }
    first_step = false;
    for (std::size_t k = 0; k < found.size(); ++k) {
      out.points.push_back(report(found[k], test_labels[labels[k]]));
      if (o_.switch_at_doubling && labels[k] == period_doubling_test) {  // on along the doubled branch
        continuation_options doubled = o_;
        doubled.orbit.returns *= 2;
        if constexpr (!Model::is_autonomous) doubled.orbit.period *= 2;
        doubled.switch_at_doubling = false;
        out.switched = true;
        continuer<Model>(system_, doubled).follow_doubled(found[k], out);
        return;
      }
    }
    const double lambda = parameter_of(next.Z);
    if (!inside(lambda)) {  // the range's end: the orbit at TO (or at FROM, having turned back)
      end_at_bound(here, next, out);
      return;
    }
    out.points.push_back(report(next, ""));
    if (next.iterations <= 3)
      h = std::min(o_.step_max, 1.5 * h);
    else if (next.iterations > 5)
      h = std::max(o_.step_min, 0.7 * h);
    tau = (next.Z - here.Z).normalized();
    previous = here;
    here = next;
  }
  out.message = "the branch has " + std::to_string(o_.max_points) + " points (the most it may have)";
}

// The branch's end where it cannot go on from `here`: at a grazing a clearance explains (the
// grazing point added), else at `here`, saying why.
template <class Model>
void continuer<Model>::end_where_stuck(const std::optional<branch_state<Model>>& previous,
                                       const branch_state<Model>& here, const std::string& why,
                                       branch_result& out) const {
  std::ostringstream m;
  m.precision(10);
  branch_point graze;
  std::size_t k = 0;
  if (previous && grazing_beyond(*previous, here, graze, k)) {
    out.points.push_back(graze);
    m << "the branch ends at a grazing of '" << Model::event_names[k] << "' at " << graze.parameter
      << ": beyond it the orbit hits that stop (a branch is not followed through a grazing yet)";
  } else {
    m << "the branch stops at " << parameter_of(here.Z) << ": " << why;
  }
  out.message = m.str();
}

// The last point, where the branch leaves the range between here and next: solved at the bound
// from the chord's point there (nearer than next).
template <class Model>
void continuer<Model>::end_at_bound(const branch_state<Model>& here, const branch_state<Model>& next,
                                    branch_result& out) const {
  const double lambda = parameter_of(next.Z);
  const double bound = (lambda - o_.to) * direction_ > 0 ? o_.to : o_.from;
  const double part = (bound / scale_ - here.Z[d]) / (next.Z[d] - here.Z[d]);
  branch_state<Model> last;
  std::string problem;
  std::ostringstream m;
  m.precision(10);
  if (!settle(here.Z + part * (next.Z - here.Z), bound, last, problem)) {
    m << "the branch stops at " << parameter_of(here.Z) << ": the orbit at the range's end " << bound
      << " was not found (" << problem << ")";
    out.message = m.str();
    return;
  }
  out.points.push_back(report(last, "end"));
  out.reached = true;
  m << (bound == o_.to ? "reached " : "turned back and left the range at ") << bound;
  out.message = m.str();
}

}  // namespace detail

// The branch through the orbit near (t0, y0) at parameter FROM (the start need not be on it:
// Newton finds the orbit first, as find_periodic_orbit does), continued towards TO.
template <class Model>
branch_result continue_periodic_orbits(const lagrangian_system<Model>& s, double t0,
                                       const typename lagrangian_system<Model>::vector& y0,
                                       const continuation_options& o) {
  branch_result out;
  if (!(o.to != o.from) || !std::isfinite(o.from) || !std::isfinite(o.to)) {
    out.message = "the parameter's range is empty (FROM = TO)";
    return out;
  }
  if (o.parameter >= (o.control ? Model::n_controls : Model::n_parameters)) {
    out.message = o.control ? "no such control" : "no such parameter";
    return out;
  }
  tangent_vector<Model> X;
  X.template head<static_cast<int>(Model::n_state)>() = y0;
  if constexpr (!Model::is_autonomous) X[Model::n_state] = t0;
  return detail::continuer<Model>(s, o).run(X);
}

}  // namespace elgen::runtime

// In <name>_runs.hpp (a model generated with the linearization): its state transition and
// periodic orbits and their branches are compiled elsewhere, in <name>_runs.cpp (ELGEN_DEFINE_LINEARIZED_RUNS).
#define ELGEN_DECLARE_LINEARIZED_RUNS(Model)                                                                       \
  extern template class ::elgen::runtime::state_transition<Model, ::elgen::runtime::dop853_stages>;                \
  extern template ::elgen::runtime::orbit_result elgen::runtime::find_periodic_orbit<Model>(                       \
      const ::elgen::runtime::lagrangian_system<Model>&, double,                                                   \
      const typename ::elgen::runtime::lagrangian_system<Model>::vector&, const ::elgen::runtime::orbit_options&); \
  extern template ::elgen::runtime::branch_result elgen::runtime::continue_periodic_orbits<Model>(                 \
      const ::elgen::runtime::lagrangian_system<Model>&, double,                                                   \
      const typename ::elgen::runtime::lagrangian_system<Model>::vector&,                                          \
      const ::elgen::runtime::continuation_options&)
#define ELGEN_DEFINE_LINEARIZED_RUNS(Model)                                                                        \
  template class ::elgen::runtime::state_transition<Model, ::elgen::runtime::dop853_stages>;                       \
  template ::elgen::runtime::orbit_result elgen::runtime::find_periodic_orbit<Model>(                              \
      const ::elgen::runtime::lagrangian_system<Model>&, double,                                                   \
      const typename ::elgen::runtime::lagrangian_system<Model>::vector&, const ::elgen::runtime::orbit_options&); \
  template ::elgen::runtime::branch_result elgen::runtime::continue_periodic_orbits<Model>(                        \
      const ::elgen::runtime::lagrangian_system<Model>&, double,                                                   \
      const typename ::elgen::runtime::lagrangian_system<Model>::vector&,                                          \
      const ::elgen::runtime::continuation_options&)
