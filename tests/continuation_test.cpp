// Branches of periodic orbits (continuation.hpp) against closed forms: the ball on a vibrating
// table's period-1 orbits at every point of the branch, the period doubling and the fold located
// on it, and the test functions themselves; against independent RK4 shooting references: the
// Duffing oscillator's folds and the forced van der Pol oscillator's Neimark-Sacker point.

#include "elgen/runtime/continuation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <complex>

#include "bouncing_ball_runs.hpp"
#include "duffing_runs.hpp"
#include "elgen/runtime/dense_algebra.hpp"
#include "forced_stop_runs.hpp"
#include "forced_van_der_pol_runs.hpp"
#include "table_ball_runs.hpp"
#include "vibrating_table_height_runs.hpp"

namespace {

using namespace elgen::runtime;
using Model = elgen::models::table_ball;

constexpr double g = 9.8, w = 10.0, e = 0.5, T = 2 * M_PI / w;
// The smallest amplitude with a period-1 orbit (the fold: both branches are born there) and the
// period doubling on the stable branch: (A w^2)^2 = (2 g (1 + e^2) / (1 + e)^2)^2 + (pi g (1 - e) / (1 + e))^2.
const double A_fold = M_PI * g * (1 - e) / (w * w * (1 + e));
const double A_pd = std::hypot(2 * g * (1 + e * e) / ((1 + e) * (1 + e)), M_PI* g*(1 - e) / (1 + e)) / (w * w);

// The period-1 orbit at amplitude A in closed form (the derivation is in tangent_test.cpp): the
// ball leaves with v+ = g T / 2 when the table's velocity is V = A w cos(w t*) =
// g T (1 - e) / (2 (1 + e)); sin(w t*) > 0 on the branch that is stable at first, < 0 on the other.
struct table_orbit {
  double phase;  // w t* in (-pi, pi]
  double v_plus;
  std::vector<std::complex<double>> multipliers;
};

table_orbit closed_form(double A, bool upper) {
  const double V = g * T * (1 - e) / (2 * (1 + e)), c = V / (A * w);
  const double sn = (upper ? 1 : -1) * std::sqrt(std::max(0.0, 1 - c * c));
  table_orbit o;
  o.phase = std::atan2(sn, c);
  o.v_plus = g * T / 2;
  const double a = (1 + e) / g, dV = -A * w * w * sn;
  Eigen::Matrix2d J;
  J << 1, a, (1 + e) * dV, ((1 + e) * dV + e * g) * a - e;
  o.multipliers = eigenvalues(J.data(), 2);
  return o;
}

lagrangian_system<Model> table(double A) {
  lagrangian_system<Model> s;
  s.p = {g, 1.0, A, w, e};
  return s;
}

// A branch of a forced oscillator's orbits (section event 0, period T) in parameter `which` from
// `from` to `to`, at tolerances tight enough for the shooting references.
continuation_options forced_branch(std::size_t which, double from, double to, double period) {
  continuation_options o;
  o.parameter = which;
  o.from = from, o.to = to;
  o.orbit.event = 0;
  o.orbit.period = period;
  o.orbit.t_limit = 2 * period;
  o.orbit.run.integrator.rtol = o.orbit.run.integrator.atol = 1e-12;
  o.orbit.tolerance = 1e-10;
  return o;
}

continuation_options options(double from, double to) {
  continuation_options o = forced_branch(2, from, to, T);  // in A
  EXPECT_STREQ(Model::parameter_names[o.parameter], "A");
  o.orbit.t_limit = 5 * T;
  return o;
}

// A start near the closed-form orbit at A (off it, so that the branch's first Newton solve works).
branch_result branch_from(double from, bool upper, const continuation_options& o) {
  const table_orbit exact = closed_form(from, upper);
  const double t0 = exact.phase / w + 1e-3;
  return continue_periodic_orbits(table(from), t0,
                                  lagrangian_system<Model>::vector(from * std::sin(w * t0), exact.v_plus * 1.001), o);
}
branch_result branch_from(double from, double to, bool upper) { return branch_from(from, upper, options(from, to)); }

double distance(std::vector<std::complex<double>> a, std::vector<std::complex<double>> b) {
  auto order = [](auto x, auto y) { return x.real() != y.real() ? x.real() < y.real() : x.imag() < y.imag(); };
  std::sort(a.begin(), a.end(), order);
  std::sort(b.begin(), b.end(), order);
  double d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

// Every point (a labelled one too) on the closed form of its branch.
void expect_on_closed_form(const branch_point& p, bool upper) {
  const table_orbit exact = closed_form(p.parameter, upper);
  EXPECT_NEAR(std::remainder(w * p.t_section - exact.phase, 2 * M_PI), 0.0, 1e-7)
      << "A = " << p.parameter << " " << p.label;
  EXPECT_NEAR(p.state[1], exact.v_plus, 1e-7) << "A = " << p.parameter;
  EXPECT_NEAR(p.state[0], p.parameter * std::sin(w * p.t_section), 1e-9);
  ASSERT_EQ(p.multipliers.size(), 2u);
  EXPECT_LT(distance(p.multipliers, exact.multipliers), 1e-6) << "A = " << p.parameter << " " << p.label;
  EXPECT_DOUBLE_EQ(p.period, T);
}

TEST(continuation, table_ball_branch_equals_its_closed_form_and_locates_the_period_doubling) {
  const double from = 1.1 * A_fold, to = 2.0 * A_fold;
  const branch_result b = branch_from(from, to, true);
  ASSERT_TRUE(b.started) << b.message;
  ASSERT_TRUE(b.reached) << b.message;
  EXPECT_NE(b.message.find("reached"), std::string::npos) << b.message;
  ASSERT_GE(b.points.size(), 10u);
  EXPECT_NEAR(b.points.front().parameter, from, 1e-15);
  EXPECT_EQ(b.points.back().label, "end");
  EXPECT_NEAR(b.points.back().parameter, to, 1e-15);
  std::size_t doublings = 0;
  double previous = from;
  for (const branch_point& p : b.points) {
    expect_on_closed_form(p, true);
    EXPECT_GE(p.parameter, previous - 1e-12) << "the branch has no fold: A only grows";
    previous = p.parameter;
    if (p.label == "period_doubling") {
      ++doublings;
      EXPECT_NEAR(p.parameter / A_pd, 1.0, 1e-7);
      // A multiplier at -1 there.
      double nearest = 1e300;
      for (auto m : p.multipliers) nearest = std::min(nearest, std::abs(m + 1.0));
      EXPECT_LT(nearest, 1e-6);
    } else if (p.label.empty()) {
      EXPECT_EQ(p.stable, p.parameter < A_pd) << "A = " << p.parameter;
    }
    EXPECT_TRUE(p.label.empty() || p.label == "period_doubling" || p.label == "end") << p.label;
  }
  EXPECT_EQ(doublings, 1u);
}

// Downwards from the stable branch: the fold at A_fold (a multiplier through +1, where the
// branch turns), then the other branch (sin(w t*) < 0, a saddle) back up and out of the range.
TEST(continuation, table_ball_branch_turns_at_the_fold) {
  const double from = 1.3 * A_fold, to = 0.5 * A_fold;
  const branch_result b = branch_from(from, to, true);
  ASSERT_TRUE(b.started) << b.message;
  ASSERT_TRUE(b.reached) << b.message;
  EXPECT_NE(b.message.find("turned back"), std::string::npos) << b.message;
  const auto fold =
      std::find_if(b.points.begin(), b.points.end(), [](const branch_point& p) { return p.label == "fold"; });
  ASSERT_NE(fold, b.points.end());
  EXPECT_EQ(std::count_if(b.points.begin(), b.points.end(), [](const branch_point& p) { return p.label == "fold"; }),
            1);
  EXPECT_NEAR(fold->parameter / A_fold, 1.0, 1e-6);
  double nearest = 1e300;
  for (auto m : fold->multipliers) nearest = std::min(nearest, std::abs(m - 1.0));
  EXPECT_LT(nearest, 1e-5);
  for (auto p = b.points.begin(); p != b.points.end(); ++p) {
    if (p == fold) continue;
    const bool upper = p < fold;
    expect_on_closed_form(*p, upper);
    if (!upper) {
      EXPECT_FALSE(p->stable) << "A = " << p->parameter << ": the lower branch is a saddle";
    }
  }
  EXPECT_EQ(b.points.back().label, "end");
  EXPECT_NEAR(b.points.back().parameter, from, 1e-15);
}

// At every tolerance the period doubling is where the closed form puts it, to the accuracy the
// integration allows.
TEST(continuation, period_doubling_at_every_tolerance) {
  for (double rtol : {1e-6, 1e-8, 1e-10, 1e-13}) {
    const double from = 1.2 * A_fold;
    continuation_options o = options(from, 1.8 * A_fold);
    o.orbit.run.integrator.rtol = o.orbit.run.integrator.atol = rtol;
    o.orbit.tolerance = std::max(1e-12, 100 * rtol);
    const branch_result b = branch_from(from, true, o);
    ASSERT_TRUE(b.reached) << "rtol " << rtol << ": " << b.message;
    const auto pd = std::find_if(b.points.begin(), b.points.end(),
                                 [](const branch_point& p) { return p.label == "period_doubling"; });
    ASSERT_NE(pd, b.points.end()) << "rtol " << rtol;
    EXPECT_NEAR(pd->parameter / A_pd, 1.0, std::max(1e-7, 1e3 * rtol)) << "rtol " << rtol;
  }
}

// The table ball's impact map in closed form, independent of the integrator: from an impact at
// t with the ball leaving at u (position A sin(w t)), the next impact is the first root tau > 0
// of A sin(w t) + u tau - g tau^2 / 2 = A sin(w (t + tau)) (scanned, then bisected), where
// Newton's law gives u' = (1 + e) V - e (u - g tau), V the table's velocity.
std::array<double, 2> impact_map(double A, double t, double u) {
  auto gap = [&](double tau) {
    return A * std::sin(w * t) + u * tau - g * tau * tau / 2 - A * std::sin(w * (t + tau));
  };
  double lo = 1e-9, hi = lo;
  const double dt = T / 2000;
  while (gap(hi) > 0) lo = hi, hi += dt;
  for (int i = 0; i < 200 && hi - lo > 1e-16 * hi; ++i) {
    const double mid = (lo + hi) / 2;
    (gap(mid) > 0 ? lo : hi) = mid;
  }
  const double tau = (lo + hi) / 2, V = A * w * std::cos(w * (t + tau));
  return {t + tau, (1 + e) * V - e * (u - g * tau)};
}

// With switching: the period doubling at its closed-form amplitude, then the doubled branch
// (2 returns, period 2 T), every point of which is a fixed point of the closed-form impact map
// applied twice and not once, with the multipliers of that twice-applied map (by differences);
// the doubling found on it (the cascade's period 4) has that map's multiplier -1.
TEST(continuation, switches_at_the_period_doubling_onto_the_doubled_branch) {
  const double from = 1.2 * A_fold, to = 1.6 * A_fold;
  continuation_options o = options(from, to);
  o.switch_at_doubling = true;
  const branch_result b = branch_from(from, true, o);
  ASSERT_TRUE(b.reached) << b.message;
  EXPECT_TRUE(b.switched);
  const auto pd = std::find_if(b.points.begin(), b.points.end(),
                               [](const branch_point& p) { return p.label == "period_doubling"; });
  ASSERT_NE(pd, b.points.end());
  EXPECT_NEAR(pd->parameter / A_pd, 1.0, 1e-7);
  EXPECT_EQ(pd->returns, 1u);
  std::size_t doubled = 0, cascade = 0;
  for (auto p = pd + 1; p != b.points.end(); ++p) {
    EXPECT_EQ(p->returns, 2u);
    EXPECT_DOUBLE_EQ(p->period, 2 * T);
    EXPECT_GT(p->parameter, A_pd) << "the doubling is supercritical: the doubled branch lies beyond it";
    const double t = p->t_section, u = p->state[1];
    const auto once = impact_map(p->parameter, t, u), twice = impact_map(p->parameter, once[0], once[1]);
    EXPECT_NEAR(twice[0] - t, 2 * T, 1e-8) << "A = " << p->parameter;
    EXPECT_NEAR(twice[1], u, 1e-7) << "A = " << p->parameter;
    if (p->parameter > 1.02 * A_pd) {
      EXPECT_GT(std::abs(once[1] - u), 1e-3) << "A = " << p->parameter << ": a period-1 point";
    }
    // The multipliers of the twice-applied map on (t, u), by central differences.
    auto map2 = [&](double dt, double du) {
      const auto a = impact_map(p->parameter, t + dt, u + du);
      return impact_map(p->parameter, a[0], a[1]);
    };
    const double h = 1e-6;
    Eigen::Matrix2d J;
    for (int j = 0; j < 2; ++j) {
      const auto plus = map2(j == 0 ? h : 0, j == 1 ? h : 0), minus = map2(j == 0 ? -h : 0, j == 1 ? -h : 0);
      J(0, j) = (plus[0] - minus[0]) / (2 * h);
      J(1, j) = (plus[1] - minus[1]) / (2 * h);
    }
    const auto independent = eigenvalues(J.data(), 2);
    EXPECT_LT(distance(p->multipliers, independent), 1e-5) << "A = " << p->parameter;
    if (p->label == "period_doubling") {  // the next doubling of the cascade (period 4)
      double nearest = 1e300;
      for (auto m : independent) nearest = std::min(nearest, std::abs(m + 1.0));
      EXPECT_LT(nearest, 1e-5) << "A = " << p->parameter;
      ++cascade;
    }
    doubled += p->label.empty();
  }
  EXPECT_GE(doubled, 5u);
  EXPECT_EQ(cascade, 1u) << "the doubled branch doubles again before 1.6 A_fold";
  EXPECT_EQ(b.points.back().label, "end");
  EXPECT_NEAR(b.points.back().parameter, to, 1e-15);
}

// A forced damped oscillator with a stop at x = d: its non-impacting orbit has the amplitude
// a = F / sqrt((k - m w^2)^2 + (c w)^2), and grazes the stop where a = d. Continued in F, the
// branch ends at that grazing (labelled, at the closed form to the orbit's accuracy) and says so;
// every point before it is the linear steady state (its multipliers exp(-c T / 2m) in modulus).
TEST(continuation, forced_oscillator_branch_ends_at_the_grazing_of_its_stop) {
  using Stop = elgen::models::forced_stop;
  lagrangian_system<Stop> s;
  ASSERT_STREQ(Stop::parameter_names[3], "F");
  const double m = s.p[0], k = s.p[1], c = s.p[2], w = s.p[4], d = s.p[5], period = 2 * M_PI / w;
  const double impedance = std::hypot(k - m * w * w, c * w), F_graze = d * impedance;
  for (double rtol : {1e-9, 1e-12}) {
    continuation_options o;
    o.parameter = 3;
    o.from = 0.8, o.to = 1.6;
    o.orbit.event = 0;
    o.orbit.period = period;
    o.orbit.t_limit = 2 * period;
    o.orbit.run.integrator.rtol = o.orbit.run.integrator.atol = rtol;
    o.orbit.tolerance = 100 * rtol;
    s.p[3] = o.from;
    const branch_result b = continue_periodic_orbits(s, 0.0, lagrangian_system<Stop>::vector(0.0, 0.0), o);
    ASSERT_TRUE(b.started) << b.message;
    EXPECT_FALSE(b.reached);
    EXPECT_NE(b.message.find("grazing of 'stop'"), std::string::npos) << b.message;
    ASSERT_FALSE(b.points.empty());
    const branch_point& graze = b.points.back();
    EXPECT_EQ(graze.label, "grazing");
    EXPECT_NEAR(graze.parameter / F_graze, 1.0, 1e4 * rtol) << "rtol " << rtol;
    for (const branch_point& p : b.points) {
      // On the steady state x = a cos(w t - phi): (x, x_dot / w) on the circle of radius a.
      const double a = p.parameter / impedance;
      EXPECT_NEAR(std::hypot(p.state[0], p.state[1] / w), a, 1e3 * rtol) << "F = " << p.parameter;
      for (const auto& mu : p.multipliers) EXPECT_NEAR(std::abs(mu), std::exp(-c * period / (2 * m)), 1e-6);
    }
  }
}

// A forced oscillator's stroboscopic map x'' = a(t, x, x') by a fixed-step RK4 (4000 steps a
// period), written here independently of the runtime: from (x, v) at t = 0 to t = period.
template <class Acceleration>
std::array<double, 2> rk4_period_map(const Acceleration& a, double period, double x, double v) {
  const int steps = 4000;
  const double h = period / steps;
  double t = 0;
  for (int i = 0; i < steps; ++i, t = i * h) {
    const double k1x = v, k1v = a(t, x, v);
    const double k2x = v + h / 2 * k1v, k2v = a(t + h / 2, x + h / 2 * k1x, v + h / 2 * k1v);
    const double k3x = v + h / 2 * k2v, k3v = a(t + h / 2, x + h / 2 * k2x, v + h / 2 * k2v);
    const double k4x = v + h * k3v, k4v = a(t + h, x + h * k3x, v + h * k3v);
    x += h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
    v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
  }
  return {x, v};
}

// The Duffing oscillator's stroboscopic map (rk4_period_map).
struct duffing_reference {
  double m, c, k, b, w;
  std::array<double, 2> period_map(double F, double x, double v) const {
    const auto a = [&](double t, double x_, double v_) {
      return (F * std::cos(w * t) - c * v_ - k * x_ - b * x_ * x_ * x_) / m;
    };
    return rk4_period_map(a, 2 * M_PI / w, x, v);
  }
  // The branch parametrized by the section's position xs: (v, F) with P(xs, v; F) = (xs, v), by
  // Newton's method with differences, from the guess.
  void solve_at(double xs, double& v, double& F) const {
    for (int it = 0; it < 20; ++it) {
      auto r = [&](double v_, double F_) {
        const auto p = period_map(F_, xs, v_);
        return std::array<double, 2>{p[0] - xs, p[1] - v_};
      };
      const auto r0 = r(v, F);
      if (std::hypot(r0[0], r0[1]) < 1e-13) return;
      const double h = 1e-7;
      const auto rv = r(v + h, F), rF = r(v, F + h);
      const double a11 = (rv[0] - r0[0]) / h, a21 = (rv[1] - r0[1]) / h, a12 = (rF[0] - r0[0]) / h,
                   a22 = (rF[1] - r0[1]) / h, det = a11 * a22 - a12 * a21;
      v -= (a22 * r0[0] - a12 * r0[1]) / det;
      F -= (-a21 * r0[0] + a11 * r0[1]) / det;
    }
  }
  // The extremal F of the branch near xs (a fold in F), by golden-section search in xs.
  double fold_near(double xs, double v, double F, bool maximum) const {
    double lo = xs - 0.05, hi = xs + 0.05;
    const double ratio = (std::sqrt(5.0) - 1) / 2;
    auto F_at = [&](double x) {
      double v_ = v, F_ = F;
      solve_at(x, v_, F_);
      return maximum ? F_ : -F_;
    };
    double a = hi - ratio * (hi - lo), b = lo + ratio * (hi - lo), fa = F_at(a), fb = F_at(b);
    for (int i = 0; i < 60; ++i) {
      if (fa > fb) {
        hi = b, b = a, fb = fa, a = hi - ratio * (hi - lo), fa = F_at(a);
      } else {
        lo = a, a = b, fa = fb, b = lo + ratio * (hi - lo), fb = F_at(b);
      }
    }
    return maximum ? std::max(fa, fb) : -std::max(fa, fb);
  }
};

namespace {

// The branch's points labelled `label`.
std::vector<branch_point> labelled(const branch_result& b, const std::string& label) {
  std::vector<branch_point> out;
  for (const auto& p : b.points)
    if (p.label == label) out.push_back(p);
  return out;
}

}  // namespace

// A fold on a smooth forced oscillator: the hardening Duffing oscillator above its resonance,
// continued in F, turns twice (the jump phenomenon's folds); each fold is where the branch's F,
// parametrized by the section position, is extremal in an independent RK4 shooting computation.
TEST(continuation, duffing_folds_equal_an_independent_shooting_reference) {
  using Duffing = elgen::models::duffing;
  lagrangian_system<Duffing> s;
  ASSERT_STREQ(Duffing::parameter_names[4], "F");
  const duffing_reference ref{s.p[0], s.p[1], s.p[2], s.p[3], s.p[5]};
  const double period = 2 * M_PI / ref.w;
  const continuation_options o = forced_branch(4, 0.3, 2.0, period);
  s.p[4] = o.from;
  // The small-amplitude orbit at F = 0.3 from rest: x = 0 at t = 0 is near it.
  const branch_result b = continue_periodic_orbits(s, 0.0, lagrangian_system<Duffing>::vector(-0.3, 0.0), o);
  ASSERT_TRUE(b.reached) << b.message;
  const std::vector<branch_point> folds = labelled(b, "fold");
  ASSERT_EQ(folds.size(), 2u);
  EXPECT_GT(folds[0].parameter, folds[1].parameter) << "up to the first fold, back down to the second";
  for (std::size_t i = 0; i < 2; ++i) {
    const branch_point& f = folds[i];
    ASSERT_NEAR(std::remainder(f.t_section, period), 0.0, 1e-9);
    const auto back = ref.period_map(f.parameter, f.state[0], f.state[1]);
    EXPECT_NEAR(back[0], f.state[0], 1e-8) << "not a fixed point of the reference's map";
    EXPECT_NEAR(back[1], f.state[1], 1e-8);
    const double reference = ref.fold_near(f.state[0], f.state[1], f.parameter, i == 0);
    EXPECT_NEAR(f.parameter / reference, 1.0, 1e-8) << "fold " << i;
    double nearest = 1e300;
    for (auto mu : f.multipliers) nearest = std::min(nearest, std::abs(mu - 1.0));
    EXPECT_LT(nearest, 1e-6);
  }
}

// The elastic bouncing ball: every height is periodic (a multiplier 1), so no branch in g exists;
// the continuation says so at the start instead of wandering along the family of heights.
TEST(continuation, refuses_to_continue_a_family_of_orbits) {
  using Ball = elgen::models::bouncing_ball;
  lagrangian_system<Ball> s;
  ASSERT_STREQ(Ball::parameter_names[2], "e");
  s.p[2] = 1.0;
  continuation_options o;
  o.parameter = 0;  // g
  o.from = s.p[0], o.to = 12.0;
  o.orbit.event = 0;
  o.orbit.run.integrator.rtol = o.orbit.run.integrator.atol = 1e-12;
  o.orbit.tolerance = 1e-10;
  const branch_result b = continue_periodic_orbits(s, 0.0, lagrangian_system<Ball>::vector(1.0, 0.0), o);
  EXPECT_TRUE(b.started) << b.message;
  EXPECT_FALSE(b.reached);
  EXPECT_EQ(b.points.size(), 1u);
  EXPECT_NE(b.message.find("family of periodic orbits"), std::string::npos) << b.message;
  // With e < 1 the ball's orbits shrink to rest: no orbit to start from, said as such.
  s.p[2] = 0.8;
  const branch_result none = continue_periodic_orbits(s, 0.0, lagrangian_system<Ball>::vector(1.0, 0.0), o);
  EXPECT_FALSE(none.started);
}

TEST(continuation, refuses_an_empty_range_and_says_when_no_orbit_starts_it) {
  const branch_result empty = branch_from(1.2 * A_fold, 1.2 * A_fold, true);
  EXPECT_FALSE(empty.started);
  EXPECT_NE(empty.message.find("range is empty"), std::string::npos) << empty.message;
  // Below the fold there is no period-1 orbit to start from.
  const branch_result none = continue_periodic_orbits(
      table(0.5 * A_fold), 0.0, lagrangian_system<Model>::vector(0.0, g * T / 2), options(0.5 * A_fold, 0.9 * A_fold));
  EXPECT_FALSE(none.started);
  EXPECT_NE(none.message.find("no periodic orbit"), std::string::npos) << none.message;
}

// The test functions change sign where a multiplier crosses +1, -1, or a complex pair the circle,
// and a real pair whose product passes 1 is no Neimark-Sacker point.
TEST(continuation, test_functions_change_sign_at_their_bifurcations) {
  using detail::test_value;
  using C = std::complex<double>;
  EXPECT_LT(
      test_value({C(0.9, 0), C(0.2, 0)}, detail::fold_test) * test_value({C(1.1, 0), C(0.2, 0)}, detail::fold_test), 0);
  EXPECT_LT(test_value({C(-0.9, 0), C(0.2, 0)}, detail::period_doubling_test) *
                test_value({C(-1.1, 0), C(0.2, 0)}, detail::period_doubling_test),
            0);
  EXPECT_GT(
      test_value({C(-0.9, 0), C(0.2, 0)}, detail::fold_test) * test_value({C(-1.1, 0), C(0.2, 0)}, detail::fold_test),
      0);
  const double a = 0.7;
  EXPECT_LT(test_value({std::polar(0.95, a), std::polar(0.95, -a)}, detail::neimark_sacker_test) *
                test_value({std::polar(1.05, a), std::polar(1.05, -a)}, detail::neimark_sacker_test),
            0);
  EXPECT_TRUE(detail::has_complex_pair_on_circle({std::polar(1.0, a), std::polar(1.0, -a)}, 1e-9));
  EXPECT_FALSE(detail::has_complex_pair_on_circle({C(2.0, 0), C(0.5, 0)}, 1e-9));
}

}  // namespace

// The forced van der Pol oscillator's stroboscopic map (rk4_period_map), T = 2 pi / w.
struct van_der_pol_reference {
  double mu, w;
  std::array<double, 2> period_map(double F, double x, double v) const {
    const auto a = [&](double t, double x_, double v_) { return mu * (1 - x_ * x_) * v_ - x_ + F * std::cos(w * t); };
    return rk4_period_map(a, 2 * M_PI / w, x, v);
  }
  // The fixed point at F by Newton's method with differences (from the guess), and the modulus
  // of its map's multipliers (the map is 2 x 2: the determinant is |mu|^2 for a complex pair).
  double complex_modulus(double F, double& x, double& v) const {
    const double h = 1e-7;
    double J[4] = {};
    for (int it = 0; it < 30; ++it) {
      const auto p = period_map(F, x, v), px = period_map(F, x + h, v), pv = period_map(F, x, v + h);
      J[0] = (px[0] - p[0]) / h, J[1] = (pv[0] - p[0]) / h, J[2] = (px[1] - p[1]) / h, J[3] = (pv[1] - p[1]) / h;
      const double r0 = p[0] - x, r1 = p[1] - v;
      const double a = J[0] - 1, b = J[1], c = J[2], d = J[3] - 1, det = a * d - b * c;
      x -= (d * r0 - b * r1) / det;
      v -= (-c * r0 + a * r1) / det;
      if (std::hypot(r0, r1) < 1e-13) break;
    }
    const double trace = J[0] + J[3], det = J[0] * J[3] - J[1] * J[2];
    EXPECT_LT(trace * trace, 4 * det) << "F = " << F << ": the reference's multipliers are not a complex pair";
    return std::sqrt(det);
  }
};

// A Neimark-Sacker bifurcation on a smooth forced oscillator: the forced van der Pol oscillator
// off its resonance, continued in F from the quasi-periodic side (an unstable focus of the
// stroboscopic map) into locking, is labelled neimark_sacker where its complex pair crosses the
// unit circle; that F is where an independent RK4 shooting computation's pair has modulus 1
// (bisection), and the branch is unstable below it and stable above.
TEST(continuation, a_neimark_sacker_point_equals_an_independent_shooting_reference) {
  using VdP = elgen::models::forced_van_der_pol;
  lagrangian_system<VdP> s;
  ASSERT_STREQ(VdP::parameter_names[1], "F");
  const van_der_pol_reference ref{s.p[0], s.p[2]};
  const double period = 2 * M_PI / ref.w;
  const continuation_options o = forced_branch(1, 0.3, 0.5, period);
  s.p[1] = o.from;
  // Near the (unstable) orbit at F = 0.3, as a plain run's section points approach it.
  double x0 = -0.98, v0 = -0.74;
  const double mu_at_from = ref.complex_modulus(o.from, x0, v0);
  ASSERT_GT(mu_at_from, 1.05);
  const branch_result b = continue_periodic_orbits(s, 0.0, lagrangian_system<VdP>::vector(x0, v0), o);
  ASSERT_TRUE(b.reached) << b.message;
  const std::vector<branch_point> ns = labelled(b, "neimark_sacker");
  ASSERT_EQ(ns.size(), 1u);
  for (const auto& m : ns[0].multipliers) {
    EXPECT_NEAR(std::abs(m), 1.0, 1e-6);
    EXPECT_GT(std::abs(m.imag()), 0.1);
  }
  for (const auto& p : b.points)
    if (p.label.empty()) {
      EXPECT_EQ(p.stable, p.parameter > ns[0].parameter) << "F = " << p.parameter;
    }
  // The reference: bisection on |mu(F)| - 1 between F = 0.3 and 0.5.
  double lo = 0.3, hi = 0.5, x = x0, v = v0;
  for (int i = 0; i < 40; ++i) {
    const double mid = (lo + hi) / 2;
    double xm = x, vm = v;
    if (ref.complex_modulus(mid, xm, vm) > 1) {
      lo = mid, x = xm, v = vm;
    } else {
      hi = mid;
    }
  }
  EXPECT_NEAR(ns[0].parameter, (lo + hi) / 2, 1e-7);  // they agree to 7e-9
  const auto back = ref.period_map(ns[0].parameter, ns[0].state[0], ns[0].state[1]);
  EXPECT_NEAR(back[0], ns[0].state[0], 1e-8) << "not a fixed point of the reference's map";
  EXPECT_NEAR(back[1], ns[0].state[1], 1e-8);
}

// A branch in a control's value (tests/models/vibrating_table_height.toml: the table's mean
// height h, held between events): the motion shifts with h, so every point leaves the table at
// g T / 2 at the same phase, its section height is h + A sin(w t*) and its multipliers are those
// at h = 0.
TEST(continuation, a_branch_in_a_controls_value_shifts_with_it) {
  using Raised = elgen::models::vibrating_table_height;
  lagrangian_system<Raised> s;
  ASSERT_STREQ(Raised::control_names[0], "h");
  const double g = s.p[0], A = s.p[2], w = s.p[3], e = s.p[4], T = 2 * M_PI / w, V = g * T * (1 - e) / (2 * (1 + e));
  continuation_options o;
  o.parameter = 0;
  o.control = true;
  o.from = 0, o.to = 0.5;
  o.orbit.event = 0;
  o.orbit.period = T;
  o.orbit.t_limit = 2 * T;
  o.orbit.run.integrator.rtol = o.orbit.run.integrator.atol = 1e-12;
  o.orbit.tolerance = 1e-10;
  // Just after the stable orbit's impact at h = 0 (models/vibrating_table.toml's start).
  const double t0 = std::acos(V / (A * w)) / w + 1e-3;
  const lagrangian_system<Raised>::vector y0(A * std::sin(w * t0) + 1e-3 * (g * T / 2), g * T / 2);
  const branch_result b = continue_periodic_orbits(s, t0, y0, o);
  ASSERT_TRUE(b.reached) << b.message;
  ASSERT_GE(b.points.size(), 5u);
  for (const auto& p : b.points) {
    SCOPED_TRACE("h = " + std::to_string(p.parameter));
    EXPECT_NEAR(p.state[1], g * T / 2, 1e-8);
    EXPECT_NEAR(std::remainder(w * p.t_section - std::acos(V / (A * w)), 2 * M_PI), 0.0, 1e-8);
    EXPECT_NEAR(p.state[0], p.parameter + A * std::sin(w * p.t_section), 1e-10);
    EXPECT_LT(distance(p.multipliers, b.points.front().multipliers), 1e-7);
  }
  EXPECT_DOUBLE_EQ(b.points.back().parameter, 0.5);
  // Not a control of the model: refused.
  o.parameter = 1;
  EXPECT_EQ(continue_periodic_orbits(s, t0, y0, o).message, "no such control");
}
