// Contacts with several stops, and releases found wherever a contact force changes sign: a
// point mass in a V groove (two walls, each an impact; for the right angle the walls' normal
// motions decouple into two bouncing balls, whose accumulation times are closed forms), and a
// bead pressed against a stop by a force that changes sign (held while it pushes, released where
// it stops pushing, back by a plastic impact: closed-form release times, return times the roots
// of the closed-form free flight). At every tolerance from 1e-6 to 1e-13 and from random starts;
// invariants: no guard beyond its rounding bound on a forbidden side, no held force pulling.
#include "elgen/runtime/events/contact.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "elgen/runtime/simulation.hpp"
#include "groove_runs.hpp"
#include "pressed_bead_runs.hpp"
#include "run_log.hpp"
#include "runtime_support.hpp"

using namespace elgen::runtime;
using elgen::testing::run_log;
using elgen::testing::set_parameter;
namespace models = elgen::models;

namespace {

const std::vector<double> tolerances = {1e-6, 1e-8, 1e-10, 1e-12, 1e-13};

template <class Model>
run_log<Model> run(const lagrangian_system<Model>& s, const typename lagrangian_system<Model>::vector& y0, double tol,
                   double t_end, double dt = 0.001) {
  run_options o;
  o.t_end = t_end;
  o.sample_dt = dt;
  o.integrator.rtol = o.integrator.atol = tol;
  return elgen::testing::record_run(s, y0, o);
}

// The largest excursion of a stop's guard onto its forbidden side in the samples, over its bound
// (<= 1: never beyond it): the guard's rounding, and 1e-2 tol of its scale for the integration
// error of a flight leaving a stop at zero rate (a contact's drift is projected away).
template <class Model>
double worst_past_stop(const lagrangian_system<Model>& s, const run_log<Model>& log, double tol) {
  double worst = 0;
  for (std::size_t i = 0; i < log.rows.size(); ++i) {
    std::array<double, Model::n_events> g{}, scale{};
    const typename lagrangian_system<Model>::controls held{};  // (no finite-time moves)
    Model::guards(log.times[i], log.rows[i].data(), s.u.data(), s.p.data(), held.data(), held.data(), g.data());
    Model::guard_scales(log.times[i], log.rows[i].data(), s.u.data(), s.p.data(), held.data(), held.data(),
                        scale.data());
    for (std::size_t k = 0; k < Model::n_events; ++k) {
      const double bound =
          (guard_rounding_factor * std::numeric_limits<double>::epsilon() + 1e-2 * tol) * std::max(1.0, scale[k]);
      worst = std::max(worst, Model::event_directions[k] * g[k] / bound);
    }
  }
  return worst;
}

template <class Model>
std::vector<double> times_of(const run_log<Model>& log, const std::string& label) {
  std::vector<double> t;
  for (const auto& e : log.events)
    if (e.label == label) t.push_back(e.time);
  return t;
}

template <class Model>
std::size_t count_with_prefix(const run_log<Model>& log, const std::string& prefix) {
  return static_cast<std::size_t>(std::count_if(log.events.begin(), log.events.end(),
                                                [&](const auto& e) { return e.label.rfind(prefix, 0) == 0; }));
}

// ---- the right-angled groove: two bouncing balls along the walls' normals ----------------------

// The accumulation time of a ball at height h above its floor, rising at v, under gravity a,
// with restitution e: its first impact, then flights 2 e^j V / a.
double accumulation_time(double h, double v, double a, double e) {
  const double V = std::sqrt(v * v + 2 * a * h);
  const double first = (v + V) / a;
  return first + 2 * e * V / (a * (1 - e));
}

struct groove_start {
  double x, y, vx, vy;
};

// The walls y + x (left) and y - x (right) with m = 1: u = (y + x)/sqrt2 and w = (y - x)/sqrt2
// fall independently under g/sqrt2.
double left_time(const groove_start& s, double g, double e) {
  return accumulation_time((s.y + s.x) / std::sqrt(2.0), (s.vy + s.vx) / std::sqrt(2.0), g / std::sqrt(2.0), e);
}
double right_time(const groove_start& s, double g, double e) {
  return accumulation_time((s.y - s.x) / std::sqrt(2.0), (s.vy - s.vx) / std::sqrt(2.0), g / std::sqrt(2.0), e);
}

// A run of the groove with walls of slope k from `start`: completed, never beyond a wall, no
// release, both walls' impacts accumulated once, at rest in the corner held by both (forces
// summing to m g). Returns the run.
run_log<models::groove> expect_rest_in_the_corner(const groove_start& start, double tol, double k, double t_end) {
  using model = models::groove;
  lagrangian_system<model> s;  // g = 9.8, m = 1, e = 0.5
  set_parameter(s, "k", k);
  const auto y0 = (lagrangian_system<model>::vector() << start.x, start.y, start.vx, start.vy).finished();
  auto log = run(s, y0, tol, t_end, 0.002);
  std::ostringstream label;
  label << "k = " << k << " from (" << start.x << ", " << start.y << ", " << start.vx << ", " << start.vy << ") at "
        << tol;
  const std::string what = label.str();
  EXPECT_EQ(log.result.status, outcome::completed) << what << ": " << log.result.message;
  EXPECT_LE(worst_past_stop(s, log, tol), 1.0) << what;
  EXPECT_EQ(count_with_prefix(log, "release:"), 0u) << what << ": nothing pulls the mass off a wall";
  EXPECT_EQ(times_of(log, "zeno:left").size(), 1u) << what;
  EXPECT_EQ(times_of(log, "zeno:right").size(), 1u) << what;
  const auto& last = log.rows.back();
  EXPECT_LT(last.cwiseAbs().maxCoeff(), 1e-12) << what << ": " << last.transpose();
  EXPECT_NEAR(log.contact_force.back(), 9.8, 1e-9) << what;  // with k: lambda_l = lambda_r = m g / 2
  return log;
}

// The right angle: the accumulation times of the two decoupled bouncing balls.
void expect_the_closed_form(const groove_start& start, double tol) {
  const double g = 9.8, e = 0.5;
  const double t_left = left_time(start, g, e), t_right = right_time(start, g, e);
  const double t_end = std::max(t_left, t_right) + 1.0;
  const auto log = expect_rest_in_the_corner(start, tol, 1.0, t_end);
  const std::vector<double> zl = times_of(log, "zeno:left"), zr = times_of(log, "zeno:right");
  if (zl.size() != 1 || zr.size() != 1) return;
  // Within the Zeno detection's bound on the geometric tail's estimate.
  EXPECT_NEAR(zl[0], t_left, 1e4 * tol * t_end) << start.x << ", " << start.y << " at " << tol;
  EXPECT_NEAR(zr[0], t_right, 1e4 * tol * t_end) << start.x << ", " << start.y << " at " << tol;
}

}  // namespace

TEST(groove, the_mass_comes_to_rest_in_the_corner_held_by_both_walls_at_every_tolerance) {
  // One wall's impacts accumulate while the mass is held by the other: the second contact joins
  // the first (before, the first was dropped without a row and the mass slid out through it).
  for (double tol : tolerances) expect_the_closed_form({0.3, 1.0, 0.0, 0.0}, tol);
}

TEST(groove, random_starts_come_to_rest_in_the_corner) {
  std::mt19937_64 rng(28);
  std::uniform_real_distribution<double> height(0.2, 2.0), across(-0.9, 0.9), speed(-2.0, 2.0);
  for (int i = 0; i < 12; ++i) {
    const double y = height(rng);
    const groove_start start{across(rng) * y, y, speed(rng), speed(rng)};
    expect_the_closed_form(start, tolerances[static_cast<std::size_t>(i) % tolerances.size()]);
  }
}

TEST(groove, coupled_walls_bring_random_starts_to_rest_in_the_corner) {
  // k = 2: the walls' normals are not orthogonal, so an impact at one wall while the mass slides
  // on the other is a joint jump (Newton's law at the wall hit, the held wall kept unpassed).
  std::mt19937_64 rng(2028);
  std::uniform_real_distribution<double> height(0.3, 2.0), across(-0.45, 0.45), speed(-1.0, 1.0);
  for (int i = 0; i < 10; ++i) {
    const double y = height(rng);
    const groove_start start{across(rng) * y, y, speed(rng), speed(rng)};
    expect_rest_in_the_corner(start, tolerances[static_cast<std::size_t>(i) % tolerances.size()], 2.0, 6.0);
  }
}

TEST(groove, a_mass_dropped_onto_the_corner_hits_both_walls_at_once) {
  // x = 0: every impact is at both walls at one instant, one joint jump by Newton's law at each:
  // the impulses are equal, so the mass bounces straight up with e times its speed, as a ball on
  // a floor (v = sqrt(2 g h) at t1 = sqrt(2 h / g), accumulating at t1 (1 + e) / (1 - e)) also
  // where the walls' normals are coupled (k = 2; impacts applied one after the other would send
  // it sideways).
  const double g = 9.8, e = 0.5, h = 1.0;
  const double t1 = std::sqrt(2 * h / g), v = std::sqrt(2 * g * h), t_inf = t1 * (1 + e) / (1 - e);
  for (double k : {1.0, 2.0})
    for (double tol : tolerances) {
      const auto log = expect_rest_in_the_corner({0.0, h, 0.0, 0.0}, tol, k, 2.5);
      const std::vector<double> left = times_of(log, "left"), right = times_of(log, "right");
      // Together until one wall's accumulation is detected (the other's follows, held by the first).
      ASSERT_GE(std::min(left.size(), right.size()), 5u) << k << " at " << tol;
      for (std::size_t i = 0; i < std::min(left.size(), right.size()); ++i)
        EXPECT_EQ(left[i], right[i]) << k << " at " << tol << " impact " << i;
      const auto& first = log.events.front();
      EXPECT_NEAR(first.time, t1, 10 * tol) << k << " at " << tol;
      EXPECT_NEAR(first.y_after[2], 0.0, 1e-14) << k << " at " << tol;
      EXPECT_NEAR(first.y_after[3], e * v, 10 * tol) << k << " at " << tol;
      for (const std::string zeno : {"zeno:left", "zeno:right"}) {
        const std::vector<double> at = times_of(log, zeno);
        ASSERT_EQ(at.size(), 1u) << zeno << " " << k << " at " << tol;
        EXPECT_NEAR(at[0], t_inf, 1e4 * tol * 2.5) << zeno << " " << k << " at " << tol;
      }
    }
}

// ---- the pressed bead ---------------------------------------------------------------------------

namespace {

struct bead_parameters {
  double m = 0.5, g0 = 1.0, a = 2.0, w = 2 * M_PI;
  // The free flight from rest on the stop at t_r: x(t).
  double flight(double t_r, double t) const {
    const double s = t - t_r;
    return -g0 * s * s / 2 + a / (w * w) * (std::cos(w * t) - std::cos(w * t_r)) + a / w * std::sin(w * t_r) * s;
  }
  double force(double t) const { return m * (g0 + a * std::cos(w * t)); }  // while held
  // The first release after t: the force's downward zero.
  double release_after(double t) const {
    const double phase = std::acos(-g0 / a);  // in (pi/2, pi): the force falls through zero
    double r = phase / w;
    while (r <= t) r += 2 * M_PI / w;
    return r;
  }
  // The return onto the stop after the release at t_r: the first root of the flight (bisected).
  double return_after(double t_r) const {
    const double h = 1e-4;
    double lo = t_r + h;
    while (flight(t_r, lo + h) > 0) lo += h;
    double hi = lo + h;
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (lo + hi);
      (flight(t_r, mid) > 0 ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }
};

void expect_every_release(const bead_parameters& b, double tol) {
  using model = models::pressed_bead;
  lagrangian_system<model> s;
  set_parameter(s, "m", b.m);
  set_parameter(s, "g0", b.g0);
  set_parameter(s, "a", b.a);
  set_parameter(s, "w", b.w);
  const double t_end = 3.2 * 2 * M_PI / b.w;
  const auto log = run(s, (lagrangian_system<model>::vector() << 0.0, 0.0).finished(), tol, t_end, 0.0005);
  std::ostringstream label;
  label << "a = " << b.a << " at " << tol;
  const std::string what = label.str();
  ASSERT_EQ(log.result.status, outcome::completed) << what << ": " << log.result.message;
  EXPECT_LE(worst_past_stop(s, log, tol), 1.0) << what;
  // Held from t = 0; each period: released, back on the stop, held again.
  std::vector<double> releases, returns;
  for (double t = 0; (t = b.release_after(t)) < t_end;) {
    releases.push_back(t);
    const double back = b.return_after(t);
    if (back < t_end) returns.push_back(back);
    t = back;
  }
  const std::vector<double> found = times_of(log, "release:stop"), held = times_of(log, "zeno:stop");
  ASSERT_EQ(found.size(), releases.size()) << what;
  ASSERT_EQ(held.size(), returns.size() + 1) << what;  // and the contact at the start
  for (std::size_t i = 0; i < releases.size(); ++i) EXPECT_NEAR(found[i], releases[i], 1e-10 + 10 * tol) << what;
  for (std::size_t i = 0; i < returns.size(); ++i) EXPECT_NEAR(held[i + 1], returns[i], 1e-9 + 1e3 * tol) << what;
  // The force column: the closed form while held, never a pull; zero in flight.
  for (std::size_t i = 1; i < log.times.size(); ++i) {  // (the first row is before the contact begins)
    const double t = log.times[i];
    EXPECT_GE(log.contact_force[i], 0.0) << what << " t = " << t;
    bool in_flight = false;
    for (std::size_t j = 0; j < releases.size(); ++j) {
      const double back = j < returns.size() ? returns[j] : t_end;
      in_flight = in_flight || (t > releases[j] + 1e-6 && t < back - 1e-6);
    }
    if (in_flight) {
      EXPECT_EQ(log.contact_force[i], 0.0) << what << " t = " << t;
    } else if (std::abs(b.force(t)) > 1e-6) {
      EXPECT_NEAR(log.contact_force[i], b.force(t), 1e-9) << what << " t = " << t;
    }
  }
}

}  // namespace

TEST(pressed_bead, every_release_is_found_where_the_force_changes_sign) {
  for (double tol : tolerances) expect_every_release(bead_parameters{}, tol);
}

TEST(pressed_bead, short_pulls_inside_long_contact_steps_are_found) {
  // The force pulls for a tenth of each period only: a contact step (the bead at rest, the
  // integrator's error zero) spans it; the force's sign change is found inside the step.
  bead_parameters b;
  b.a = 1.05;
  for (double tol : tolerances) expect_every_release(b, tol);
}

TEST(groove, a_start_beyond_a_wall_is_refused) {
  // Below the corner: beyond both walls. The run does not start (before, it went on inside).
  using model = models::groove;
  const auto log = run(lagrangian_system<model>{},
                       (lagrangian_system<model>::vector() << 0.0, -0.1, 0.0, 0.0).finished(), 1e-10, 1.0);
  EXPECT_EQ(log.result.status, outcome::inside_stop);
  EXPECT_THAT(log.result.message, ::testing::HasSubstr("beyond the stop 'left'"));
  EXPECT_STREQ(outcome_name(log.result.status), "start inside a stop");
  EXPECT_TRUE(log.events.empty());
  EXPECT_EQ(log.result.t_stop, 0.0);
  // On a wall exactly is allowed: the mass slides down it into the corner.
  expect_rest_in_the_corner({0.5, 0.5, 0.0, 0.0}, 1e-10, 1.0, 3.0);
}

TEST(groove, a_mass_at_rest_in_the_corner_is_held_by_both_walls_from_the_start) {
  // Both guards zero at rest: the first contact begins, and the other wall, at zero with zero
  // rate, is still a stop the mass presses into (before, it was left without a side and the mass
  // sank through it).
  for (double k : {1.0, 2.0})
    for (double tol : tolerances) expect_rest_in_the_corner({0.0, 0.0, 0.0, 0.0}, tol, k, 1.0);
}
