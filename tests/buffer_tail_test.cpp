// The furze pivot's buffers (the swing paper's reset (6.1): theta1_dot -> -r theta1_dot, every
// other variable unchanged) where their impacts accumulate: the tail of impacts and the contact
// after it follow the reset's own law (theta1 held at the buffer, theta2 with its free
// acceleration), not Newton's impulse along M^-1 G^T (which would change theta2_dot at every
// buffer impact). Checked against an independent reference written here: the equations of
// motion derived by hand, fourth-order Runge-Kutta steps, every buffer crossing located by
// bisection and reset by (6.1), and no contact mode at all: once the rebounds are shorter than
// a few steps, each step that crosses the buffer is reset there (the chatter resolved by the
// reset itself, down to the step size), and the first step that stays off the buffer is the
// release. And: accumulation and release times converge as the tolerance shrinks.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "elgen/runtime/simulation.hpp"
#include "furze_pivot_runs.hpp"
#include "run_log.hpp"
#include "runtime_support.hpp"

using namespace elgen::runtime;
namespace models = elgen::models;
using elgen::testing::default_state;

namespace {

using fp = models::furze_pivot;

// ---- the reference ---------------------------------------------------------------------------

struct pivot {
  double g = 9.8, m1 = 1, m2 = 80, l1 = 0.05, l2 = 2.5, theta_star = 0.5, r = 0.3;
};
using state4 = std::array<double, 4>;  // theta1, theta2, theta1_dot, theta2_dot

// By hand: T = (m1 + m2) l1^2 th1'^2 / 2 + m2 l2^2 th2'^2 / 2 + m2 l1 l2 sin th1 sin th2 th1' th2',
// V = -(m1 + m2) g l1 cos th1 - m2 g l2 cos th2; M q'' = f with
//   f1 = -m2 l1 l2 sin th1 cos th2 th2'^2 - (m1 + m2) g l1 sin th1,
//   f2 = -m2 l1 l2 cos th1 sin th2 th1'^2 - m2 g l2 sin th2.
state4 derivative(const pivot& p, const state4& y) {
  const double s1 = std::sin(y[0]), c1 = std::cos(y[0]), s2 = std::sin(y[1]), c2 = std::cos(y[1]);
  const double M11 = (p.m1 + p.m2) * p.l1 * p.l1, M22 = p.m2 * p.l2 * p.l2, M12 = p.m2 * p.l1 * p.l2 * s1 * s2;
  const double f1 = -p.m2 * p.l1 * p.l2 * s1 * c2 * y[3] * y[3] - (p.m1 + p.m2) * p.g * p.l1 * s1;
  const double f2 = -p.m2 * p.l1 * p.l2 * c1 * s2 * y[2] * y[2] - p.m2 * p.g * p.l2 * s2;
  const double det = M11 * M22 - M12 * M12;
  return {y[2], y[3], (M22 * f1 - M12 * f2) / det, (M11 * f2 - M12 * f1) / det};
}

state4 rk4(const pivot& p, const state4& y, double h) {
  auto add = [](const state4& a, const state4& b, double c) {
    state4 s;
    for (int i = 0; i < 4; ++i) s[i] = a[i] + c * b[i];
    return s;
  };
  const state4 k1 = derivative(p, y), k2 = derivative(p, add(y, k1, h / 2)), k3 = derivative(p, add(y, k2, h / 2)),
               k4 = derivative(p, add(y, k3, h));
  state4 out;
  for (int i = 0; i < 4; ++i) out[i] = y[i] + h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
  return out;
}

// Which buffer y is beyond: +1 the upper, -1 the lower, 0 none.
int beyond(const pivot& p, const state4& y) { return y[0] > p.theta_star ? 1 : y[0] < -p.theta_star ? -1 : 0; }

struct reference_run {
  std::vector<double> releases;       // the first step off the buffer after a chatter
  std::vector<double> first_impacts;  // the first buffer impact after each release
};

// From y0 at t = 0 to t_end: free flight in steps of h_free (a crossing located by bisection
// and reset by (6.1)); once a rebound's flight is below 20 h_chatter, steps of h_chatter, each
// crossing reset where the step ends (on the buffer).
reference_run reference(const pivot& p, state4 y, double t_end, double h_free, double h_chatter) {
  reference_run out;
  double t = 0;
  bool chatter = false, released = false;
  while (t < t_end) {
    if (chatter) {
      const state4 next = rk4(p, y, h_chatter);
      const int side = beyond(p, next);
      t += h_chatter;
      y = next;
      if (side != 0) {
        y[0] = side * p.theta_star;
        y[2] = -p.r * y[2];
      } else {
        chatter = false;  // a step off the buffer: released
        out.releases.push_back(t - h_chatter);
        released = true;
      }
      continue;
    }
    const double h = std::min(h_free, t_end - t);
    const state4 next = rk4(p, y, h);
    const int side = beyond(p, next);
    if (side == 0) {
      y = next;
      t += h;
      continue;
    }
    double lo = 0, hi = h;  // the crossing within the step
    for (int i = 0; i < 60 && hi - lo > 1e-16; ++i) {
      const double mid = (lo + hi) / 2;
      (beyond(p, rk4(p, y, mid)) == side ? hi : lo) = mid;
    }
    y = rk4(p, y, hi);
    t += hi;
    if (released) out.first_impacts.push_back(t);
    released = false;
    y[0] = side * p.theta_star;
    y[2] = -p.r * y[2];
    const double a = std::abs(derivative(p, y)[2]);
    chatter = 2 * std::abs(y[2]) / a < 20 * h_chatter && side * derivative(p, y)[2] > 0;
    if (chatter) y[2] = 0;
  }
  return out;
}

}  // namespace

namespace {

// elgen's release times and the first buffer impact after each, to t_end.
reference_run elgen_run(double tol, double t_end) {
  const lagrangian_system<fp> s;
  run_options o;
  o.t_end = t_end;
  o.sample_dt = 0.01;
  o.integrator.rtol = o.integrator.atol = tol;
  const auto log = elgen::testing::record_run(s, default_state<fp>(), o);
  EXPECT_EQ(log.result.status, outcome::completed) << log.result.message;
  reference_run out;
  bool released = false;
  for (const auto& e : log.events) {
    const bool release = e.label.rfind("release:", 0) == 0;
    if (release) out.releases.push_back(e.time);
    if (released && !release) out.first_impacts.push_back(e.time);
    released = release;
  }
  return out;
}

const state4 figure_6_start{-0.5, 1.931, 0.659, -1.378};

}  // namespace

TEST(buffer_tail, contact_follows_the_reset_like_a_reference_that_resolves_every_impact) {
  // The reference at two chatter steps: its first impacts after each release agree to 1e-9
  // (its releases move by the step).
  const double t_end = 11.5, h = 1e-6;
  const reference_run ref = reference(pivot{}, figure_6_start, t_end, 1e-4, h);
  const reference_run finer = reference(pivot{}, figure_6_start, t_end, 1e-4, h / 2);
  ASSERT_EQ(ref.releases.size(), 2u);
  ASSERT_EQ(ref.first_impacts.size(), 2u);
  ASSERT_EQ(finer.first_impacts.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) EXPECT_NEAR(ref.first_impacts[i], finer.first_impacts[i], 1e-9);
  for (double tol : {1e-8, 1e-10, 1e-12}) {
    const reference_run run = elgen_run(tol, t_end);
    ASSERT_EQ(run.releases.size(), 2u) << tol;
    ASSERT_EQ(run.first_impacts.size(), 2u) << tol;
    for (std::size_t i = 0; i < 2; ++i) {
      EXPECT_NEAR(run.releases[i], ref.releases[i], 5 * h) << "release " << i << " at " << tol;
      // Held by Newton's impulse instead (theta2 pushed by the buffer), the first release comes
      // 1.5e-3 s late, the next impact 5e-3 s early, the second accumulation 2.2 s early.
      EXPECT_NEAR(run.first_impacts[i], ref.first_impacts[i], 1e-8 + 1e4 * tol) << "impact " << i << " at " << tol;
    }
  }
}

TEST(buffer_tail, the_tail_leaves_theta2_its_free_motion) {
  // The zeno row sums the remaining tail of (6.1) impacts: theta1 onto the buffer at rest,
  // theta2_dot changed only by its free acceleration over the remaining time (Newton's
  // M-orthogonal projection would change it by a part of the removed theta1_dot).
  const lagrangian_system<fp> s;
  run_options o;
  o.t_end = 11.5;
  o.sample_dt = 0.01;
  for (double tol : {1e-8, 1e-12}) {
    o.integrator.rtol = o.integrator.atol = tol;
    const auto log = elgen::testing::record_run(s, default_state<fp>(), o);
    std::size_t zenos = 0;
    for (const auto& e : log.events) {
      if (e.label.rfind("zeno:", 0) != 0) continue;
      ++zenos;
      const double T = e.zeno_remainder;
      state4 before{e.y_before[0], e.y_before[1], 0.0, e.y_before[3]};
      const double a2 = derivative(pivot{}, before)[3];
      EXPECT_EQ(e.y_after[2], 0.0);
      const double allowed = 1e-3 * std::abs(a2 * T) + 1e-15;  // a2 changes along the remaining time
      EXPECT_NEAR(e.y_after[3] - e.y_before[3], a2 * T, allowed) << e.time << " at " << tol;
      // What the projection would have added: theta1_dot's removal times -w2/w1 = M12/M22.
      const pivot p;
      const double M12_over_M22 = p.l1 * std::sin(before[0]) * std::sin(before[1]) / p.l2;
      EXPECT_GT(std::abs(M12_over_M22 * e.y_before[2]), 10 * allowed) << "the test could not see the projection";
    }
    EXPECT_EQ(zenos, 2u) << tol;
  }
}

TEST(buffer_tail, accumulation_and_release_times_converge_with_the_tolerance) {
  // Successive tolerances: the same story, every accumulation and release within 10 times the
  // looser tolerance (of max(1, t)).
  const lagrangian_system<fp> s;
  const std::vector<double> tolerances = {1e-6, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13};
  std::vector<std::vector<std::pair<std::string, double>>> stories;
  for (double tol : tolerances) {
    run_options o;
    o.t_end = 14;
    o.sample_dt = 0.01;
    o.integrator.rtol = o.integrator.atol = tol;
    const auto log = elgen::testing::record_run(s, default_state<fp>(), o);
    ASSERT_EQ(log.result.status, outcome::completed) << log.result.message;
    stories.emplace_back();
    for (const auto& e : log.events)
      if (e.label.find(':') != std::string::npos) stories.back().emplace_back(e.label, e.time);
  }
  for (std::size_t i = 0; i + 1 < tolerances.size(); ++i) {
    const auto &a = stories[i], &b = stories[i + 1];
    ASSERT_EQ(a.size(), b.size()) << tolerances[i];
    ASSERT_GE(a.size(), 4u);
    for (std::size_t j = 0; j < a.size(); ++j) {
      EXPECT_EQ(a[j].first, b[j].first);
      EXPECT_NEAR(a[j].second, b[j].second, 10 * tolerances[i] * std::max(1.0, b[j].second))
          << a[j].first << " at " << tolerances[i] << " and " << tolerances[i + 1];
    }
  }
}

TEST(buffer_tail, a_start_beyond_a_buffer_is_refused_and_one_on_it_runs) {
  // A reset with a direction is a stop like an impact: (6.1) at the lower buffer (falling)
  // forbids theta1 < -theta_star. On the buffer exactly, moving off it, the run goes on.
  const lagrangian_system<fp> s;
  run_options o;
  o.t_end = 1;
  o.sample_dt = 0.01;
  auto y0 = default_state<fp>();
  for (double beyond : {-1e-3, -1.0}) {
    y0[0] = -0.5 + beyond;
    const auto log = elgen::testing::record_run(s, y0, o);
    EXPECT_EQ(log.result.status, outcome::inside_stop) << beyond;
    EXPECT_NE(log.result.message.find("lower_buffer"), std::string::npos) << log.result.message;
    EXPECT_TRUE(log.events.empty());
  }
  EXPECT_FALSE(fp::event_guard_moves[0] || fp::event_guard_moves[1]);  // fixed buffers
  y0[0] = 0.7;  // beyond the upper buffer (rising: forbids theta1 > theta_star)
  EXPECT_EQ(elgen::testing::record_run(s, y0, o).result.status, outcome::inside_stop);
  EXPECT_EQ(elgen::testing::record_run(s, default_state<fp>(), o).result.status, outcome::completed);
}
