// The linearization of runs (tangent.hpp): the state transition matrix across impacts, resets and
// control jumps against differences of the flow itself, and periodic orbits against closed forms.
// (The generated Jacobians against differences: tangent_jacobian_test.cpp.)

#include "elgen/runtime/tangent.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <complex>
#include <random>

#include "bouncing_ball_runs.hpp"
#include "damped_driven_pendulum_runs.hpp"
#include "double_pendulum_runs.hpp"
#include "double_pendulum_wall_runs.hpp"
#include "elgen/runtime/dense_algebra.hpp"
#include "elgen/runtime/periodic_orbit.hpp"
#include "furze_pivot_impact_runs.hpp"
#include "furze_pivot_runs.hpp"
#include "orthogonal_pendulum_runs.hpp"
#include "planar_chain_runs.hpp"
#include "runtime_support.hpp"
#include "seated_swing_runs.hpp"
#include "simple_pendulum_runs.hpp"
#include "spherical_pendulum_runs.hpp"
#include "standing_swing_runs.hpp"
#include "strobed_pendulum_runs.hpp"
#include "table_ball_runs.hpp"

namespace {

using namespace elgen::runtime;
namespace models = elgen::models;

using elgen::testing::scaled_difference;
using elgen::testing::state_near_default_outside_stops;

// ---- the flow across events -------------------------------------------------------------------

template <class Model>
struct linearized {
  typename lagrangian_system<Model>::vector y_end;
  double t_stop = 0;
  std::size_t events = 0;
  tangent_matrix<Model> phi;
  std::vector<tangent_event<Model>> firings;
  std::string problem;
};

// A run from (t0, y0) to t1 with the state transition matrix beside it.
template <class Model>
linearized<Model> run_linearized(const lagrangian_system<Model>& s, double t0,
                                 const typename lagrangian_system<Model>::vector& y0, double t1, double tolerance,
                                 std::size_t section_event = 0, std::size_t stop_after = 0) {
  run_options o;
  o.t_start = t0;
  o.t_end = t1;
  o.sample_dt = 0;
  o.integrator.rtol = o.integrator.atol = tolerance;
  linearized<Model> out;
  state_transition<Model> tracker(o.integrator, t1, section_event, stop_after);
  auto sink = [&](double, const auto& y, const auto&, double) { out.y_end = y; };
  const run_result r = simulate(
      s, y0, o, sink, [](const auto&) {}, &tracker);
  out.t_stop = r.t_stop;
  out.events = r.events;
  out.phi = tracker.phi_at(r.t_stop);
  out.firings = tracker.events();
  out.problem = tracker.problem();
  return out;
}

// Phi(t1) against extrapolated differences of the end state in each start coordinate (and, for
// models with explicit time, in the start time with the duration held).
template <class Model>
void expect_flow_derivative(const lagrangian_system<Model>& s, const typename lagrangian_system<Model>::vector& y0,
                            double t1, std::size_t min_events, double tolerance, double agreement) {
  constexpr int N = static_cast<int>(Model::n_state);
  const linearized<Model> nominal = run_linearized(s, 0.0, y0, t1, tolerance);
  ASSERT_TRUE(nominal.problem.empty()) << nominal.problem;
  ASSERT_GE(nominal.events, min_events);
  tangent_matrix<Model> differences = tangent_matrix<Model>::Zero();
  auto end_state = [&](double t0, const typename lagrangian_system<Model>::vector& y) {
    const linearized<Model> r = run_linearized(s, t0, y, t1 + t0, tolerance);
    EXPECT_EQ(r.events, nominal.events) << "a perturbed run crossed a different number of events";
    tangent_vector<Model> x;
    x.template head<N>() = r.y_end;
    if constexpr (tangent_dimension < Model >> N) x[N] = r.t_stop;
    return x;
  };
  for (int j = 0; j < N; ++j)
    differences.col(j) = extrapolated_difference(
        [&](double h) {
          auto y = y0;
          y[j] += h;
          return end_state(0.0, y);
        },
        1e-4);
  if constexpr (tangent_dimension < Model >> N)
    differences.col(N) = extrapolated_difference([&](double h) { return end_state(h, y0); }, 1e-4);
  EXPECT_LT(scaled_difference(nominal.phi, differences), agreement)
      << Model::name << " at rtol " << tolerance << "\nPhi =\n"
      << nominal.phi << "\ndifferences =\n"
      << differences;
}

TEST(state_transition, across_impacts_of_the_bouncing_ball) {
  lagrangian_system<models::bouncing_ball> s;
  lagrangian_system<models::bouncing_ball>::vector y0(1.0, 0.5);
  for (double tolerance : {1e-10, 1e-12, 1e-13}) expect_flow_derivative(s, y0, 2.1, 3, tolerance, 1e-6);
}

// The ball's transition matrix in closed form: free flight Phi = [[1, t], [0, 1]]; an impact at
// z = 0 maps (dz, dv) to (-e dz, -e dv - (1 + e) g dz / v_before) (the saltation matrix).
TEST(state_transition, bouncing_ball_equals_its_closed_form) {
  lagrangian_system<models::bouncing_ball> s;
  const double g = s.p[0], e = s.p[2];
  const double z0 = 1.0, t_hit = std::sqrt(2 * z0 / g), v_before = -g * t_hit, t1 = t_hit + 0.1;
  const auto r = run_linearized(s, 0.0, lagrangian_system<models::bouncing_ball>::vector(z0, 0.0), t1, 1e-13);
  Eigen::Matrix2d flight1, flight2, salt;
  flight1 << 1, t_hit, 0, 1;
  flight2 << 1, t1 - t_hit, 0, 1;
  // S = R_y + (F+ - R_y F-) g_y / (g_y F-) with R_y = diag(1, -e), F- = (v, -g), F+ = (-e v, -g),
  // g_y = (1, 0).
  salt << -e, 0, -(1 + e) * g / v_before, -e;
  const Eigen::Matrix2d expected = flight2 * salt * flight1;
  ASSERT_EQ(r.events, 1u);
  EXPECT_LT(scaled_difference(r.phi, expected), 1e-9) << r.phi << "\nexpected\n" << expected;
}

TEST(state_transition, across_impacts_of_the_double_pendulum_on_a_wall) {
  lagrangian_system<models::double_pendulum_wall> s;
  const auto y0 = elgen::testing::default_state<models::double_pendulum_wall>();
  expect_flow_derivative(s, y0, 3.0, 2, 1e-12, 1e-6);
}

TEST(state_transition, across_the_buffers_reset_of_the_furze_pivot) {
  lagrangian_system<models::furze_pivot> s;
  auto y0 = elgen::testing::default_state<models::furze_pivot>();
  y0[0] += 1e-3;  // off the buffer, so that the differences' starts are not beyond it
  expect_flow_derivative(s, y0, 3.0, 2, 1e-12, 1e-6);
}

TEST(state_transition, across_control_jumps_with_configuration_jumps_of_the_seated_swing) {
  lagrangian_system<models::seated_swing> s;
  auto y0 = lagrangian_system<models::seated_swing>::vector();
  y0 << 0.3, 0.1;
  expect_flow_derivative(s, y0, 7.0, 3, 1e-12, 1e-6);
}

TEST(state_transition, across_control_jumps_of_the_standing_swing) {
  lagrangian_system<models::standing_swing> s;
  s.u = models::standing_swing::default_controls;
  auto y0 = lagrangian_system<models::standing_swing>::vector();
  y0 << 0.3, 0.05;
  expect_flow_derivative(s, y0, 5.0, 3, 1e-12, 1e-6);
}

TEST(state_transition, with_explicit_time_in_the_field) {
  lagrangian_system<models::damped_driven_pendulum> s;
  auto y0 = lagrangian_system<models::damped_driven_pendulum>::vector();
  y0 << 0.2, 0.1;
  expect_flow_derivative(s, y0, 3.0, 0, 1e-12, 1e-6);
}

TEST(state_transition, across_impacts_on_a_moving_table) {
  lagrangian_system<models::table_ball> s;
  s.p = {9.8, 1.0, 0.02, 10.0, 0.8};  // g, m, A, w, e: clear bounces, not yet chattering
  auto y0 = lagrangian_system<models::table_ball>::vector();
  y0 << 0.3, 0.0;
  expect_flow_derivative(s, y0, 1.2, 3, 1e-12, 1e-6);
}

// Every hybrid model from random starts near its default, at tolerances from 1e-8 to 1e-12:
// Phi against differences of the flow wherever the linearization says it follows the run (and
// at least once per model), the agreement scaled with the tolerance.
template <class Model>
void random_starts_agree(double duration,
                         const typename lagrangian_system<Model>::parameters& p = Model::default_parameters) {
  std::mt19937_64 rng(101);
  std::size_t clean = 0;
  for (int trial = 0; trial < 3; ++trial) {
    lagrangian_system<Model> s;
    s.p = p;
    const auto y0 = state_near_default_outside_stops<Model>(rng, p);
    for (double tolerance : {1e-8, 1e-10, 1e-12}) {
      const linearized<Model> probe = run_linearized(s, 0.0, y0, duration, tolerance);
      if (!probe.problem.empty() || probe.events == 0) continue;
      // Perturbed runs must cross the same events: otherwise the flow is not differentiable here.
      bool same = true;
      for (int j = 0; j < static_cast<int>(Model::n_state) && same; ++j)
        for (double h : {-1e-4, 1e-4}) {
          auto y = y0;
          y[j] += h;
          same = same && run_linearized(s, 0.0, y, duration, tolerance).events == probe.events;
        }
      if (!same) continue;
      ++clean;
      expect_flow_derivative(s, y0, duration, 1, tolerance, std::max(1e-6, 1e3 * tolerance));
    }
  }
  EXPECT_GT(clean, 0u) << Model::name << ": no start gave a run the linearization follows";
}

TEST(state_transition, random_starts_and_tolerances_on_every_hybrid_model) {
  random_starts_agree<models::bouncing_ball>(1.5);
  random_starts_agree<models::double_pendulum_wall>(3.0);
  random_starts_agree<models::furze_pivot>(2.5);
  random_starts_agree<models::furze_pivot_impact>(2.5);
  random_starts_agree<models::seated_swing>(6.0);
  random_starts_agree<models::standing_swing>(4.0);
  random_starts_agree<models::table_ball>(1.0, {9.8, 1.0, 0.02, 10.0, 0.8});  // clear bounces
}

// The section map's derivative (state just after the k-th firing, its time free) against
// differences of that state and time.
TEST(state_transition, section_map_equals_differences_of_the_firings) {
  using Model = models::table_ball;
  lagrangian_system<Model> s;
  lagrangian_system<Model>::vector y0(0.05, 0.0);
  const std::size_t returns = 3;
  const auto nominal = run_linearized(s, 0.0, y0, 10.0, 1e-12, 0, returns);
  ASSERT_EQ(nominal.firings.size(), returns);
  auto section_point = [&](double t0, const lagrangian_system<Model>::vector& y) {
    const auto r = run_linearized(s, t0, y, 10.0, 1e-12, 0, returns);
    tangent_vector<Model> x;
    x.head<2>() = r.firings.back().y_after;
    x[2] = r.firings.back().time;
    return x;
  };
  tangent_matrix<Model> differences;
  for (int j = 0; j < 2; ++j)
    differences.col(j) = extrapolated_difference(
        [&](double h) {
          auto y = y0;
          y[j] += h;
          return section_point(0.0, y);
        },
        1e-5);
  differences.col(2) = extrapolated_difference([&](double h) { return section_point(h, y0); }, 1e-5);
  EXPECT_LT(scaled_difference(nominal.firings.back().section, differences), 1e-6)
      << nominal.firings.back().section << "\ndifferences\n"
      << differences;
}

TEST(state_transition, reports_what_it_does_not_follow) {
  // The ball on the floor: impacts accumulate, then contact.
  lagrangian_system<models::bouncing_ball> s;
  const auto r = run_linearized(s, 0.0, lagrangian_system<models::bouncing_ball>::vector(1.0, 0.0), 6.0, 1e-10);
  EXPECT_NE(r.problem.find("'floor'"), std::string::npos) << r.problem;
  const auto clean = run_linearized(s, 0.0, lagrangian_system<models::bouncing_ball>::vector(1.0, 0.0), 2.0, 1e-10);
  EXPECT_EQ(clean.problem, "");
}

// ---- periodic orbits ------------------------------------------------------------------------

// The ball on a table y = A sin(w t): the period-1 orbit (one impact per period T = 2 pi / w)
// in closed form. The ball leaves with v+ = g T / 2 when the table's velocity is
// V = A w cos(w t*) = g T (1 - e) / (2 (1 + e)); on the stable branch sin(w t*) > 0. The impact
// map on (t, v+) has the Jacobian [[1, a], [(1+e) V', ((1+e) V' + e g) a - e]], a = (1 + e) / g,
// V' = -A w^2 sin(w t*); its determinant is e^2.
struct table_orbit {
  double t_star, v_plus;
  Eigen::Matrix2d jacobian;
};

table_orbit table_closed_form(double g, double A, double w, double e) {
  const double T = 2 * M_PI / w, V = g * T * (1 - e) / (2 * (1 + e));
  const double c = V / (A * w), sn = std::sqrt(1 - c * c);
  table_orbit o;
  o.t_star = std::atan2(sn, c) / w;
  o.v_plus = g * T / 2;
  const double a = (1 + e) / g, dV = -A * w * w * sn;
  o.jacobian << 1, a, (1 + e) * dV, ((1 + e) * dV + e * g) * a - e;
  return o;
}

// Sorted by real part, then imaginary.
std::vector<std::complex<double>> sorted(std::vector<std::complex<double>> v) {
  std::sort(v.begin(), v.end(),
            [](auto a, auto b) { return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag(); });
  return v;
}

orbit_result table_orbit_search(double A, const table_orbit& guess, double w, double e, double offset) {
  using Model = models::table_ball;
  lagrangian_system<Model> s;
  s.p = {9.8, 1.0, A, w, e};
  orbit_options o;
  o.event = 0;
  o.returns = 1;
  o.period = 2 * M_PI / w;
  o.t_limit = 5 * o.period;
  o.run.integrator.rtol = o.run.integrator.atol = 1e-13;
  o.tolerance = 1e-11;
  const double t0 = guess.t_star + offset;
  lagrangian_system<Model>::vector y0(A * std::sin(w * t0), guess.v_plus * (1 + offset));
  return find_periodic_orbit(s, t0, y0, o);
}

TEST(periodic_orbit, table_ball_period_one_orbit_and_multipliers_equal_the_closed_form) {
  const double g = 9.8, w = 10.0, e = 0.5;
  const double A_min = M_PI * g * (1 - e) / (w * w * (1 + e));
  const double A_pd = std::hypot(2 * g * (1 + e * e) / ((1 + e) * (1 + e)), M_PI * g * (1 - e) / (1 + e)) / (w * w);
  // Stable below the period-doubling amplitude (about 1.46 A_min here), a saddle above it: Newton
  // finds both.
  for (double A : {1.05 * A_min, 1.2 * A_min, 1.35 * A_min, 1.6 * A_min, 2.0 * A_min}) {
    const table_orbit exact = table_closed_form(g, A, w, e);
    const orbit_result r = table_orbit_search(A, exact, w, e, 1e-3);
    ASSERT_TRUE(r.converged) << "A = " << A << ": " << r.message;
    const double T = 2 * M_PI / w;
    EXPECT_NEAR(std::remainder(r.t_section - exact.t_star, T), 0.0, 1e-8) << "A = " << A;
    EXPECT_NEAR(r.state[1], exact.v_plus, 1e-8);
    EXPECT_NEAR(r.state[0], A * std::sin(w * exact.t_star), 1e-9);
    ASSERT_EQ(r.multipliers.size(), 2u);
    const Eigen::Matrix2d jacobian = exact.jacobian;
    const auto expected = sorted(eigenvalues(jacobian.data(), 2));  // (the runtime's, compiled once)
    const auto found = sorted(r.multipliers);
    for (int i = 0; i < 2; ++i) EXPECT_LT(std::abs(found[i] - expected[i]), 1e-8) << "A = " << A << " multiplier " << i;
    EXPECT_NEAR(std::real(found[0] * found[1]), e * e, 1e-8);
    EXPECT_EQ(r.stable, A < A_pd) << "A = " << A;
    // Each multiplier's eigenvector (dy, dv, dt) lies along the section (dy = V dt, V the table's
    // velocity at impact) and is J's: (J - mu I) (dt, dv) = 0 gives dv / dt = (mu - 1) / a.
    ASSERT_EQ(r.eigenvectors.size(), 2u);
    const double a = (1 + e) / g, V = A * w * std::cos(w * exact.t_star);
    for (std::size_t k = 0; k < 2; ++k) {
      const auto& v = r.eigenvectors[k];
      ASSERT_EQ(v.size(), 3u);
      EXPECT_LT(std::abs(v[0] / v[2] - V), 1e-6) << "A = " << A << " eigenvector " << k;
      EXPECT_LT(std::abs(v[1] / v[2] - (r.multipliers[k] - 1.0) / a), 1e-6) << "A = " << A << " eigenvector " << k;
      double largest = 0;
      for (const auto& c : v) largest = std::max(largest, std::abs(c));
      EXPECT_NEAR(largest, 1.0, 1e-12);
    }
  }
}

// The period-doubling amplitude: where a multiplier crosses -1 (bisection on A over the
// computed multipliers), against 1 + tr J + det J = 0: (A w^2)^2 = (2 g (1 + e^2) / (1 + e)^2)^2
// + (pi g (1 - e) / (1 + e))^2.
TEST(periodic_orbit, table_ball_period_doubling_amplitude_equals_the_closed_form) {
  const double g = 9.8, w = 10.0, e = 0.5;
  const double A_pd = std::hypot(2 * g * (1 + e * e) / ((1 + e) * (1 + e)), M_PI * g * (1 - e) / (1 + e)) / (w * w);
  auto smallest_real = [&](double A) {
    const orbit_result r = table_orbit_search(A, table_closed_form(g, A, w, e), w, e, 1e-4);
    EXPECT_TRUE(r.converged) << r.message;
    double lowest = 1e300;
    for (auto m : r.multipliers)
      if (std::abs(m.imag()) < 1e-9) lowest = std::min(lowest, m.real());
    return lowest;
  };
  double lo = 0.8 * A_pd, hi = 1.2 * A_pd;
  ASSERT_GT(smallest_real(lo), -1.0);
  ASSERT_LT(smallest_real(hi), -1.0);
  for (int i = 0; i < 30; ++i) {
    const double mid = (lo + hi) / 2;
    (smallest_real(mid) > -1.0 ? lo : hi) = mid;
  }
  EXPECT_NEAR(lo / A_pd, 1.0, 1e-7);
  const orbit_result beyond = table_orbit_search(1.1 * A_pd, table_closed_form(g, 1.1 * A_pd, w, e), w, e, 1e-4);
  EXPECT_FALSE(beyond.stable);
}

TEST(periodic_orbit, fails_with_a_message) {
  using Model = models::table_ball;
  lagrangian_system<Model> s;
  orbit_options o;
  o.period = 0;
  const auto r = find_periodic_orbit(s, 0.0, lagrangian_system<Model>::vector(0.1, 0.0), o);
  EXPECT_FALSE(r.converged);
  EXPECT_NE(r.message.find("period"), std::string::npos);
  // The bouncing ball (no orbit: bounces shrink), from a high start: the section event stops firing.
  lagrangian_system<models::bouncing_ball> b;
  orbit_options ob;
  ob.t_limit = 3;
  const auto rb = find_periodic_orbit(b, 0.0, lagrangian_system<models::bouncing_ball>::vector(1.0, 0.0), ob);
  EXPECT_FALSE(rb.converged);
  EXPECT_FALSE(rb.message.empty());
  // The standing swing pumps: its only fixed point on the turning points' section is the rest at
  // the bottom, an equilibrium, which is no orbit.
  lagrangian_system<models::standing_swing> st;
  std::size_t squat = 0;
  while (std::string(models::standing_swing::event_names[squat]) != "squat") ++squat;
  orbit_options os;
  os.event = squat;
  os.t_limit = 10;
  const auto rs = find_periodic_orbit(st, 0.0, lagrangian_system<models::standing_swing>::vector(0.3, 0.0), os);
  EXPECT_FALSE(rs.converged);
  EXPECT_NE(rs.message.find("equilibrium"), std::string::npos) << rs.message;
  // The seated swing pumps too: no orbit, and no state far from the start reported as one.
  lagrangian_system<models::seated_swing> se;
  se.u[0] = se.p[4];  // leaning back (phi = phi_star) at the start: the controls repeat each return
  orbit_options oe;
  oe.t_limit = 10;
  const auto re = find_periodic_orbit(se, 0.0, lagrangian_system<models::seated_swing>::vector(0.3, 0.0), oe);
  EXPECT_FALSE(re.converged) << "state " << (re.state.empty() ? 0.0 : re.state[0]);
  EXPECT_FALSE(re.message.empty());
}

// The forced damped pendulum's stroboscopic map (an observer at t = k T): Newton finds the
// periodic response; its multipliers equal those of the map's Jacobian by differences of plain
// runs, and their product is exp(-c T / (m l^2)) (Liouville: the field's divergence is -c/(m l^2)).
TEST(periodic_orbit, forced_damped_pendulum_against_differences_of_its_stroboscopic_map) {
  using Model = models::strobed_pendulum;
  lagrangian_system<Model> s;
  const double c = s.p[3], m = s.p[2], l = s.p[1], w = s.p[5], T = 2 * M_PI / w;
  orbit_options o;
  o.period = T;
  o.t_limit = 2 * T;
  o.run.integrator.rtol = o.run.integrator.atol = 1e-13;
  o.tolerance = 1e-11;
  const orbit_result r = find_periodic_orbit(s, 0.1, lagrangian_system<Model>::vector(0.2, 0.0), o);
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_NEAR(std::remainder(r.t_section, T), 0.0, 1e-12);
  ASSERT_EQ(r.multipliers.size(), 2u);
  EXPECT_NEAR(std::abs(r.multipliers[0] * r.multipliers[1]), std::exp(-c * T / (m * l * l)), 1e-9);
  EXPECT_TRUE(r.stable);
  // The map over one period at fixed times, by differences of runs without the linearization.
  auto after_one_period = [&](const Eigen::Vector2d& y) {
    run_options ro;
    ro.t_start = r.t_section;
    ro.t_end = r.t_section + T;
    ro.sample_dt = 0;
    ro.integrator.rtol = ro.integrator.atol = 1e-13;
    Eigen::Vector2d end;
    simulate(s, lagrangian_system<Model>::vector(y), ro, [&](double, const auto& x) { end = x; });
    return end;
  };
  const Eigen::Vector2d y_star(r.state[0], r.state[1]);
  Eigen::Matrix2d J;
  for (int j = 0; j < 2; ++j)
    J.col(j) = extrapolated_difference(
        [&](double h) {
          Eigen::Vector2d y = y_star;
          y[j] += h;
          return after_one_period(y);
        },
        1e-4);
  EXPECT_LT((after_one_period(y_star) - y_star).cwiseAbs().maxCoeff(), 1e-10) << "not a fixed point";
  const Eigen::Matrix2d jacobian = J;
  const auto expected = sorted(eigenvalues(jacobian.data(), 2));
  const auto found = sorted(r.multipliers);
  for (int i = 0; i < 2; ++i) EXPECT_LT(std::abs(found[i] - expected[i]), 1e-8) << "multiplier " << i;
}

// The standing swing (paper section 4) from the section at its turning points: the amplitude map
// over a half swing is (4.5), 1 - cos theta_{k+1} = (L_sq/L_st)^3 (1 - cos theta_k), and the
// section map's derivative is its derivative, d theta_{k+1}/d theta_k = rho^3 sin theta_k /
// sin theta_{k+1} (through the stand jump (4.4) and the squat's change of the field), with
// theta_dot = 0 on the section whatever the start.
TEST(periodic_orbit, standing_swing_return_map_reproduces_4_5_and_its_derivative) {
  using Model = models::standing_swing;
  lagrangian_system<Model> s;
  const double l = s.p[2], h = s.p[3], alpha = s.p[4];
  const double rho = (l - alpha * h) / (l - h);
  s.u[0] = l - alpha * h;  // squatting at the turning point
  std::size_t squat = 0;
  while (std::string(Model::event_names[squat]) != "squat") ++squat;
  double theta = 0.3;
  lagrangian_system<Model>::vector y0(theta, 0.0);
  const auto r = run_linearized(s, 0.0, y0, 40.0, 1e-13, squat, 4);
  ASSERT_TRUE(r.problem.empty()) << r.problem;
  double previous = theta;
  std::size_t k = 0;
  for (const auto& f : r.firings) {
    if (f.event != squat) continue;
    const double next = f.y_after[0];
    EXPECT_NEAR(1 - std::cos(next), rho * rho * rho * (1 - std::cos(previous)), 1e-11) << "half swing " << k;
    EXPECT_LT(next * previous, 0) << "the turning points alternate sides";
    EXPECT_NEAR(f.y_after[1], 0.0, 1e-12);
    previous = next;
    ++k;
  }
  EXPECT_EQ(k, 4u);
  // The first half swing's section derivative.
  const auto first = std::find_if(r.firings.begin(), r.firings.end(), [&](const auto& f) { return f.event == squat; });
  const double theta1 = first->y_after[0];
  EXPECT_NEAR(first->section(0, 0), rho * rho * rho * std::sin(theta) / std::sin(theta1), 1e-8);
  EXPECT_NEAR(first->section(1, 0), 0.0, 1e-8);
  EXPECT_NEAR(first->section(1, 1), 0.0, 1e-8);
}

}  // namespace

// A multiplier of modulus 1 to rounding is neutral, not stable (issue 31): the e = 1 bouncing
// ball, whose every height is periodic (its return map is the identity on the section).
TEST(periodic_orbit, the_elastic_bouncing_balls_orbit_is_neutral) {
  lagrangian_system<models::bouncing_ball> s;
  ASSERT_STREQ(models::bouncing_ball::parameter_names[2], "e");
  s.p[2] = 1.0;
  orbit_options o;
  o.event = 0;
  o.run.integrator.rtol = o.run.integrator.atol = 1e-12;
  o.tolerance = 1e-10;
  const orbit_result r = find_periodic_orbit(s, 0.0, lagrangian_system<models::bouncing_ball>::vector(1.0, 0.0), o);
  ASSERT_TRUE(r.converged) << r.message;
  ASSERT_EQ(r.multipliers.size(), 1u);
  EXPECT_NEAR(std::abs(r.multipliers[0]), 1.0, 1e-7);
  EXPECT_EQ(r.stability, "neutral");
  EXPECT_FALSE(r.stable);
  // Any height is periodic (Newton stops on one of them): its period is that of the bounce
  // leaving the floor at r.state's speed, 2 v / g.
  EXPECT_NEAR(r.period, 2 * r.state[1] / s.p[0], 1e-8);
  // The classification itself: inside, on and outside the band.
  EXPECT_EQ(detail::stability_of({{0.5, 0.0}, {0.9, 0.1}}, 1e-7), "stable");
  EXPECT_EQ(detail::stability_of({{0.5, 0.0}, {1.0 - 1e-8, 0.0}}, 1e-7), "neutral");
  EXPECT_EQ(detail::stability_of({{1.0 - 1e-8, 0.0}, {-1.001, 0.0}}, 1e-7), "unstable");
}
