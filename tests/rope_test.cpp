// Ropes watched by runs: a unilateral [[constraint]]'s force reaching zero ends the run with
// outcome slack at the slack:<name> event, located like a guard. Against references written
// here: the pendulum on a rope (slack where cos(theta) = (2 g - v0^2/l) / (3 g), reached at the
// time of a quadrature of 1/theta_dot), the spherical pendulum (its own RK4 with the tension by
// hand), two ropes in a chain (the tensions by Newton's balance of each mass, with the double
// pendulum's accelerations by hand) and the standing swing, whose rope holds a control.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "bouncy_rope_relaxed_runs.hpp"
#include "bouncy_rope_runs.hpp"
#include "elgen/runtime/simulation.hpp"
#include "elgen/runtime/slack_follow.hpp"
#include "rope_floor_relaxed_runs.hpp"
#include "rope_floor_runs.hpp"
#include "rope_pendulum_relaxed_runs.hpp"
#include "rope_pendulum_runs.hpp"
#include "rope_slope_relaxed_runs.hpp"
#include "rope_slope_runs.hpp"
#include "run_log.hpp"
#include "runtime_support.hpp"
#include "seated_rope_move_relaxed_runs.hpp"
#include "seated_rope_move_runs.hpp"
#include "spherical_rope_relaxed_runs.hpp"
#include "spherical_rope_runs.hpp"
#include "standing_swing_relaxed_runs.hpp"
#include "standing_swing_runs.hpp"
#include "two_ropes_relaxed_runs.hpp"
#include "two_ropes_runs.hpp"

using namespace elgen::runtime;
namespace models = elgen::models;

namespace {

constexpr double g = 9.8;

run_options tolerance(double rtol, double t_end, double sample_dt = 0.01) {
  run_options o;
  o.t_end = t_end;
  o.sample_dt = sample_dt;
  o.integrator.rtol = rtol;
  o.integrator.atol = rtol * 1e-2;
  return o;
}

// The model's output columns (its constraints' forces) at a sample.
template <class Model>
std::array<double, Model::n_outputs> forces(const lagrangian_system<Model>& s, double t,
                                            const typename lagrangian_system<Model>::vector& y) {
  std::array<double, Model::n_outputs> out{};
  const typename lagrangian_system<Model>::controls held{};  // (no finite-time moves)
  Model::outputs(t, y.data(), s.u.data(), s.p.data(), held.data(), held.data(), out.data());
  return out;
}

// ∫_a^b f by 5-point Gauss–Legendre on `panels` equal panels.
double integral(const std::function<double(double)>& f, double a, double b, int panels) {
  static const double x[5] = {0, -0.5384693101056831, 0.5384693101056831, -0.9061798459386640, 0.9061798459386640};
  static const double w[5] = {0.5688888888888889, 0.4786286704993665, 0.4786286704993665, 0.2369268850561891,
                              0.2369268850561891};
  double sum = 0;
  const double h = (b - a) / panels;
  for (int p = 0; p < panels; ++p)
    for (int i = 0; i < 5; ++i) sum += w[i] * f(a + h * (p + 0.5) + h / 2 * x[i]) * h / 2;
  return sum;
}

// ---- the pendulum on a rope -------------------------------------------------------------------

using rp = models::rope_pendulum;
constexpr double rope_l = 1.5, rope_m = 2;

struct slack_point {
  double angle = 0, time = 0;
};

// From the bottom with speed v0 = l theta_dot(0): the energy gives theta_dot(theta)^2 =
// v0^2/l^2 - 2 g/l (1 - cos theta), the tension m (l theta_dot^2 + g cos theta) = m (v0^2/l -
// 2 g + 3 g cos theta), zero at cos theta = (2 g - v0^2/l) / (3 g); the time to get there is
// the integral of 1/theta_dot over the angle (theta_dot > 0 all the way for v0^2 > 2 g l).
slack_point rope_slack(double v0) {
  slack_point s;
  s.angle = std::acos((2 * g - v0 * v0 / rope_l) / (3 * g));
  const auto inverse_rate = [&](double th) {
    return 1 / std::sqrt(v0 * v0 / (rope_l * rope_l) - 2 * g / rope_l * (1 - std::cos(th)));
  };
  s.time = integral(inverse_rate, 0, s.angle, 400);
  return s;
}

elgen::testing::run_log<rp> rope_run(double v0, const run_options& o, double theta0 = 0) {
  const lagrangian_system<rp> s;
  return elgen::testing::record_run(s, lagrangian_system<rp>::vector(theta0, v0 / rope_l), o);
}

TEST(rope, the_pendulum_goes_slack_where_and_when_the_closed_form_says) {
  for (const double v0 : {5.6, 6.5, 7.0, 7.5, 8.4}) {  // sqrt(2 g l) = 5.42 < v0 < sqrt(5 g l) = 8.57
    SCOPED_TRACE("v0 = " + std::to_string(v0));
    const slack_point ref = rope_slack(v0);
    const auto log = rope_run(v0, tolerance(1e-12, 5));
    ASSERT_EQ(log.result.status, outcome::slack) << log.result.message;
    ASSERT_EQ(log.events.size(), 1u);
    const auto& e = log.events.back();
    EXPECT_EQ(e.label, "slack:tension");
    EXPECT_NEAR(e.time, ref.time, 1e-10);
    EXPECT_NEAR(e.y_before[0], ref.angle, 1e-10);
    EXPECT_DOUBLE_EQ(log.result.t_stop, e.time);
    EXPECT_NE(log.result.message.find("the constraint 'tension' goes slack"), std::string::npos);
    // The tension column is positive before, zero (to rounding) at the end.
    const lagrangian_system<rp> s;
    for (std::size_t i = 0; i + 1 < log.rows.size(); ++i) EXPECT_GT(forces(s, log.times[i], log.rows[i])[0], 0.0);
    EXPECT_NEAR(forces(s, e.time, e.y_before)[0], 0.0, 1e-9 * rope_m * g);
  }
}

TEST(rope, the_slack_time_and_angle_converge_with_the_tolerance) {
  const double v0 = 7.0;
  const slack_point ref = rope_slack(v0);
  for (const double rtol : {1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13}) {
    const auto log = rope_run(v0, tolerance(rtol, 5));
    ASSERT_EQ(log.result.status, outcome::slack) << rtol;
    EXPECT_NEAR(log.result.t_stop, ref.time, 100 * rtol + 1e-13) << rtol;
    EXPECT_NEAR(log.events.back().y_before[0], ref.angle, 100 * rtol + 1e-13) << rtol;
  }
}

TEST(rope, a_swing_below_the_pivot_or_over_the_top_keeps_its_rope_taut) {
  for (const double v0 : {5.0, 9.0}) {  // below sqrt(2 g l); above sqrt(5 g l)
    const auto log = rope_run(v0, tolerance(1e-10, 6, 0.0005));
    EXPECT_EQ(log.result.status, outcome::completed) << v0 << ": " << log.result.message;
    const lagrangian_system<rp> s;
    double lowest = 1e300;
    for (std::size_t i = 0; i < log.rows.size(); ++i)
      lowest = std::min(lowest, forces(s, log.times[i], log.rows[i])[0]);
    // by hand: the lowest tension is at the highest point, m (v0^2/l - 2 g + 3 g cos theta_max)
    const double c = v0 < 6 ? 1 - v0 * v0 / (2 * g * rope_l) : -1;
    EXPECT_NEAR(lowest, rope_m * (v0 * v0 / rope_l - 2 * g + 3 * g * c), 1e-3) << v0;
  }
}

// Random starts at random tolerances, against the energy: E = l^2 theta_dot^2 / 2 - g l cos theta
// (per unit mass), the tension m (2 E / l + 3 g cos theta). A rope taut at the start goes slack
// iff 0 < E < 3 g l / 2, where cos theta = -2 E / (3 g l); otherwise it stays taut.
TEST(rope, random_starts_go_slack_where_the_energy_says_or_never) {
  std::mt19937_64 rng(20261224);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI), rate(-8, 8), exponent(6, 13);
  int slack = 0, taut = 0;
  for (int i = 0; i < 60; ++i) {
    const double theta0 = angle(rng), theta_dot0 = rate(rng), rtol = std::pow(10.0, -exponent(rng));
    const double E = rope_l * rope_l * theta_dot0 * theta_dot0 / 2 - g * rope_l * std::cos(theta0);
    const double T0 = rope_m * (2 * E / rope_l + 3 * g * std::cos(theta0));
    if (T0 < 1e-3 || std::abs(E) < 1e-2 || std::abs(E - 1.5 * g * rope_l) < 1e-2) continue;  // not at a boundary
    SCOPED_TRACE("theta0 = " + std::to_string(theta0) + ", theta_dot0 = " + std::to_string(theta_dot0) +
                 ", rtol = " + std::to_string(rtol));
    const lagrangian_system<rp> s;
    const auto log =
        elgen::testing::record_run(s, lagrangian_system<rp>::vector(theta0, theta_dot0), tolerance(rtol, 8));
    if (E > 0 && E < 1.5 * g * rope_l) {
      ++slack;
      ASSERT_EQ(log.result.status, outcome::slack) << log.result.message;
      EXPECT_NEAR(std::cos(log.events.back().y_before[0]), -2 * E / (3 * g * rope_l), 1e3 * rtol);
    } else {
      ++taut;
      EXPECT_EQ(log.result.status, outcome::completed) << log.result.message;
    }
  }
  EXPECT_GE(slack, 10);
  EXPECT_GE(taut, 10);
}

TEST(rope, a_rope_slack_at_the_start_ends_the_run_there) {
  // At rest at 2.5 rad the tension m g cos(2.5) is negative.
  const auto at_rest = rope_run(0.0, tolerance(1e-10, 3), 2.5);
  EXPECT_EQ(at_rest.result.status, outcome::slack);
  EXPECT_EQ(at_rest.result.t_stop, 0.0);
  EXPECT_NE(at_rest.result.message.find("is slack at the start"), std::string::npos) << at_rest.result.message;
  // At zero tension and falling: theta_dot = w with cos(theta0) = -l w^2 / g, the force's rate
  // -3 m g w sin(theta0) < 0. The rope goes slack at once.
  const double w = 1.0, theta0 = std::acos(-rope_l * w * w / g);
  const auto on_zero = rope_run(rope_l * w, tolerance(1e-10, 3), theta0);
  EXPECT_EQ(on_zero.result.status, outcome::slack) << on_zero.result.message;
  EXPECT_LT(on_zero.result.t_stop, 1e-9);
  // ... and rising (theta_dot = -w, towards the bottom): the rope tightens, the run goes on.
  const auto rising = rope_run(-rope_l * w, tolerance(1e-10, 0.5), theta0);
  EXPECT_EQ(rising.result.status, outcome::completed) << rising.result.message;
}

// ---- the slack phase: the relaxed model --------------------------------------------------------

using rr = models::rope_pendulum_relaxed;  // theta, r_l; its stop taut:tension keeps r_l <= l

// The projectile from where the rope went slack (position P0, velocity V0 perpendicular to it)
// until it is l from the pivot again: |P0 + V0 t - g t^2 / 2 z|^2 = l^2, the first root t > 0.
struct flight {
  double P0[2], V0[2], t_taut = 0;
  std::array<double, 2> at(double t) const { return {P0[0] + V0[0] * t, P0[1] + V0[1] * t - g * t * t / 2}; }
  std::array<double, 2> velocity(double t) const { return {V0[0], V0[1] - g * t}; }
};
flight projectile(double theta, double theta_dot) {
  flight f{{rope_l * std::sin(theta), -rope_l * std::cos(theta)},
           {rope_l * theta_dot * std::cos(theta), rope_l * theta_dot * std::sin(theta)}};
  const auto outside = [&](double t) {
    const auto p = f.at(t);
    return p[0] * p[0] + p[1] * p[1] - rope_l * rope_l;
  };
  double lo = 1e-3, hi = lo;
  while (outside(hi) < 0) lo = hi, hi += 1e-3;
  for (int i = 0; i < 80; ++i) ((outside((lo + hi) / 2) < 0) ? lo : hi) = (lo + hi) / 2;
  f.t_taut = (lo + hi) / 2;
  return f;
}

TEST(rope, the_slack_bob_flies_as_a_projectile_and_the_rope_jerks_taut_at_its_length) {
  const double v0 = 7.0;
  const slack_point slack = rope_slack(v0);
  const double theta_dot =
      std::sqrt(v0 * v0 / (rope_l * rope_l) - 2 * g / rope_l * (1 - std::cos(slack.angle)));  // (energy)
  const flight f = projectile(slack.angle, theta_dot);
  const lagrangian_system<rr> s;
  const auto log = elgen::testing::record_run(s, lagrangian_system<rr>::vector(slack.angle, rope_l, theta_dot, 0.0),
                                              tolerance(1e-12, f.t_taut + 0.5, 0.01));
  ASSERT_GE(log.events.size(), 1u) << log.result.message;
  const auto& taut = log.events.front();
  EXPECT_EQ(taut.label, "taut:tension");
  EXPECT_NEAR(taut.time, f.t_taut, 1e-9);
  // Free flight until then: the bob on the parabola, inside the rope's reach.
  for (std::size_t i = 0; i < log.rows.size() && log.times[i] < taut.time; ++i) {
    const auto& y = log.rows[i];
    const auto p = f.at(log.times[i]);
    EXPECT_NEAR(y[1] * std::sin(y[0]), p[0], 1e-9) << log.times[i];
    EXPECT_NEAR(-y[1] * std::cos(y[0]), p[1], 1e-9) << log.times[i];
    EXPECT_LE(y[1], rope_l * (1 + 1e-12));
  }
  // The jerk: the rope's impulse is along it, so the angular momentum m r^2 theta_dot is kept
  // and the radial velocity (r x_dot + z z_dot)/r is lost (restitution 0).
  const auto p = f.at(f.t_taut), v = f.velocity(f.t_taut);
  EXPECT_NEAR(taut.y_before[0], std::atan2(p[0], -p[1]), 1e-9);
  EXPECT_NEAR(taut.y_before[3], (p[0] * v[0] + p[1] * v[1]) / rope_l, 1e-8);
  EXPECT_NEAR(taut.y_after[2], (p[0] * v[1] - p[1] * v[0]) / (rope_l * rope_l), 1e-8);
  EXPECT_NEAR(taut.y_after[3], 0.0, 1e-12);
  EXPECT_NEAR(taut.energy_before - taut.energy_after, rope_m * taut.y_before[3] * taut.y_before[3] / 2, 1e-8);
}

// The whole story, followed: slack where the closed form says, the projectile, the jerk at the
// rope's length, and the pendulum again from the state after it (its energy by hand: the jerk
// keeps m l^2 theta_dot and loses the radial part). The rows are on one sample grid, each
// instant once, with the rope's free length; the tension column is the constrained model's.
TEST(rope, a_followed_rope_goes_slack_flies_and_swings_again_after_the_jerk) {
  const double v0 = 7.0;
  const slack_point slack = rope_slack(v0);
  const double theta_dot = std::sqrt(v0 * v0 / (rope_l * rope_l) - 2 * g / rope_l * (1 - std::cos(slack.angle)));
  const flight f = projectile(slack.angle, theta_dot);
  const lagrangian_system<rp> c;
  const lagrangian_system<rr> r;
  std::vector<double> times, lengths;
  std::vector<bool> slack_rows;
  std::vector<event_record<rp>> events;
  const run_options o = tolerance(1e-12, 4, 0.01);
  const run_result result = follow_slack(
      c, r, lagrangian_system<rp>::vector(0.0, v0 / rope_l), o,
      [&](const follow_sample<rp>& sample) {
        times.push_back(sample.t);
        lengths.push_back(sample.rope[0]);
        slack_rows.push_back(sample.slack);
      },
      [&](const event_record<rp>& e) { events.push_back(e); });
  ASSERT_EQ(result.status, outcome::completed) << result.message;
  EXPECT_EQ(result.t_stop, 4.0);
  ASSERT_GE(events.size(), 2u);
  EXPECT_EQ(events[0].label, "slack:tension");
  EXPECT_NEAR(events[0].time, slack.time, 1e-10);
  EXPECT_EQ(events[1].label, "taut:tension");
  EXPECT_NEAR(events[1].time, slack.time + f.t_taut, 1e-9);
  for (std::size_t i = 0; i < events.size(); ++i) EXPECT_EQ(events[i].index, i + 1);
  // After the jerk: E = l^2 theta_dot^2 / 2 - g l cos theta with theta_dot from the angular
  // momentum; E < 0 here, so the rope stays taut from then on (no more events).
  const auto p = f.at(f.t_taut), v = f.velocity(f.t_taut);
  const double w = (p[0] * v[1] - p[1] * v[0]) / (rope_l * rope_l), theta = std::atan2(p[0], -p[1]);
  EXPECT_NEAR(events[1].y_after[1], w, 1e-8);
  const double E = rope_l * rope_l * w * w / 2 - g * rope_l * std::cos(theta);
  ASSERT_LT(E, 0.0);
  EXPECT_EQ(events.size(), 2u);
  // The rows: strictly increasing times, on the grid k * 0.01 except the events' instants and the
  // end; slack between the two events only, with r < l there.
  for (std::size_t i = 1; i < times.size(); ++i) ASSERT_GT(times[i], times[i - 1]);
  std::size_t off_grid = 0, slack_count = 0;
  for (std::size_t i = 0; i < times.size(); ++i) {
    const double k = std::round(times[i] / 0.01);
    if (std::abs(times[i] - k * 0.01) > 1e-12) ++off_grid;
    if (slack_rows[i]) {
      ++slack_count;
      EXPECT_GE(times[i], events[0].time);
      EXPECT_LE(times[i], events[1].time);
      EXPECT_LE(lengths[i], rope_l * (1 + 1e-12));
    } else {
      EXPECT_EQ(lengths[i], rope_l);
    }
  }
  EXPECT_LE(off_grid, 3u);      // the slack row, the jerk's row, and the end (on the grid here)
  EXPECT_GT(slack_count, 80u);  // 0.93 s of flight
}

// The slack and taut times of the followed run at every tolerance, against the closed forms.
TEST(rope, followed_slack_and_taut_times_converge_with_the_tolerance) {
  const double v0 = 7.0;
  const slack_point slack = rope_slack(v0);
  const double theta_dot = std::sqrt(v0 * v0 / (rope_l * rope_l) - 2 * g / rope_l * (1 - std::cos(slack.angle)));
  const double t_taut = slack.time + projectile(slack.angle, theta_dot).t_taut;
  const lagrangian_system<rp> c;
  const lagrangian_system<rr> r;
  for (const double rtol : {1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13}) {
    std::vector<event_record<rp>> events;
    const run_result result = follow_slack(c, r, lagrangian_system<rp>::vector(0.0, v0 / rope_l), tolerance(rtol, 2),
                                           {}, [&](const event_record<rp>& e) { events.push_back(e); });
    ASSERT_EQ(result.status, outcome::completed) << rtol << ": " << result.message;
    ASSERT_EQ(events.size(), 2u) << rtol;
    EXPECT_NEAR(events[0].time, slack.time, 100 * rtol + 1e-13) << rtol;
    EXPECT_NEAR(events[1].time, t_taut, 100 * rtol + 1e-12) << rtol;
  }
}

// Random starts at random tolerances, followed: slack and taut rows alternate; at each slack the
// tension by hand (m (2 E / l + 3 g cos theta) from the state) is zero and the energy is the one
// the constrained motion kept; the flight keeps the energy too, and each jerk loses some. Every
// run completes, never a storm.
TEST(rope, random_followed_starts_alternate_slack_and_taut_and_only_the_jerks_lose_energy) {
  std::mt19937_64 rng(20261225);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI), rate(-6.5, 6.5), exponent(7, 12);
  const lagrangian_system<rp> c;
  const lagrangian_system<rr> r;
  int followed = 0;
  for (int i = 0; i < 30; ++i) {
    const double theta0 = angle(rng), theta_dot0 = rate(rng), rtol = std::pow(10.0, -exponent(rng));
    SCOPED_TRACE("theta0 = " + std::to_string(theta0) + ", theta_dot0 = " + std::to_string(theta_dot0) +
                 ", rtol = " + std::to_string(rtol));
    std::vector<event_record<rp>> events;
    const run_result result = follow_slack(c, r, lagrangian_system<rp>::vector(theta0, theta_dot0), tolerance(rtol, 5),
                                           {}, [&](const event_record<rp>& e) { events.push_back(e); });
    ASSERT_EQ(result.status, outcome::completed) << result.message;
    followed += events.empty() ? 0 : 1;
    const double scale = rope_m * g * rope_l;
    for (std::size_t k = 0; k < events.size(); ++k) {
      const auto& e = events[k];
      ASSERT_EQ(e.label, k % 2 == 0 ? "slack:tension" : "taut:tension") << k;
      if (k % 2 == 0) {
        const double th = e.y_before[0], w = e.y_before[1];
        const double tension = rope_m * (rope_l * w * w + g * std::cos(th));
        EXPECT_LE(tension, 1e3 * rtol * rope_m * g + 1e-9) << k;  // zero, or negative when it starts slack
        if (k > 0) {
          EXPECT_NEAR(e.energy_before, events[k - 1].energy_after, 1e3 * rtol * scale) << k;
        }
      } else {
        EXPECT_NEAR(e.energy_before, events[k - 1].energy_after, 1e3 * rtol * scale) << k;  // the flight
        EXPECT_LE(e.energy_after, e.energy_before + 1e-9 * scale) << k;                     // the jerk
      }
    }
  }
  EXPECT_GE(followed, 10);
}

// With a restitution of 0.5 the first jerk returns half the radial speed: the energy lost is
// m (1 - e^2) r_dot^2 / 2 with r_dot the projectile's at the rope's length. The bob bounces
// inside the rope's reach; the twin goes on (its bounces accumulate into the taut rope, its
// contact), and the run completes with the bob never beyond the rope's length.
TEST(rope, a_rope_with_restitution_returns_half_the_radial_speed_and_the_bounces_settle) {
  using br = models::bouncy_rope;
  const double v0 = 7.0, e = 0.5;
  const slack_point slack = rope_slack(v0);
  const double theta_dot = std::sqrt(v0 * v0 / (rope_l * rope_l) - 2 * g / rope_l * (1 - std::cos(slack.angle)));
  const flight f = projectile(slack.angle, theta_dot);
  const auto p = f.at(f.t_taut), v = f.velocity(f.t_taut);
  const double radial = (p[0] * v[0] + p[1] * v[1]) / rope_l;
  const lagrangian_system<br> c;
  const lagrangian_system<models::bouncy_rope_relaxed> r;
  std::vector<event_record<br>> events;
  double longest = 0;
  const run_result result = follow_slack(
      c, r, lagrangian_system<br>::vector(0.0, v0 / rope_l), tolerance(1e-11, 4, 0.005),
      [&](const follow_sample<br>& s) { longest = std::max(longest, s.rope[0]); },
      [&](const event_record<br>& ev) { events.push_back(ev); });
  ASSERT_EQ(result.status, outcome::completed) << result.message;
  ASSERT_GE(events.size(), 3u);
  EXPECT_EQ(events[0].label, "slack:tension");
  EXPECT_NEAR(events[0].time, slack.time, 1e-9);
  EXPECT_EQ(events[1].label, "taut:tension");
  EXPECT_NEAR(events[1].time, slack.time + f.t_taut, 1e-8);
  EXPECT_NEAR(events[1].energy_before - events[1].energy_after, rope_m * (1 - e * e) * radial * radial / 2, 1e-6);
  EXPECT_EQ(events[2].label, "taut:tension");  // the second bounce, sooner
  EXPECT_LT(events[2].time - events[1].time, events[1].time - events[0].time);
  EXPECT_LE(longest, rope_l * (1 + 1e-9));
  bool settled = false;
  for (const auto& ev : events) settled = settled || ev.label == "zeno:taut:tension";
  EXPECT_TRUE(settled);
}

// Faster (v0 = 8.3): after the jerk E = 17.1 J/kg lies in (0, 3 g l / 2), so the rope goes slack
// again where cos theta = -2 E / (3 g l), and again after the next jerk: slack and taut alternate.
TEST(rope, a_followed_rope_goes_slack_again_where_the_energy_after_the_jerk_says) {
  const double v0 = 8.3;
  const lagrangian_system<rp> c;
  const lagrangian_system<rr> r;
  std::vector<event_record<rp>> events;
  for (const double rtol : {1e-8, 1e-11}) {
    events.clear();
    const run_result result = follow_slack(c, r, lagrangian_system<rp>::vector(0.0, v0 / rope_l), tolerance(rtol, 6),
                                           {}, [&](const event_record<rp>& e) { events.push_back(e); });
    ASSERT_EQ(result.status, outcome::completed) << result.message;
    ASSERT_GE(events.size(), 4u) << rtol;
    for (std::size_t i = 0; i < events.size(); ++i)
      EXPECT_EQ(events[i].label, i % 2 == 0 ? "slack:tension" : "taut:tension") << i;
    for (std::size_t i = 1; i + 1 < events.size(); i += 2) {
      const auto& after = events[i].y_after;  // theta, theta_dot after the jerk
      const double E = rope_l * rope_l * after[1] * after[1] / 2 - g * rope_l * std::cos(after[0]);
      EXPECT_NEAR(std::cos(events[i + 1].y_before[0]), -2 * E / (3 * g * rope_l), 1e3 * rtol) << i;
      EXPECT_NEAR(events[i + 1].energy_before, events[i].energy_after, 1e3 * rtol * std::abs(events[i].energy_after));
      EXPECT_LT(events[i].energy_after, events[i].energy_before);  // each jerk loses energy
    }
  }
}

// ---- the spherical pendulum on a rope ---------------------------------------------------------

using sr = models::spherical_rope;
using state4 = std::array<double, 4>;  // theta, phi, theta_dot, phi_dot
constexpr double sph_m = 1.5, sph_l = 0.8;

// By hand: theta'' = sin th cos th phi'^2 - g/l sin th, phi'' = -2 th' phi' cos th / sin th;
// tension m (l (th'^2 + sin^2 th phi'^2) + g cos th).
state4 spherical_rate(const state4& y) {
  const double s = std::sin(y[0]), c = std::cos(y[0]);
  return {y[2], y[3], s * c * y[3] * y[3] - g / sph_l * s, -2 * y[2] * y[3] * c / s};
}
double spherical_tension(const state4& y) {
  const double s = std::sin(y[0]);
  return sph_m * (sph_l * (y[2] * y[2] + s * s * y[3] * y[3]) + g * std::cos(y[0]));
}
state4 spherical_rk4(const state4& y, double h) {
  auto add = [](const state4& a, const state4& b, double c) {
    state4 r;
    for (int i = 0; i < 4; ++i) r[i] = a[i] + c * b[i];
    return r;
  };
  const state4 k1 = spherical_rate(y), k2 = spherical_rate(add(y, k1, h / 2)), k3 = spherical_rate(add(y, k2, h / 2)),
               k4 = spherical_rate(add(y, k3, h));
  state4 r;
  for (int i = 0; i < 4; ++i) r[i] = y[i] + h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
  return r;
}

// The first time the hand tension falls through zero: RK4 steps of h, then bisection of the
// step's length.
double spherical_slack_time(const state4& y0, double h) {
  state4 y = y0;
  double t = 0;
  while (true) {
    const state4 next = spherical_rk4(y, h);
    if (spherical_tension(next) < 0) {
      double lo = 0, hi = h;
      for (int i = 0; i < 60; ++i) {
        const double mid = (lo + hi) / 2;
        (spherical_tension(spherical_rk4(y, mid)) < 0 ? hi : lo) = mid;
      }
      return t + (lo + hi) / 2;
    }
    y = next;
    t += h;
  }
}

TEST(rope, a_spherical_pendulums_rope_goes_slack_when_its_tension_by_hand_reaches_zero) {
  const lagrangian_system<sr> s;
  const auto y0 = elgen::testing::default_state<sr>();
  const auto log = elgen::testing::record_run(s, y0, tolerance(1e-12, 3, 0.005));
  ASSERT_EQ(log.result.status, outcome::slack) << log.result.message;
  for (std::size_t i = 0; i < log.rows.size(); ++i) {
    const auto& y = log.rows[i];
    const double hand = spherical_tension({y[0], y[1], y[2], y[3]});
    EXPECT_NEAR(forces(s, log.times[i], y)[0], hand, 1e-11 * std::max(1.0, std::abs(hand))) << log.times[i];
  }
  const state4 start{y0[0], y0[1], y0[2], y0[3]};
  const double reference = spherical_slack_time(start, 1e-4), coarser = spherical_slack_time(start, 2e-4);
  ASSERT_LT(std::abs(reference - coarser), 1e-11);  // the reference's own error
  EXPECT_NEAR(log.result.t_stop, reference, 1e-10);
}

// Followed: from the slack point the bob flies the 3-d parabola until it is l from the pivot,
// where the jerk keeps the velocity across the rope and loses the part along it.
TEST(rope, a_followed_spherical_rope_flies_the_parabola_and_keeps_the_velocity_across_it) {
  const lagrangian_system<sr> c;
  const lagrangian_system<models::spherical_rope_relaxed> r;
  std::vector<event_record<sr>> events;
  const run_result result = follow_slack(c, r, elgen::testing::default_state<sr>(), tolerance(1e-12, 1.5), {},
                                         [&](const event_record<sr>& e) { events.push_back(e); });
  ASSERT_EQ(result.status, outcome::completed) << result.message;
  ASSERT_GE(events.size(), 2u);
  ASSERT_EQ(events[0].label, "slack:tension");
  ASSERT_EQ(events[1].label, "taut:tension");
  using v3 = std::array<double, 3>;
  auto frame = [](double th, double ph) {  // position / l, e_theta, e_phi
    return std::array<v3, 3>{v3{std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), -std::cos(th)},
                             v3{std::cos(th) * std::cos(ph), std::cos(th) * std::sin(ph), std::sin(th)},
                             v3{-std::sin(ph), std::cos(ph), 0}};
  };
  const auto& y = events[0].y_after;  // theta, phi, theta_dot, phi_dot
  EXPECT_NEAR(spherical_tension({y[0], y[1], y[2], y[3]}), 0.0, 1e-9);
  const auto f0 = frame(y[0], y[1]);
  v3 P, V;
  for (int i = 0; i < 3; ++i) {
    P[i] = sph_l * f0[0][i];
    V[i] = sph_l * (y[2] * f0[1][i] + std::sin(y[0]) * y[3] * f0[2][i]);
  }
  auto at = [&](double t) { return v3{P[0] + V[0] * t, P[1] + V[1] * t, P[2] + V[2] * t - g * t * t / 2}; };
  auto outside = [&](double t) {
    const v3 p = at(t);
    return p[0] * p[0] + p[1] * p[1] + p[2] * p[2] - sph_l * sph_l;
  };
  double lo = 1e-3, hi = lo;
  while (outside(hi) < 0) lo = hi, hi += 1e-3;
  for (int i = 0; i < 80; ++i) ((outside((lo + hi) / 2) < 0) ? lo : hi) = (lo + hi) / 2;
  const double flight = (lo + hi) / 2;
  EXPECT_NEAR(events[1].time - events[0].time, flight, 1e-9);
  const v3 p = at(flight), v{V[0], V[1], V[2] - g * flight};
  const auto& after = events[1].y_after;
  const auto f1 = frame(after[0], after[1]);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(sph_l * f1[0][i], p[i], 1e-9) << i;
  double along_theta = 0, along_phi = 0;
  for (int i = 0; i < 3; ++i) along_theta += v[i] * f1[1][i], along_phi += v[i] * f1[2][i];
  EXPECT_NEAR(after[2], along_theta / sph_l, 1e-8);
  EXPECT_NEAR(after[3], along_phi / (sph_l * std::sin(after[0])), 1e-8);
}

// ---- two ropes --------------------------------------------------------------------------------

using tr = models::two_ropes;
constexpr double m1 = 1, m2 = 0.5, l1 = 1, l2 = 0.7;

// The double pendulum's accelerations by hand (the usual closed form), then each rope's tension
// by Newton: m2 a2 = -T2 e2 - m2 g z, m1 a1 = -T1 e1 + T2 e2 - m1 g z, with e_k the unit vector
// along rope k away from its upper end.
std::array<double, 2> hand_accelerations(const std::array<double, 4>& y) {
  const double t1 = y[0], t2 = y[1], w1 = y[2], w2 = y[3], d = t1 - t2;
  const double den = 2 * m1 + m2 - m2 * std::cos(2 * d);
  const double a1 = (-g * (2 * m1 + m2) * std::sin(t1) - m2 * g * std::sin(t1 - 2 * t2) -
                     2 * std::sin(d) * m2 * (w2 * w2 * l2 + w1 * w1 * l1 * std::cos(d))) /
                    (l1 * den);
  const double a2 = 2 * std::sin(d) *
                    (w1 * w1 * l1 * (m1 + m2) + g * (m1 + m2) * std::cos(t1) + w2 * w2 * l2 * m2 * std::cos(d)) /
                    (l2 * den);
  return {a1, a2};
}

std::array<double, 2> newton_tensions(const lagrangian_system<tr>::vector& y) {
  const double t1 = y[0], t2 = y[1], w1 = y[2], w2 = y[3];
  const auto [a1, a2] = hand_accelerations({t1, t2, w1, w2});
  const double acc1[2] = {l1 * (a1 * std::cos(t1) - w1 * w1 * std::sin(t1)),
                          l1 * (a1 * std::sin(t1) + w1 * w1 * std::cos(t1))};
  const double acc2[2] = {acc1[0] + l2 * (a2 * std::cos(t2) - w2 * w2 * std::sin(t2)),
                          acc1[1] + l2 * (a2 * std::sin(t2) + w2 * w2 * std::cos(t2))};
  const double e1[2] = {std::sin(t1), -std::cos(t1)}, e2[2] = {std::sin(t2), -std::cos(t2)};
  const double T2 = -m2 * (e2[0] * acc2[0] + e2[1] * (acc2[1] + g));
  const double T1 = -(e1[0] * (m1 * acc1[0] - T2 * e2[0]) + e1[1] * (m1 * (acc1[1] + g) - T2 * e2[1]));
  return {T1, T2};
}

TEST(rope, two_ropes_pull_as_newton_says_and_the_first_to_go_slack_ends_the_run) {
  const lagrangian_system<tr> s;
  const auto log = elgen::testing::record_run(s, elgen::testing::default_state<tr>(), tolerance(1e-12, 5));
  ASSERT_EQ(log.result.status, outcome::slack) << log.result.message;
  ASSERT_EQ(std::string(tr::output_names[0]), "upper");
  ASSERT_EQ(std::string(tr::output_names[1]), "lower");
  for (std::size_t i = 0; i < log.rows.size(); ++i) {
    const auto hand = newton_tensions(log.rows[i]);
    const auto column = forces(s, log.times[i], log.rows[i]);
    for (int k = 0; k < 2; ++k) EXPECT_NEAR(column[k], hand[k], 1e-10 * (m1 + m2) * g) << log.times[i] << " rope " << k;
  }
  const auto& e = log.events.back();
  const auto at_end = newton_tensions(e.y_before);
  const int slack = e.label == "slack:upper" ? 0 : 1;
  ASSERT_TRUE(e.label == "slack:upper" || e.label == "slack:lower") << e.label;
  EXPECT_NEAR(at_end[slack], 0.0, 1e-9);
  EXPECT_GT(at_end[1 - slack], 0.0);
  // From a start where the lower rope is the first: its tension alone reaches zero.
  EXPECT_EQ(e.label, "slack:lower");
}

// ---- two ropes followed -------------------------------------------------------------------------

using tw = models::two_ropes_relaxed;  // theta1, theta2, r_l1, r_l2; stops taut:upper, taut:lower

// One classical RK4 step of size h of y' = f(y).
template <std::size_t N, class F>
std::array<double, N> rk4(const std::array<double, N>& y, double h, const F& f) {
  auto add = [](const std::array<double, N>& a, const std::array<double, N>& b, double c) {
    std::array<double, N> r{};
    for (std::size_t i = 0; i < N; ++i) r[i] = a[i] + c * b[i];
    return r;
  };
  const auto k1 = f(y), k2 = f(add(y, k1, h / 2)), k3 = f(add(y, k2, h / 2)), k4 = f(add(y, k3, h));
  std::array<double, N> r{};
  for (std::size_t i = 0; i < N; ++i) r[i] = y[i] + h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
  return r;
}

// The first time after which c(y(t)) < 0, y from y0 by RK4 steps of h, then bisected by single
// RK4 steps from the last step's start (to ~1e-15 s); y0 becomes the state there.
template <std::size_t N, class F, class C>
double first_root(std::array<double, N>& y0, double h, const F& f, const C& c) {
  double t = 0;
  std::array<double, N> y = y0;
  while (true) {
    const auto next = rk4(y, h, f);
    if (c(next) < 0) break;
    y = next;
    t += h;
    if (t > 100) throw std::runtime_error("first_root: no root");
  }
  double lo = 0, hi = h;
  for (int i = 0; i < 60; ++i) {
    const double mid = (lo + hi) / 2;
    (c(rk4(y, mid, f)) < 0 ? hi : lo) = mid;
  }
  y0 = rk4(y, lo, f);
  return t + lo;
}

// The two ropes' story from the default start, by hand: the double pendulum (its closed-form
// accelerations) to where the lower rope's tension (Newton) is zero; then m1 on its rope alone (a
// pendulum) and m2 a projectile until they are l2 apart; there the plastic jerk of the lower rope
// by hand with m1 free (its impulse along the rope; the upper rope would have to push to keep m1
// on its circle, so it lets go).
struct two_rope_reference {
  double t_slack = 0, t_taut = 0;
  std::array<double, 4> at_slack{};    // theta1, theta2, theta1_dot, theta2_dot
  std::array<double, 4> pendulum{};    // at the jerk: theta1, theta1_dot; (unused, 0)
  std::array<double, 4> projectile{};  // m2 at the jerk: x, z, vx, vz
  double theta1_dot_after = 0, theta2_dot_after = 0, upper_radial_after = 0;
};

two_rope_reference two_rope_story() {
  two_rope_reference r;
  const auto dp = [](const std::array<double, 4>& y) {
    const auto a = hand_accelerations(y);
    return std::array<double, 4>{y[2], y[3], a[0], a[1]};
  };
  std::array<double, 4> y{tr::default_state[0], tr::default_state[1], tr::default_state[2], tr::default_state[3]};
  r.t_slack = first_root(y, 1e-4, dp, [](const std::array<double, 4>& s) {
    return newton_tensions(lagrangian_system<tr>::vector(s[0], s[1], s[2], s[3]))[1];
  });
  r.at_slack = y;
  // The flight: (theta1, theta1_dot, x2, z2, vx2, vz2) with m1 a pendulum, m2 in free fall.
  const double t1 = y[0], t2 = y[1], w1 = y[2], w2 = y[3];
  std::array<double, 6> f{t1,
                          w1,
                          l1 * std::sin(t1) + l2 * std::sin(t2),
                          -l1 * std::cos(t1) - l2 * std::cos(t2),
                          l1 * std::cos(t1) * w1 + l2 * std::cos(t2) * w2,
                          l1 * std::sin(t1) * w1 + l2 * std::sin(t2) * w2};
  const auto flight = [](const std::array<double, 6>& s) {
    return std::array<double, 6>{s[1], -g / l1 * std::sin(s[0]), s[4], s[5], 0.0, -g};
  };
  r.t_taut = r.t_slack + first_root(f, 1e-4, flight, [](const std::array<double, 6>& s) {
               const double dx = s[2] - l1 * std::sin(s[0]), dz = s[3] + l1 * std::cos(s[0]);
               return l2 - std::hypot(dx, dz);
             });
  const double th1 = f[0], w = f[1];
  const double e1[2] = {std::sin(th1), -std::cos(th1)}, n1[2] = {std::cos(th1), std::sin(th1)};
  const double v1[2] = {l1 * w * n1[0], l1 * w * n1[1]};
  const double e2[2] = {(f[2] - l1 * e1[0]) / l2, (f[3] - l1 * e1[1]) / l2};
  const double J = ((f[4] - v1[0]) * e2[0] + (f[5] - v1[1]) * e2[1]) / (1 / m1 + 1 / m2);
  const double v1p[2] = {v1[0] + J / m1 * e2[0], v1[1] + J / m1 * e2[1]};
  const double v2p[2] = {f[4] - J / m2 * e2[0], f[5] - J / m2 * e2[1]};
  const double n2[2] = {-e2[1], e2[0]};  // d e2 / d theta2
  r.theta1_dot_after = (v1p[0] * n1[0] + v1p[1] * n1[1]) / l1;
  r.theta2_dot_after = ((v2p[0] - v1p[0]) * n2[0] + (v2p[1] - v1p[1]) * n2[1]) / l2;
  r.upper_radial_after = v1p[0] * e1[0] + v1p[1] * e1[1];
  r.pendulum = {th1, w, 0, 0};
  r.projectile = {f[2], f[3], f[4], f[5]};
  return r;
}

// Followed, the lower rope goes slack where Newton's tension is zero; m1 swings on the upper rope
// (its tension the simple pendulum's, the lower one's zero) while m2 flies, until they are l2
// apart; the jerk is the plastic impulse along the lower rope by hand, which lets the upper rope
// go slack (a slack:upper row at the jerk's instant). The jerks then alternate between the ropes
// within a few milliseconds, each smaller, until both are taut: the double pendulum goes on, its
// energy kept between events and never gained at one.
TEST(rope, two_followed_ropes_go_slack_and_taut_each_as_newton_and_the_projectile_say) {
  const two_rope_reference ref = two_rope_story();
  const lagrangian_system<tr> c;
  const lagrangian_system<tw> r;
  std::vector<follow_sample<tr, 2>> samples;
  std::vector<event_record<tr>> events;
  const run_result result = follow_slack(
      c, r, elgen::testing::default_state<tr>(), tolerance(1e-12, 1.6, 0.002),
      [&](const follow_sample<tr, 2>& s) { samples.push_back(s); },
      [&](const event_record<tr>& e) { events.push_back(e); });
  ASSERT_EQ(result.status, outcome::completed) << result.message;
  ASSERT_GE(events.size(), 3u);
  EXPECT_EQ(events[0].label, "slack:lower");
  EXPECT_NEAR(events[0].time, ref.t_slack, 1e-9);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(events[0].y_after[i], ref.at_slack[i], 1e-8) << i;
  EXPECT_EQ(events[1].label, "taut:lower");
  EXPECT_NEAR(events[1].time, ref.t_taut, 1e-9);
  EXPECT_NEAR(events[1].y_before[0], ref.pendulum[0], 1e-8);
  EXPECT_NEAR(events[1].y_before[2], ref.pendulum[1], 1e-8);
  ASSERT_LT(ref.upper_radial_after, -1e-3);  // (by hand: the jerk throws m1 towards the pivot)
  EXPECT_NEAR(events[1].y_after[2], ref.theta1_dot_after, 1e-7);
  EXPECT_NEAR(events[1].y_after[3], ref.theta2_dot_after, 1e-7);
  EXPECT_EQ(events[2].label, "slack:upper");
  EXPECT_EQ(events[2].time, events[1].time);
  // The flight's samples: the upper rope's tension is the pendulum's, the lower one's is zero and
  // its free length is m2's distance from m1 (by the projectile), below l2.
  std::size_t flying = 0;
  for (const auto& s : samples) {
    if (!(s.t > events[0].time && s.t < events[1].time)) continue;
    ++flying;
    ASSERT_TRUE(s.slack) << s.t;
    EXPECT_NEAR(s.tension[0], m1 * (l1 * s.y[2] * s.y[2] + g * std::cos(s.y[0])), 1e-8) << s.t;
    EXPECT_EQ(s.tension[1], 0.0) << s.t;
    EXPECT_EQ(s.rope[0], l1);
    EXPECT_LT(s.rope[1], l2);
    const double x2 = l1 * std::sin(s.y[0]) + s.rope[1] * std::sin(s.y[1]);
    const double z2 = -l1 * std::cos(s.y[0]) - s.rope[1] * std::cos(s.y[1]);
    const double tau = s.t - events[0].time, t1 = ref.at_slack[0], t2 = ref.at_slack[1];
    const double vx = l1 * std::cos(t1) * ref.at_slack[2] + l2 * std::cos(t2) * ref.at_slack[3];
    const double vz = l1 * std::sin(t1) * ref.at_slack[2] + l2 * std::sin(t2) * ref.at_slack[3];
    EXPECT_NEAR(x2, l1 * std::sin(t1) + l2 * std::sin(t2) + vx * tau, 1e-8) << s.t;
    EXPECT_NEAR(z2, -l1 * std::cos(t1) - l2 * std::cos(t2) + vz * tau - g * tau * tau / 2, 1e-8) << s.t;
  }
  EXPECT_GT(flying, 100u);  // 0.225 s of flight
  // The alternating jerks settle within 10 ms, each row at most as energetic as the one before.
  std::size_t last_burst = 1;
  while (last_burst + 1 < events.size() && events[last_burst + 1].time < events[1].time + 0.01) ++last_burst;
  EXPECT_GE(last_burst, 4u);  // (the upper rope's jerk, at least)
  for (std::size_t k = 1; k <= last_burst; ++k) {
    EXPECT_LE(events[k].energy_after, events[k].energy_before + 1e-12) << k;
    if (k > 1) {
      EXPECT_NEAR(events[k].energy_before, events[k - 1].energy_after, 1e-9) << k;
    }
  }
  // Then both ropes taut: the constrained model, its energy kept, both tensions its own columns.
  std::size_t taut = 0;
  for (const auto& s : samples) {
    if (!(s.t > events[last_burst].time && (last_burst + 1 == events.size() || s.t < events[last_burst + 1].time)))
      continue;
    ++taut;
    EXPECT_FALSE(s.slack) << s.t;
    EXPECT_EQ(s.rope[0], l1);
    EXPECT_EQ(s.rope[1], l2);
    EXPECT_NEAR(s.energy, events[last_burst].energy_after, 1e-9) << s.t;
  }
  EXPECT_GT(taut, 50u);
}

// The slack and taut times of the two ropes' first cycle at every tolerance, against the story
// by hand.
TEST(rope, two_followed_ropes_slack_and_taut_times_converge_with_the_tolerance) {
  const two_rope_reference ref = two_rope_story();
  const lagrangian_system<tr> c;
  const lagrangian_system<tw> r;
  for (const double rtol : {1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13}) {
    std::vector<event_record<tr>> events;
    const run_result result = follow_slack(c, r, elgen::testing::default_state<tr>(), tolerance(rtol, 1.1), {},
                                           [&](const event_record<tr>& e) { events.push_back(e); });
    ASSERT_EQ(result.status, outcome::completed) << rtol << ": " << result.message;
    ASSERT_GE(events.size(), 2u) << rtol;
    EXPECT_EQ(events[0].label, "slack:lower") << rtol;
    EXPECT_NEAR(events[0].time, ref.t_slack, 100 * rtol + 1e-12) << rtol;
    EXPECT_EQ(events[1].label, "taut:lower") << rtol;
    EXPECT_NEAR(events[1].time, ref.t_taut, 100 * rtol + 1e-12) << rtol;
  }
}

// Random starts at random tolerances, two ropes followed: every run completes (no storm), no rope
// is ever longer than its length, a held rope never pushes, a slack one pulls with nothing, and
// no event gains energy; between events the energy is kept.
TEST(rope, two_followed_ropes_from_random_starts_keep_their_lengths_and_never_push) {
  std::mt19937_64 rng(20261224);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI), rate(-6, 6), exponent(7, 12);
  const lagrangian_system<tr> c;
  const lagrangian_system<tw> r;
  std::size_t slack_runs = 0;
  for (int i = 0; i < 20; ++i) {
    const lagrangian_system<tr>::vector y0(angle(rng), angle(rng), rate(rng), rate(rng));
    const double rtol = std::pow(10.0, -exponent(rng));
    SCOPED_TRACE(::testing::Message() << "start " << y0.transpose() << ", rtol " << rtol);
    std::vector<event_record<tr>> events;
    std::vector<std::pair<double, double>> energies;  // (t, E) of the samples
    double longest[2] = {0, 0}, least_pull = 0;
    const run_result result = follow_slack(
        c, r, y0, tolerance(rtol, 3, 0.005),
        [&](const follow_sample<tr, 2>& s) {
          for (int j = 0; j < 2; ++j) {
            longest[j] = std::max(longest[j], s.rope[j] / (j == 0 ? l1 : l2));
            if (s.slack) least_pull = std::min(least_pull, s.tension[j]);
            if (s.slack && s.rope[j] < (j == 0 ? l1 : l2) * (1 - 1e-9)) {
              EXPECT_EQ(s.tension[j], 0.0) << s.t;
            }
          }
          energies.emplace_back(s.t, s.energy);
        },
        [&](const event_record<tr>& e) {
          events.push_back(e);
          EXPECT_LE(e.energy_after, e.energy_before + 1e-9 * std::abs(e.energy_before) + 1e-12) << e.label;
        });
    // Between two events' instants the samples' energy stays the first one's.
    double drift = 0;
    for (std::size_t a = 0, k = 0; a < energies.size();) {
      while (k < events.size() && events[k].time <= energies[a].first) ++k;
      const double end = k < events.size() ? events[k].time : std::numeric_limits<double>::infinity();
      std::size_t b = a;
      for (; b < energies.size() && energies[b].first < end; ++b)
        drift = std::max(drift, std::abs(energies[b].second - energies[a].second));
      a = std::max(b, a + 1);
    }
    ASSERT_EQ(result.status, outcome::completed) << result.message;
    slack_runs += events.empty() ? 0 : 1;
    EXPECT_LE(longest[0], 1 + 1e-9);
    EXPECT_LE(longest[1], 1 + 1e-9);
    EXPECT_GE(least_pull, -1e-6 * (m1 + m2) * g);
    EXPECT_LE(drift, 1e3 * rtol * 60);  // (|E| up to 60 J/kg at these speeds)
  }
  EXPECT_GE(slack_runs, 10u);  // most starts go slack somewhere
}

// ---- a rope followed through finite-time moves ----------------------------------------------

// The seated swinger whose lean and sit-up are moves of 0.01 s, pumped from theta = 1.45 until
// the rope goes slack near the top; some moves begin in flight, some jerks come during a move.
// Followed, the run must be the twin's alone (its rope held from the start, the moves in one run):
// the same slack and taut times, the same state at the end. A move not handed on from phase to
// phase (the controls left where a phase began) fails this.
TEST(rope, a_rope_followed_through_finite_moves_is_the_twins_run_alone) {
  using sm = models::seated_rope_move;
  using st = models::seated_rope_move_relaxed;
  lagrangian_system<sm> c;
  lagrangian_system<st> r;
  lagrangian_system<sm>::vector y0(1.45, 0.0);
  const run_options o = tolerance(1e-11, 23, 0.01);
  std::vector<event_record<sm>> followed;
  lagrangian_system<sm>::vector y_end;
  const run_result result = follow_slack(
      c, r, y0, o, [&](const follow_sample<sm>& s) { y_end = s.y; },
      [&](const event_record<sm>& e) { followed.push_back(e); });
  ASSERT_EQ(result.status, outcome::completed) << result.message;
  // The twin alone, its rope held at the start (r = l, at rest along it).
  lagrangian_system<st> alone = r;
  std::size_t stop = st::n_events;
  for (std::size_t k = 0; k < st::n_events; ++k)
    if (std::string(st::event_names[k]) == "taut:rope") stop = k;
  ASSERT_LT(stop, st::n_events);
  alone.contact.hold(stop, -st::event_directions[stop]);
  const auto twin = elgen::testing::record_run(alone, lagrangian_system<st>::vector(1.45, 2.5, 0.0, 0.0), o);
  ASSERT_EQ(twin.result.status, outcome::completed) << twin.result.message;
  std::vector<std::pair<std::string, double>> a, b;  // the rope's rows: (slack or taut, time)
  bool in_move = false;
  for (const auto& e : followed)
    if (e.label == "slack:rope" || e.label == "taut:rope") a.emplace_back(e.label, e.time);
  for (const auto& e : twin.events) {
    if (e.label == "release:taut:rope") b.emplace_back("slack:rope", e.time);
    if (e.label == "taut:rope") b.emplace_back("taut:rope", e.time);
  }
  for (const auto& e : followed)
    in_move = in_move || (e.label == "taut:rope" && e.u_before[0] != 0.0 && e.u_before[0] != sm::default_parameters[4]);
  EXPECT_TRUE(in_move);  // (a jerk during a move: the lean is under way there)
  ASSERT_GE(a.size(), 6u);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].first, b[i].first) << i;
    EXPECT_NEAR(a[i].second, b[i].second, 1e-7) << i;
  }
  const auto& last = twin.rows.back();
  EXPECT_NEAR(y_end[0], last[0], 1e-6);
  EXPECT_NEAR(y_end[1], last[2], 1e-6);
}

// ---- the standing swing: a rope that holds a control --------------------------------------------

TEST(rope, the_standing_swings_rope_goes_slack_before_it_can_turn_over) {
  using st = models::standing_swing;
  const lagrangian_system<st> s;
  const double m = st::default_parameters[0];
  for (const double rtol : {1e-7, 1e-10, 1e-13}) {
    SCOPED_TRACE(rtol);
    const auto log = elgen::testing::record_run(s, elgen::testing::default_state<st>(), tolerance(rtol, 30, 0.005));
    ASSERT_EQ(log.result.status, outcome::slack) << log.result.message;
    EXPECT_EQ(log.events.back().label, "slack:tension");
    EXPECT_NEAR(log.result.t_stop, 13.716, 5e-3);  // where the old worksheet's typed tension turned negative
    const auto& slack = log.events.back();
    EXPECT_NEAR(m * (slack.u_before[0] * slack.y_before[1] * slack.y_before[1] + g * std::cos(slack.y_before[0])), 0.0,
                1e-9 * m * g);
    std::vector<double> lengths;
    for (const auto& e : log.events) lengths.push_back(e.u_after[0]);
    // The column against m (length theta_dot^2 + g cos theta), with the length of the moment.
    std::size_t event = 0;
    double length = st::default_controls[0];
    for (std::size_t i = 0; i < log.rows.size(); ++i) {
      while (event < log.events.size() && log.events[event].time <= log.times[i]) length = lengths[event++];
      const auto& y = log.rows[i];
      lagrangian_system<st> at = s;
      at.u[0] = length;
      const double hand = m * (length * y[1] * y[1] + g * std::cos(y[0]));
      EXPECT_NEAR(forces(at, log.times[i], y)[0], hand, 1e-9 * m * g) << log.times[i];
      EXPECT_LT(std::abs(y[0]), M_PI);  // never over the top
    }
  }
}

// Followed, the standing swing's rope goes slack where its plain run ends, the child flies (its
// moves go on: a squat at a turning point of the flight moves the rope's reach, not the child),
// the rope is jerked taut, and so on: slack and taut alternate, the tension by hand is zero at
// each slack, only the jerks lose energy (the moves change it as (4.4) says), and the swing never
// goes over the top.
TEST(rope, the_followed_standing_swing_flies_between_jerks_and_never_turns_over) {
  using st = models::standing_swing;
  const lagrangian_system<st> c;
  const lagrangian_system<models::standing_swing_relaxed> r;
  const double m = st::default_parameters[0];
  const auto plain = elgen::testing::record_run(c, elgen::testing::default_state<st>(), tolerance(1e-11, 30));
  ASSERT_EQ(plain.result.status, outcome::slack);
  std::vector<event_record<st>> events;
  double highest = 0;
  const run_result result = follow_slack(
      c, r, elgen::testing::default_state<st>(), tolerance(1e-11, 30, 0.005),
      [&](const follow_sample<st>& s) { highest = std::max(highest, std::abs(s.y[0])); },
      [&](const event_record<st>& e) { events.push_back(e); });
  ASSERT_EQ(result.status, outcome::completed) << result.message;
  EXPECT_LT(highest, M_PI);
  std::size_t slacks = 0, jerks = 0;
  bool slack = false;
  for (std::size_t k = 0; k < events.size(); ++k) {
    const auto& e = events[k];
    if (e.label == "slack:tension") {
      ASSERT_FALSE(slack) << k;
      slack = true;
      if (slacks++ == 0) {
        EXPECT_DOUBLE_EQ(e.time, plain.result.t_stop);
      }
      const double tension = m * (e.u_before[0] * e.y_before[1] * e.y_before[1] + g * std::cos(e.y_before[0]));
      EXPECT_NEAR(tension, 0.0, 1e-6 * m * g) << k;
    } else if (e.label == "taut:tension") {
      ASSERT_TRUE(slack) << k;
      slack = false;
      ++jerks;
      EXPECT_LT(e.energy_after, e.energy_before) << k;
    } else if (k > 0) {
      EXPECT_TRUE(e.label == "squat" || e.label == "stand") << e.label;
    }
  }
  EXPECT_GE(slacks, 3u);
  EXPECT_GE(jerks, 3u);
}

// ---- a rope above a floor ----------------------------------------------------------------------

// The pendulum on a rope whose pivot is h above a plastic floor: its floor is written with the
// rope's length (h - l cos theta), which in the twin reads where the rope lets the bob be
// (h - r cos theta). The story by hand: thrown up from the floor at the reach (cos theta0 =
// h/l), slack where the tension m (l theta_dot^2 + g cos theta) is zero, the projectile to the
// floor (y = -h, inside the reach), the landing keeps the horizontal velocity, the slide at that
// velocity to the reach on the other side, where the rope's jerk keeps m l^2 theta_dot and the
// floor needs no impulse (the tangent there leaves it); the pendulum swings up and lands on the
// floor at the reach again, where it rests.
using rf = models::rope_floor;
using rfr = models::rope_floor_relaxed;  // theta, r_l; stops floor, taut:rope

struct floor_story {
  double theta0 = 0, slack_time = 0, landing_time = 0, landing_x = 0, vx = 0, taut_time = 0, theta_dot_after = 0;
};

floor_story rope_floor_story(double theta_dot0) {
  const double l = rf::default_parameters[2], h = rf::default_parameters[3];
  floor_story f;
  f.theta0 = std::acos(h / l);
  const auto rate2 = [&](double th) {
    return theta_dot0 * theta_dot0 + 2 * g / l * (std::cos(th) - std::cos(f.theta0));
  };
  const double slack_angle = std::acos((2 * g * std::cos(f.theta0) - l * theta_dot0 * theta_dot0) / (3 * g));
  f.slack_time = integral([&](double th) { return 1 / std::sqrt(rate2(th)); }, f.theta0, slack_angle, 400);
  const double w = std::sqrt(rate2(slack_angle));
  const double x0 = l * std::sin(slack_angle), y0 = -l * std::cos(slack_angle);
  const double vx = l * w * std::cos(slack_angle), vy = l * w * std::sin(slack_angle);
  const double flight = (vy + std::sqrt(vy * vy + 2 * g * (y0 + h))) / g;  // y0 + vy t - g t^2 / 2 = -h
  f.landing_time = f.slack_time + flight;
  f.landing_x = x0 + vx * flight;
  f.vx = vx;
  const double reach = std::sqrt(l * l - h * h) * (vx > 0 ? 1 : -1);
  f.taut_time = f.landing_time + (reach - f.landing_x) / vx;
  f.theta_dot_after = h * vx / (l * l);  // (x v_y - y v_x) / l^2 at (reach, -h), v = (vx, 0)
  return f;
}

void check_floor_story(double theta_dot0, double rtol) {
  SCOPED_TRACE(std::to_string(theta_dot0) + " at rtol " + std::to_string(rtol));
  const double l = rf::default_parameters[2], h = rf::default_parameters[3];
  const floor_story story = rope_floor_story(theta_dot0);
  ASSERT_LT(std::abs(story.landing_x), std::sqrt(l * l - h * h));  // (lands inside the reach)
  {
    const lagrangian_system<rf> c;
    const lagrangian_system<rfr> r;
    std::vector<follow_sample<rf>> rows;
    std::vector<event_record<rf>> events;
    const run_result result = follow_slack(
        c, r, lagrangian_system<rf>::vector(story.theta0, theta_dot0), tolerance(rtol, 6),
        [&](const follow_sample<rf>& s) { rows.push_back(s); },
        [&](const event_record<rf>& e) { events.push_back(e); });
    ASSERT_EQ(result.status, outcome::completed) << result.message;
    const auto find = [&](const std::string& label, double after) -> const event_record<rf>* {
      for (const auto& e : events)
        if (e.label == label && e.time > after) return &e;
      return nullptr;
    };
    const double time_tolerance = std::max(1e-9, 1e3 * rtol);
    const event_record<rf>* slack = find("slack:rope", 0);
    ASSERT_NE(slack, nullptr);
    EXPECT_NEAR(slack->time, story.slack_time, time_tolerance);
    const event_record<rf>* landing = find("floor", slack->time);
    ASSERT_NE(landing, nullptr);
    EXPECT_NEAR(landing->time, story.landing_time, time_tolerance);
    EXPECT_NEAR(landing->y_after[0], std::atan2(story.landing_x, h), 1e3 * time_tolerance);
    const event_record<rf>* taut = find("taut:rope", landing->time);
    ASSERT_NE(taut, nullptr);
    EXPECT_NEAR(taut->time, story.taut_time, 10 * time_tolerance);
    EXPECT_NEAR(taut->y_after[0], -story.theta0, 1e-9);
    EXPECT_NEAR(taut->y_after[1], story.theta_dot_after, 1e3 * time_tolerance);
    const event_record<rf>* rest = find("floor", taut->time);
    ASSERT_NE(rest, nullptr);
    EXPECT_NEAR(rows.back().y[0], -story.theta0, 1e-9);
    EXPECT_NEAR(rows.back().y[1], 0.0, 1e-9);
    // Never below the floor nor beyond the rope; on the floor while sliding, at the landing's
    // horizontal velocity.
    for (const auto& s : rows) {
      const double radius = s.rope[0], x = radius * std::sin(s.y[0]), y = -radius * std::cos(s.y[0]);
      EXPECT_LE(radius, l * (1 + 1e-12)) << s.t;
      EXPECT_GE(y, -h * (1 + 1e-9)) << s.t;
      if (s.t > landing->time && s.t < taut->time) {
        EXPECT_NEAR(y, -h, 1e-9) << s.t;
        EXPECT_NEAR(x, story.landing_x + story.vx * (s.t - story.landing_time), 1e3 * time_tolerance) << s.t;
        EXPECT_TRUE(s.slack) << s.t;
      }
    }
  }
}

TEST(rope, a_slack_bob_lands_on_a_floor_written_with_the_ropes_length_where_the_bob_is) {
  for (const double rtol : {1e-6, 1e-8, 1e-10, 1e-12, 1e-13}) check_floor_story(4.2, rtol);
}

// From random throws (each lands inside the reach) at random tolerances.
TEST(rope, random_throws_over_the_floor_land_slide_and_are_jerked_where_the_story_says) {
  std::mt19937 random(20261224);
  std::uniform_real_distribution<double> throw_rate(3.8, 4.4), exponent(-12, -8);
  for (int i = 0; i < 8; ++i) {
    const double theta_dot0 = throw_rate(random);
    check_floor_story(theta_dot0, std::pow(10.0, exponent(random)));
  }
}

// The twin's output written with the rope's length reads r (the file's outputs while slack).
TEST(rope, a_twins_output_written_with_the_ropes_length_reads_where_the_rope_lets_the_bob_be) {
  const lagrangian_system<rfr> r;
  const double y[4] = {0.7, 1.1, 0.3, -0.2};  // theta, r_l, theta_dot, r_l_dot
  const typename lagrangian_system<rfr>::controls none{};
  std::array<double, rfr::n_outputs> out{};
  ASSERT_EQ(rfr::n_outputs, 1u);
  rfr::outputs(0.0, y, r.u.data(), r.p.data(), none.data(), none.data(), out.data());
  EXPECT_DOUBLE_EQ(out[0], -1.1 * std::cos(0.7));
}

// ---- a rope above a slope --------------------------------------------------------------------

// The bob let go at rest at theta1 = 0.9 swings onto the slope h - l cos(theta) - s l sin(theta)
// = 0 at theta0 (0.8): the pendulum's time from rest, sqrt(l/g) times the integral of
// 1/sqrt(1 - k^2 sin^2(phi)) from phi0 to pi/2 (sin(theta/2) = k sin(phi), k = sin(theta1/2)).
// The plastic landing leaves it at rest there, where the slope pulls it down towards the pivot's
// side: held on its circle, its rope would push (the tension's formula m g cos(theta0) leaves the
// slope's force out). The constrained run ends there; followed, the rope goes slack at once and
// the bob slides down the slope from rest at g sin(alpha) (tan(alpha) = s).
using rs = models::rope_slope;
using rsr = models::rope_slope_relaxed;

struct slope_landing {
  double theta0 = 0, time = 0;
};

slope_landing rope_slope_landing() {
  const double l = rs::default_parameters[2], s = rs::default_parameters[3], h = rs::default_parameters[4];
  const double theta1 = 0.9;
  slope_landing out;
  double lo = 0.5, hi = theta1;  // the guard: negative at 0.5, positive at 0.9
  const auto guard = [&](double th) { return h - l * std::cos(th) - s * l * std::sin(th); };
  for (int i = 0; i < 100; ++i) (guard((lo + hi) / 2) < 0 ? lo : hi) = (lo + hi) / 2;
  out.theta0 = (lo + hi) / 2;
  const double k = std::sin(theta1 / 2), phi0 = std::asin(std::sin(out.theta0 / 2) / k);
  out.time =
      std::sqrt(l / g) * integral([&](double phi) { return 1 / std::sqrt(1 - k * k * std::sin(phi) * std::sin(phi)); },
                                  phi0, M_PI / 2, 200);
  return out;
}

TEST(rope, a_stop_holding_the_body_ends_the_constrained_run_whose_rope_would_push) {
  const slope_landing landing = rope_slope_landing();
  const lagrangian_system<rs> c;
  const auto log = elgen::testing::record_run(c, elgen::testing::default_state<rs>(), tolerance(1e-12, 3));
  ASSERT_EQ(log.result.status, outcome::slack) << log.result.message;
  EXPECT_NEAR(log.result.t_stop, landing.time, 1e-9);
  EXPECT_NE(log.result.message.find("the stop 'slope' holds the body"), std::string::npos) << log.result.message;
  ASSERT_EQ(log.result.held_stops.size(), 1u);
  EXPECT_NEAR(log.rows.back()[0], landing.theta0, 1e-9);
  for (const auto& e : log.events) EXPECT_NE(e.label, "slack:rope");
}

TEST(rope, followed_the_bob_on_the_slope_lets_its_rope_go_slack_and_slides_down) {
  const slope_landing landing = rope_slope_landing();
  const double l = rs::default_parameters[2], s = rs::default_parameters[3], h = rs::default_parameters[4];
  const double sin_a = s / std::sqrt(1 + s * s), cos_a = 1 / std::sqrt(1 + s * s);
  const double x0 = l * std::sin(landing.theta0);
  for (const double rtol : {1e-6, 1e-9, 1e-12, 1e-13}) {
    SCOPED_TRACE(rtol);
    const lagrangian_system<rs> c;
    const lagrangian_system<rsr> r;
    std::vector<follow_sample<rs>> rows;
    std::vector<event_record<rs>> events;
    const run_result result = follow_slack(
        c, r, elgen::testing::default_state<rs>(), tolerance(rtol, landing.time + 0.3),
        [&](const follow_sample<rs>& x) { rows.push_back(x); },
        [&](const event_record<rs>& e) { events.push_back(e); });
    ASSERT_EQ(result.status, outcome::completed) << result.message;
    const double time_tolerance = std::max(1e-9, 1e3 * rtol);
    bool slack = false;
    for (const auto& e : events)
      if (e.label == "slack:rope") {
        slack = true;
        EXPECT_NEAR(e.time, landing.time, time_tolerance);
      }
    EXPECT_TRUE(slack);
    std::size_t sliding = 0;
    for (const auto& x : rows) {
      if (x.t <= landing.time + time_tolerance) continue;
      const double tau = x.t - landing.time, radius = x.rope[0];
      const double px = radius * std::sin(x.y[0]), py = -radius * std::cos(x.y[0]);
      EXPECT_NEAR(px, x0 - g * sin_a * cos_a * tau * tau / 2, 1e3 * time_tolerance) << x.t;
      EXPECT_NEAR(py, -h + s * px, 1e-9) << x.t;  // on the slope
      EXPECT_TRUE(x.slack) << x.t;
      EXPECT_EQ(x.tension[0], 0.0) << x.t;
      // The slope's multiplier: its normal force m g cos(alpha) over the guard's gradient
      // |(-s, 1)| = 1/cos(alpha).
      EXPECT_NEAR(x.contact, rs::default_parameters[0] * g * cos_a * cos_a, 1e-6) << x.t;
      ++sliding;
    }
    EXPECT_GT(sliding, 25u);
  }
}

}  // namespace

// Several stops held at once in a twin whose mass matrix changes with r: the rates of their
// forces (from differences of M, f, the gradients and the curvatures, and one solve with the
// coupling of the held stops) are the forces' derivatives along the motion, from random states:
// the slope and the rope held together, and both ropes of the double pendulum.
template <class Model>
void expect_held_force_rates(lagrangian_system<Model> s, std::array<double, lagrangian_system<Model>::n> radius_at,
                             const char* what) {
  using vector = typename lagrangian_system<Model>::vector;
  constexpr int n = lagrangian_system<Model>::n;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(-1, 1);
  for (std::size_t k = 0; k < Model::n_events; ++k) s.contact.hold(k, k == 0 ? 1 : -1);
  const auto c = elgen::testing::check_held_force_rates_at(
      s,
      [&](std::mt19937_64& r) {
        vector y;
        for (int i = 0; i < n; ++i) {
          y[i] = radius_at[i] > 0 ? radius_at[i] * (1 + 0.3 * unit(r)) : 1.2 * unit(r);  // (r > 0)
          y[i + n] = 3 * unit(r);
        }
        return std::pair<double, vector>(0.0, y);
      },
      rng);
  EXPECT_LT(c.error, 1e-4) << what;
  EXPECT_GT(c.largest_rate, 1.0) << what;
}

TEST(rope_stops, the_rates_of_several_held_forces_are_their_derivatives_along_the_motion) {
  expect_held_force_rates(lagrangian_system<models::rope_slope_relaxed>{}, {0, 1.5}, "slope and rope");
  expect_held_force_rates(lagrangian_system<models::two_ropes_relaxed>{}, {0, 0, 1.0, 0.7}, "two ropes");
}
