// Physics as the backbone: invariants, known periods, independent expansions.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "damped_driven_pendulum_runs.hpp"
#include "double_pendulum_runs.hpp"
#include "elgen/runtime/simulation.hpp"
#include "orthogonal_pendulum_runs.hpp"
#include "runtime_support.hpp"
#include "simple_pendulum_runs.hpp"
#include "spherical_pendulum_runs.hpp"
#include "test_support.hpp"

using namespace elgen::runtime;
using elgen::testing::default_state;
namespace models = elgen::models;

namespace {

template <class Model>
std::vector<std::pair<double, typename lagrangian_system<Model>::vector>> trajectory(
    const lagrangian_system<Model>& s, const typename lagrangian_system<Model>::vector& y0, double t_end, double tol,
    method m = method::dop853, double dt = 0.01) {
  run_options o;
  o.t_end = t_end;
  o.sample_dt = dt;
  o.integration = m;
  o.integrator.rtol = o.integrator.atol = tol;
  std::vector<std::pair<double, typename lagrangian_system<Model>::vector>> rows;
  const run_result r = simulate(s, y0, o, [&](double t, const auto& y) { rows.emplace_back(t, y); });
  EXPECT_EQ(r.status, outcome::completed) << r.message;
  return rows;
}

}  // namespace

TEST(physics, orthogonal_pendulum_conserves_energy_over_experiment_a) {
  using op = models::orthogonal_pendulum;
  const lagrangian_system<op> s;  // experiment (a): defaults of the model file
  for (method m : {method::dop853, method::dopri5}) {
    const auto rows = trajectory(s, default_state<op>(), 20.0, 1e-12, m);
    ASSERT_DOUBLE_EQ(rows.back().first, 20.0);
    const double E0 = s.energy(0, rows.front().second);
    double worst = 0;
    for (const auto& [t, y] : rows) worst = std::max(worst, std::abs(s.energy(t, y) - E0) / std::abs(E0));
    EXPECT_LT(worst, 1e-10) << method_name(m);
  }
}

TEST(physics, damped_pendulum_energy_decreases_monotonically) {
  using dp = models::damped_driven_pendulum;
  lagrangian_system<dp> s;
  s.p[4] = 0.0;  // A = 0: no drive, only the dissipation −c θ'
  auto y0 = default_state<dp>();
  y0[0] = 2.0;
  const auto rows = trajectory(s, y0, 20.0, 1e-12);
  double previous = s.energy(0, y0);
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const double E = s.energy(rows[i].first, rows[i].second);
    EXPECT_LT(E, previous + 1e-12) << "t = " << rows[i].first;
    previous = E;
  }
  // and it loses most of what it had above the bottom (−m g l).
  EXPECT_LT(previous - (-9.8), 0.05 * (s.energy(0, y0) + 9.8));
}

TEST(physics, simple_pendulum_period_at_large_amplitude_is_the_elliptic_one) {
  using sp = models::simple_pendulum;
  const lagrangian_system<sp> s;
  const double g = sp::default_parameters[0], l = sp::default_parameters[1];
  const double theta0 = 2.5;
  const double expected = 4 * std::sqrt(l / g) * std::comp_ellint_1(std::sin(theta0 / 2));
  lagrangian_system<sp>::vector y0(theta0, 0.0);
  integrator_options o;
  o.rtol = o.atol = 1e-13;
  dop853<lagrangian_system<sp>> ode(s, o);
  ode.start(0, y0, 1.6 * expected);
  std::vector<double> downward;  // times where θ crosses 0 going down
  lagrangian_system<sp>::vector y;
  double theta_before = theta0;
  while (ode.step() == step_status::accepted) {
    if (theta_before > 0 && ode.y()[0] <= 0) {
      double a = ode.t_previous(), b = ode.t();
      for (int i = 0; i < 200 && b - a > 0; ++i) {
        const double mid = 0.5 * (a + b);
        if (mid <= a || mid >= b) break;
        ode.dense(mid, y);
        (y[0] > 0 ? a : b) = mid;
      }
      downward.push_back(0.5 * (a + b));
    }
    theta_before = ode.y()[0];
  }
  ASSERT_EQ(downward.size(), 2u);
  EXPECT_NEAR((downward[1] - downward[0]) / expected, 1.0, 1e-9);
  EXPECT_NEAR(downward[0] / (expected / 4), 1.0, 1e-9);
}

TEST(physics, spherical_pendulum_conserves_its_azimuthal_momentum) {
  using sph = models::spherical_pendulum;
  static_assert(sph::n_cyclic == 1);
  const lagrangian_system<sph> s;
  const auto rows = trajectory(s, default_state<sph>(), 10.0, 1e-12);
  auto p_phi = [&](double t, const lagrangian_system<sph>::vector& y) {
    std::array<double, 2> p{};
    sph::momenta(t, y.data(), s.u.data(), s.p.data(), p.data());
    return p[sph::cyclic_coordinates[0]];
  };
  const double p0 = p_phi(0, rows.front().second);
  ASSERT_GT(std::abs(p0), 0.1);
  double worst = 0;
  for (const auto& [t, y] : rows) worst = std::max(worst, std::abs(p_phi(t, y) - p0) / std::abs(p0));
  EXPECT_LT(worst, 1e-10);
  // The polar angle really moves (the test is not trivially about a conical orbit).
  double lo = 10, hi = -10;
  for (const auto& [t, y] : rows) lo = std::min(lo, y[0]), hi = std::max(hi, y[0]);
  EXPECT_GT(hi - lo, 0.1);
}

TEST(physics, orthogonal_pendulum_accelerations_agree_with_a_hand_derivation_of_5_3_and_5_4) {
  // Expanding the time derivatives of (5.3) and (5.4) by hand:
  //   (m1+m2) l1² θ1'' + m2 l1 l2 s1 s2 θ2'' = −m2 l1 l2 s1 c2 θ2'² − (m1+m2) g l1 s1
  //   m2 l1 l2 s1 s2 θ1'' + m2 l2² θ2''      = −m2 l1 l2 c1 s2 θ1'² − m2 g l2 s2
  // solved by Cramer's rule.
  using op = models::orthogonal_pendulum;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(-3, 3), speed(-2, 2), param(0.5, 2);
  for (int i = 0; i < 200; ++i) {
    const double g = param(rng) * 9.8, m1 = param(rng), m2 = param(rng), l1 = param(rng), l2 = param(rng);
    const double th1 = angle(rng), th2 = angle(rng), w1 = speed(rng), w2 = speed(rng);
    const double s1 = std::sin(th1), c1 = std::cos(th1), s2 = std::sin(th2), c2 = std::cos(th2);
    const double a11 = (m1 + m2) * l1 * l1, a12 = m2 * l1 * l2 * s1 * s2, a22 = m2 * l2 * l2;
    const double b1 = -m2 * l1 * l2 * s1 * c2 * w2 * w2 - (m1 + m2) * g * l1 * s1;
    const double b2 = -m2 * l1 * l2 * c1 * s2 * w1 * w1 - m2 * g * l2 * s2;
    const double det = a11 * a22 - a12 * a12;
    const double hand[2] = {(b1 * a22 - a12 * b2) / det, (a11 * b2 - a12 * b1) / det};
    const double y[4] = {th1, th2, w1, w2}, p[5] = {g, m1, m2, l1, l2};
    double generated[2];
    op::accelerations(0, y, nullptr, p, generated);
    for (int k = 0; k < 2; ++k) {
      const double scale = std::abs(hand[0]) + std::abs(hand[1]);
      EXPECT_LT(std::abs(generated[k] - hand[k]) / scale, 1e-12) << "point " << i << " k " << k;
    }
  }
}

namespace {

// A truncated power series in h with 40-digit coefficients (Taylor-mode arithmetic): sums,
// products, quotients, sines and cosines by the usual coefficient recurrences.
struct series {
  std::vector<GiNaC::numeric> c;
};

series constant(const GiNaC::numeric& v, std::size_t n) {
  series s{std::vector<GiNaC::numeric>(n, 0)};
  s.c[0] = v;
  return s;
}
series operator+(series a, const series& b) {
  for (std::size_t k = 0; k < a.c.size(); ++k) a.c[k] += b.c[k];
  return a;
}
series operator-(series a, const series& b) {
  for (std::size_t k = 0; k < a.c.size(); ++k) a.c[k] -= b.c[k];
  return a;
}
series operator*(const GiNaC::numeric& x, series a) {
  for (auto& v : a.c) v *= x;
  return a;
}
series operator*(const series& a, const series& b) {
  series p = constant(0, a.c.size());
  for (std::size_t k = 0; k < a.c.size(); ++k)
    for (std::size_t j = 0; j <= k; ++j) p.c[k] += a.c[j] * b.c[k - j];
  return p;
}
series operator/(const series& a, const series& b) {
  series q = constant(0, a.c.size());
  for (std::size_t k = 0; k < a.c.size(); ++k) {
    GiNaC::numeric v = a.c[k];
    for (std::size_t j = 1; j <= k; ++j) v -= b.c[j] * q.c[k - j];
    q.c[k] = v / b.c[0];
  }
  return q;
}
// sin and cos of u together: s' = u' c, c' = -u' s, coefficient by coefficient.
std::pair<series, series> sin_cos(const series& u) {
  const std::size_t n = u.c.size();
  series s = constant(GiNaC::sin(u.c[0]), n), c = constant(GiNaC::cos(u.c[0]), n);
  for (std::size_t k = 1; k < n; ++k) {
    GiNaC::numeric sk = 0, ck = 0;
    for (std::size_t j = 1; j <= k; ++j) {
      sk += GiNaC::numeric(static_cast<long>(j)) * u.c[j] * c.c[k - j];
      ck -= GiNaC::numeric(static_cast<long>(j)) * u.c[j] * s.c[k - j];
    }
    s.c[k] = sk / static_cast<long>(k);
    c.c[k] = ck / static_cast<long>(k);
  }
  return {s, c};
}
series sin(const series& u) { return sin_cos(u).first; }
series cos(const series& u) { return sin_cos(u).second; }

// The planar double pendulum's accelerations as found in textbooks, typed in independently of
// the derivation.
std::vector<series> textbook_double_pendulum(const std::vector<series>& y, const GiNaC::numeric& g,
                                             const GiNaC::numeric& m1, const GiNaC::numeric& m2,
                                             const GiNaC::numeric& l1, const GiNaC::numeric& l2) {
  const std::size_t n = y[0].c.size();
  const series d = y[0] - y[1];
  const series den = constant(2 * m1 + m2, n) - m2 * cos(2 * d);
  const series a1 = (-(g * (2 * m1 + m2)) * sin(y[0]) - (m2 * g) * sin(y[0] - 2 * y[1]) -
                     (2 * m2) * sin(d) * (l2 * (y[3] * y[3]) + l1 * (y[2] * y[2] * cos(d)))) /
                    (l1 * den);
  const series a2 =
      (2 * sin(d) *
       (l1 * (m1 + m2) * (y[2] * y[2]) + (g * (m1 + m2)) * cos(y[0]) + (l2 * m2) * (y[3] * y[3] * cos(d)))) /
      (l2 * den);
  return {y[2], y[3], a1, a2};
}

}  // namespace

TEST(physics, double_pendulum_short_time_trajectory_matches_its_taylor_expansion) {
  using dbl = models::double_pendulum;
  const lagrangian_system<dbl> s;
  const auto y0 = default_state<dbl>();
  const double h_end = 0.05;
  // The Taylor coefficients of the solution at 40 digits: y_{k+1} = f(y)_k / (k + 1), each
  // pass evaluating the textbook right-hand side on the series known so far.
  elgen::testing::precision_guard digits(40);
  const std::size_t order = 30;
  const GiNaC::numeric g = dbl::default_parameters[0], m1 = dbl::default_parameters[1], m2 = dbl::default_parameters[2],
                       l1 = dbl::default_parameters[3], l2 = dbl::default_parameters[4];
  std::vector<series> taylor(4);
  for (int i = 0; i < 4; ++i) taylor[i] = constant(GiNaC::numeric(y0[i]), order + 1);
  for (std::size_t k = 0; k < order; ++k) {
    const auto f = textbook_double_pendulum(taylor, g, m1, m2, l1, l2);
    for (int i = 0; i < 4; ++i) taylor[i].c[k + 1] = f[i].c[k] / static_cast<long>(k + 1);
  }
  // The last terms are below the tolerance: the truncation cannot hide a difference.
  for (int i = 0; i < 4; ++i)
    EXPECT_LT(std::abs((taylor[i].c[order] * GiNaC::numeric(h_end).power(static_cast<long>(order))).to_double()),
              1e-16);
  const auto rows = trajectory(s, y0, h_end, 1e-14, method::dop853, 0.01);
  for (const auto& [t, y] : rows) {
    for (int i = 0; i < 4; ++i) {
      GiNaC::numeric sum = 0;  // Horner at 40 digits
      for (std::size_t k = order + 1; k-- > 0;) sum = sum * GiNaC::numeric(t) + taylor[i].c[k];
      EXPECT_NEAR(y[i], sum.to_double(), 1e-12) << "t = " << t << " component " << i;
    }
  }
}
