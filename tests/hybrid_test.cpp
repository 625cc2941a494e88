// Hybrid runs that can be trusted at every tolerance: tolerance sweeps on models whose impacts
// accumulate (no guard past a stop, the same story at every tolerance, accumulation times
// converging), random starts of the pivot with buffers, Newton's law on a moving table against
// its closed form, contacts that hold g = 0 and dg/dt = 0, plastic impacts, starts on a stop,
// a guard oscillating fast inside one step, and events during finite-time moves.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "bead_on_rod_runs.hpp"
#include "bouncing_ball_runs.hpp"
#include "double_pendulum_wall_runs.hpp"
#include "elgen/runtime/simulation.hpp"
#include "fast_guard_runs.hpp"
#include "furze_pivot_impact_runs.hpp"
#include "furze_pivot_runs.hpp"
#include "lifted_ball_runs.hpp"
#include "mover_runs.hpp"
#include "run_log.hpp"
#include "runtime_support.hpp"
#include "seated_swing_runs.hpp"
#include "standing_swing_runs.hpp"
#include "table_ball_reset_runs.hpp"
#include "table_ball_runs.hpp"

using namespace elgen::runtime;
using elgen::testing::default_state;
using elgen::testing::run_log;
namespace models = elgen::models;

namespace {

const std::vector<double> sweep_tolerances = {1e-6, 1e-8, 1e-10, 1e-12, 1e-13};

// How far a stop's guard may be found on its forbidden side in the samples, relative to the
// guard's scale: its rounding (16 eps) and the drift a contact tolerates before it is projected
// away (1e-13), with a margin for the dense output between projections.
constexpr double past_stop_bound = 1e-11;

template <class Model>
run_log<Model> run(const lagrangian_system<Model>& s, const typename lagrangian_system<Model>::vector& y0,
                   const run_options& o) {
  return elgen::testing::record_run(s, y0, o);
}

run_options tolerance(double tol, double t_end, double dt = 0.001) {
  run_options o;
  o.t_end = t_end;
  o.sample_dt = dt;
  o.integrator.rtol = o.integrator.atol = tol;
  return o;
}

// The largest excursion of any stop's guard onto its forbidden side over the samples, relative
// to the guard's scale (at least 1).
template <class Model>
double worst_past_stop(const lagrangian_system<Model>& s, const run_log<Model>& log) {
  double worst = 0;
  for (std::size_t i = 0; i < log.rows.size(); ++i) {
    std::array<double, Model::n_events> g{}, scale{};
    const typename lagrangian_system<Model>::controls held{};  // (no finite-time moves)
    Model::guards(log.times[i], log.rows[i].data(), s.u.data(), s.p.data(), held.data(), held.data(), g.data());
    Model::guard_scales(log.times[i], log.rows[i].data(), s.u.data(), s.p.data(), held.data(), held.data(),
                        scale.data());
    for (std::size_t k = 0; k < Model::n_events; ++k) {
      if (!detail::is_stop<Model>(k)) continue;
      const double forbidden = Model::event_directions[k] * g[k];  // > 0: past the stop
      worst = std::max(worst, forbidden / std::max(1.0, scale[k]));
    }
  }
  return worst;
}

// The event labels with each run of repeated firings of one event collapsed into one: an
// accumulation resolves more or fewer of its impacts before its Zeno row depending on the
// tolerance, but the story must be the same.
template <class Model>
std::vector<std::string> collapsed(const run_log<Model>& log) {
  std::vector<std::string> s;
  for (const auto& e : log.events)
    if (s.empty() || s.back() != e.label) s.push_back(e.label);
  return s;
}

template <class Model>
std::vector<std::string> labels(const run_log<Model>& log) {
  std::vector<std::string> s;
  for (const auto& e : log.events) s.push_back(e.label);
  return s;
}

// The rows that are not plain firings (zeno:, release:, grazing:), as the run's story.
template <class Model>
std::vector<std::string> story(const run_log<Model>& log) {
  std::vector<std::string> s;
  for (const auto& e : log.events)
    if (e.label.find(':') != std::string::npos) s.push_back(e.label);
  return s;
}

template <class Model>
std::vector<double> accumulation_times(const run_log<Model>& log) {
  std::vector<double> t;
  for (const auto& e : log.events)
    if (e.label.rfind("zeno:", 0) == 0) t.push_back(e.time);
  return t;
}

// A tolerance sweep: completed, never past a stop, the same story, accumulations converging.
template <class Model>
void sweep(const std::string& what, const lagrangian_system<Model>& s,
           const typename lagrangian_system<Model>::vector& y0, double t_end, std::size_t min_accumulations) {
  std::vector<run_log<Model>> logs;
  for (double tol : sweep_tolerances) {
    logs.push_back(run(s, y0, tolerance(tol, t_end)));
    const auto& log = logs.back();
    EXPECT_EQ(log.result.status, outcome::completed) << what << " at " << tol << ": " << log.result.message;
    EXPECT_LT(worst_past_stop(s, log), past_stop_bound) << what << " at " << tol;
    EXPECT_GE(accumulation_times(log).size(), min_accumulations) << what << " at " << tol;
  }
  const auto& reference = logs.back();
  const std::vector<double> t_ref = accumulation_times(reference);
  double previous = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < logs.size(); ++i) {
    EXPECT_EQ(story(logs[i]), story(reference)) << what << " at " << sweep_tolerances[i];
    EXPECT_EQ(collapsed(logs[i]), collapsed(reference)) << what << " at " << sweep_tolerances[i];
    const std::vector<double> t = accumulation_times(logs[i]);
    if (t.size() != t_ref.size()) continue;
    double worst = 0;
    for (std::size_t j = 0; j < t.size(); ++j) worst = std::max(worst, std::abs(t[j] - t_ref[j]));
    // Converging: within a generous multiple of the tolerance, and not worse than the looser run
    // (up to the noise of the reference itself).
    EXPECT_LT(worst, 1e4 * sweep_tolerances[i] * std::max(1.0, t_end)) << what << " at " << sweep_tolerances[i];
    EXPECT_LT(worst, 10 * previous + 1e-11) << what << " at " << sweep_tolerances[i];
    previous = worst;
  }
}

template <class Model>
typename lagrangian_system<Model>::vector state(std::initializer_list<double> values) {
  typename lagrangian_system<Model>::vector y;
  Eigen::Index i = 0;
  for (double v : values) y[i++] = v;
  return y;
}

}  // namespace

TEST(hybrid_sweep, the_pivot_with_buffers_from_several_starts) {
  const lagrangian_system<models::furze_pivot> s;
  sweep("furze_pivot shipped start", s, default_state<models::furze_pivot>(), 14.0, 2);
  sweep("furze_pivot from -0.5, 0.501, 1.88, -1.892", s, state<models::furze_pivot>({-0.5, 1.88, 0.501, -1.892}), 14.0,
        1);
  sweep("furze_pivot from 0.2", s, state<models::furze_pivot>({0.2, 1.0, 0.0, 0.0}), 10.0, 0);
}

TEST(hybrid_sweep, the_pivot_with_derived_impacts) {
  const lagrangian_system<models::furze_pivot_impact> s;
  sweep("furze_pivot_impact", s, default_state<models::furze_pivot_impact>(), 14.0, 1);
}

TEST(hybrid_sweep, a_bouncing_ball_and_a_bead_stopped_on_a_swinging_rod) {
  lagrangian_system<models::bouncing_ball> ball;
  sweep("bouncing_ball", ball, default_state<models::bouncing_ball>(), 5.0, 1);
  const lagrangian_system<models::bead_on_rod> bead;
  sweep("bead_on_rod", bead, default_state<models::bead_on_rod>(), 6.0, 1);
}

TEST(hybrid_sweep, a_double_pendulum_leaning_on_a_wall) {
  // The wall at x = -0.2, the pendulum on its left: gravity pushes it onto the wall.
  lagrangian_system<models::double_pendulum_wall> s;
  s.p[5] = -0.2;
  s.p[6] = 0.5;
  sweep("double pendulum leaning on a wall", s, state<models::double_pendulum_wall>({-0.3, -0.3, 0.0, 0.0}), 10.0, 1);
}

// A plastic wall (e = 0): after the impact the pendulum's normal velocity is zero up to
// rounding, and where gravity pulls it away it leaves the wall at rest relative to it. Found by a
// sweep over the wall's distance: the rounding residue (about -1e-17) read as "the motion goes on
// through the wall" and stopped 10 of 20 runs with an event storm. Every distance and tolerance
// now completes, and the pendulum never goes through the wall.
TEST(hybrid_sweep, a_double_pendulum_hitting_a_plastic_wall_leaves_it_or_rides_it) {
  for (int i = 0; i < 20; ++i)
    for (const double tol : {1e-8, 1e-11, 1e-13}) {
      lagrangian_system<models::double_pendulum_wall> s;
      s.p[5] = -0.5 + 2.0 * i / 19;  // d
      s.p[6] = 0.0;                  // e
      SCOPED_TRACE("d = " + std::to_string(s.p[5]) + ", rtol = " + std::to_string(tol));
      const auto log = run(s, default_state<models::double_pendulum_wall>(), tolerance(tol, 20.0, 0.01));
      ASSERT_EQ(log.result.status, outcome::completed) << log.result.message;
      EXPECT_LT(worst_past_stop(s, log), past_stop_bound);
    }
}

TEST(hybrid_sweep, a_ball_on_a_moving_table_comes_to_rest_on_it) {
  lagrangian_system<models::table_ball> s;
  s.p[2] = 0.002;  // A w^2 = 0.8 < g: once at rest the ball stays on the table
  sweep("table ball at rest", s, state<models::table_ball>({0.05, 0.0}), 6.0, 1);
}

TEST(hybrid_sweep, the_swings_fire_the_same_events_at_converging_times_at_every_tolerance) {
  auto same_events = [](const std::string& what, auto system, auto y0, double t_end) {
    using Model = typename decltype(system)::model_type;
    // (The standing swing's rope goes slack at t = 13.7: its runs end there, with a slack event.)
    const auto reference = run(system, y0, tolerance(1e-13, t_end));
    ASSERT_TRUE(ended_as_modelled(reference.result.status)) << what << ": " << reference.result.message;
    ASSERT_GE(reference.events.size(), 2u) << what;
    for (std::size_t i = 0; i + 1 < sweep_tolerances.size(); ++i) {
      const double tol = sweep_tolerances[i];
      const run_log<Model> log = run(system, y0, tolerance(tol, t_end));
      ASSERT_EQ(log.result.status, reference.result.status) << what << " at " << tol << ": " << log.result.message;
      ASSERT_EQ(labels(log), labels(reference)) << what << " at " << tol;
      for (std::size_t j = 0; j < log.events.size(); ++j)
        EXPECT_NEAR(log.events[j].time, reference.events[j].time, 1e3 * tol * t_end) << what << " at " << tol;
    }
  };
  same_events("seated_swing", lagrangian_system<models::seated_swing>(), default_state<models::seated_swing>(), 20.0);
  same_events("standing_swing", lagrangian_system<models::standing_swing>(), default_state<models::standing_swing>(),
              20.0);
  same_events("double_pendulum_wall", lagrangian_system<models::double_pendulum_wall>(),
              default_state<models::double_pendulum_wall>(), 10.0);
}

TEST(hybrid_property, random_starts_of_the_pivot_never_pass_a_buffer) {
  std::mt19937_64 rng(20261215);
  std::uniform_real_distribution<double> angle1(-0.5, 0.5), angle2(-2.0, 2.0), speed1(-3.0, 3.0), speed2(-2.0, 2.0);
  for (int i = 0; i < 200; ++i) {
    const double y[4] = {angle1(rng), angle2(rng), speed1(rng), speed2(rng)};
    for (double tol : {1e-7, 1e-12}) {
      {
        const lagrangian_system<models::furze_pivot> s;
        const auto log = run(s, state<models::furze_pivot>({y[0], y[1], y[2], y[3]}), tolerance(tol, 6.0, 0.002));
        EXPECT_EQ(log.result.status, outcome::completed)
            << "start " << i << " at " << tol << ": " << log.result.message;
        EXPECT_LT(worst_past_stop(s, log), past_stop_bound) << "furze_pivot start " << i << " at " << tol;
      }
      {
        const lagrangian_system<models::furze_pivot_impact> s;
        const auto log =
            run(s, state<models::furze_pivot_impact>({y[0], y[1], y[2], y[3]}), tolerance(tol, 6.0, 0.002));
        EXPECT_EQ(log.result.status, outcome::completed)
            << "start " << i << " at " << tol << ": " << log.result.message;
        EXPECT_LT(worst_past_stop(s, log), past_stop_bound) << "furze_pivot_impact start " << i << " at " << tol;
      }
    }
  }
}

TEST(moving_table, impacts_follow_newtons_law_on_the_relative_velocity) {
  const lagrangian_system<models::table_ball> s;
  const double A = s.p[2], w = s.p[3], e = s.p[4];
  const auto log = run(s, default_state<models::table_ball>(), tolerance(1e-12, 3.0));
  ASSERT_EQ(log.result.status, outcome::completed) << log.result.message;
  std::size_t impacts = 0;
  for (const auto& ev : log.events) {
    if (ev.label != "table") continue;
    ++impacts;
    const double table_velocity = A * w * std::cos(w * ev.time);
    const double want = -e * ev.y_before[1] + (1 + e) * table_velocity;
    EXPECT_NEAR(ev.y_after[1], want, 1e-12 * std::max(1.0, std::abs(want))) << "t = " << ev.time;
    // The relative velocity reverses with the factor e.
    EXPECT_NEAR(ev.y_after[1] - table_velocity, -e * (ev.y_before[1] - table_velocity), 1e-12);
  }
  EXPECT_GE(impacts, 5u);
}

TEST(moving_table, the_law_written_as_a_reset_gives_the_same_run_and_rests_on_the_table) {
  // The reset stop's Zeno limit and contact use the relative normal velocity too: the ball comes
  // to rest at the table's velocity, not at zero.
  lagrangian_system<models::table_ball> impact;
  lagrangian_system<models::table_ball_reset> reset;
  impact.p[2] = reset.p[2] = 0.002;
  const auto a = run(impact, state<models::table_ball>({0.05, 0.0}), tolerance(1e-11, 4.0));
  const auto b = run(reset, state<models::table_ball_reset>({0.05, 0.0}), tolerance(1e-11, 4.0));
  ASSERT_EQ(a.result.status, outcome::completed) << a.result.message;
  ASSERT_EQ(b.result.status, outcome::completed) << b.result.message;
  ASSERT_EQ(labels(a), labels(b));
  for (std::size_t i = 0; i < a.events.size(); ++i) {
    EXPECT_NEAR(a.events[i].time, b.events[i].time, 1e-12);
    EXPECT_NEAR(a.events[i].y_after[1], b.events[i].y_after[1], 1e-10);
  }
  const double A = reset.p[2], w = reset.p[3];
  for (std::size_t i = 0; i < b.rows.size(); ++i)
    EXPECT_GT(b.rows[i][0] - A * std::sin(w * b.times[i]), -1e-12) << "t = " << b.times[i];
  EXPECT_EQ(b.events.back().label, "zeno:table");
}

TEST(moving_table, the_period_one_bouncing_motion_is_kept_over_50_periods) {
  // One bounce per table period T: the ball leaves at v+ = g T / 2 and comes back to the same
  // phase, v- = -g T / 2; Newton's law then fixes the phase: cos(w t0) = (1 - e) g T / (2 (1 + e) A w).
  // A = 0.03: the branch with sin(w t0) > 0 is stable (multipliers of modulus e, measured with
  // an independent impact map in Python; it loses stability near A = 0.037).
  lagrangian_system<models::table_ball> s;
  s.p[2] = 0.03;
  const double g = s.p[0], A = s.p[2], w = s.p[3], e = s.p[4];
  const double T = 2 * M_PI / w, v = g * T / 2;
  const double phase = std::acos((1 - e) * g * T / (2 * (1 + e) * A * w));  // the stable branch: sin > 0
  const double t0 = phase / w;
  run_options o = tolerance(1e-12, t0 + 50.5 * T);
  o.t_start = t0;
  const auto log = run(s, state<models::table_ball>({A * std::sin(phase), v}), o);
  ASSERT_EQ(log.result.status, outcome::completed) << log.result.message;
  std::vector<const event_record<models::table_ball>*> impacts;
  for (const auto& ev : log.events)
    if (ev.label == "table") impacts.push_back(&ev);
  ASSERT_EQ(impacts.size(), 50u);
  for (std::size_t i = 0; i < impacts.size(); ++i) {
    EXPECT_NEAR(impacts[i]->time, t0 + static_cast<double>(i + 1) * T, 1e-7) << "impact " << i + 1;
    EXPECT_NEAR(impacts[i]->y_before[1], -v, 1e-6) << "impact " << i + 1;
    EXPECT_NEAR(impacts[i]->y_after[1], v, 1e-6) << "impact " << i + 1;
  }
}

TEST(contact, a_ball_resting_on_a_moving_table_stays_on_it_with_the_tables_acceleration) {
  lagrangian_system<models::table_ball> s;
  s.p[2] = 0.002;
  const double g = s.p[0], m = s.p[1], A = s.p[2], w = s.p[3];
  const auto log = run(s, state<models::table_ball>({0.05, 0.0}), tolerance(1e-10, 6.0));
  ASSERT_EQ(log.result.status, outcome::completed) << log.result.message;
  const auto zeno =
      std::find_if(log.events.begin(), log.events.end(), [](const auto& ev) { return ev.label == "zeno:table"; });
  ASSERT_NE(zeno, log.events.end());
  EXPECT_EQ(log.events.back().label, "zeno:table");  // A w^2 < g: never released
  std::size_t checked = 0;
  for (std::size_t i = 0; i < log.rows.size(); ++i) {
    const double t = log.times[i];
    if (t <= zeno->time) continue;
    const double gap = log.rows[i][0] - A * std::sin(w * t);
    const double relative_velocity = log.rows[i][1] - A * w * std::cos(w * t);
    EXPECT_LT(std::abs(gap), 1e-12) << "t = " << t;
    EXPECT_LT(std::abs(relative_velocity), 1e-12) << "t = " << t;
    // lambda = m (g + table acceleration)
    EXPECT_NEAR(log.contact_force[i], m * (g - A * w * w * std::sin(w * t)), 1e-9 * m * g) << "t = " << t;
    ++checked;
  }
  EXPECT_GT(checked, 1000u);
}

// Thrown off the table after each rest (A w^2 just above g): impacts accumulate, the ball rides
// the table, leaves it, and again, hundreds of times. Found by a sweep: at A = 0.031 a release
// from a state 1.75e-12 inside the table (within the contact's drift, beyond the guard's
// rounding band) hit the table again at the same instant, accumulated, released, forever (17
// million events at one time). Every run of a grid of amplitudes and tolerances completes, time
// moves on after each release, and the ball never goes through the table.
TEST(contact, a_ball_thrown_off_a_vibrating_table_after_each_rest_is_followed_to_the_end) {
  for (const double A : {0.026, 0.028, 0.031, 0.033, 0.036})
    for (const double rtol : {1e-8, 1e-10, 1e-12}) {
      SCOPED_TRACE("A = " + std::to_string(A) + ", rtol = " + std::to_string(rtol));
      lagrangian_system<models::table_ball> s;
      s.p[2] = A;
      const double w = s.p[3];
      const auto log = run(s, state<models::table_ball>({0.05, 0.0}), tolerance(rtol, 40.0, 0.01));
      ASSERT_EQ(log.result.status, outcome::completed) << log.result.message;
      EXPECT_LT(log.events.size(), 20000u);
      std::size_t releases = 0;
      for (std::size_t i = 0; i + 1 < log.events.size(); ++i) {
        if (log.events[i].label != "release:table") continue;
        ++releases;
        EXPECT_GT(log.events[i + 1].time, log.events[i].time) << "the ball hit the table again as it left it";
      }
      EXPECT_GT(releases, 10u) << "the run should leave the table after rests";
      for (std::size_t i = 0; i < log.rows.size(); ++i)
        EXPECT_GT(log.rows[i][0] - A * std::sin(w * log.times[i]), -1e-9) << "below the table at t = " << log.times[i];
    }
}

template <class Model>
void expect_contact_held(const lagrangian_system<Model>& s, const run_log<Model>& log, std::size_t k,
                         const std::string& what) {
  std::size_t checked = 0;
  for (std::size_t i = 0; i < log.rows.size(); ++i) {
    if (log.contact_force[i] == 0) continue;  // free flight (the force's sign depends on the side)
    std::array<double, Model::n_events> g{}, scale{}, rate{};
    typename lagrangian_system<Model>::vector dy = log.rows[i];
    dy.template head<lagrangian_system<Model>::n>() = log.rows[i].template tail<lagrangian_system<Model>::n>();
    const typename lagrangian_system<Model>::controls ud{}, udd{}, uddd{};
    Model::guards(log.times[i], log.rows[i].data(), s.u.data(), s.p.data(), ud.data(), udd.data(), g.data());
    Model::guard_scales(log.times[i], log.rows[i].data(), s.u.data(), s.p.data(), ud.data(), udd.data(), scale.data());
    Model::guard_rates(log.times[i], log.rows[i].data(), s.u.data(), s.p.data(), dy.data(), ud.data(), udd.data(),
                       uddd.data(), rate.data());
    EXPECT_LT(std::abs(g[k]), 1e-12 * scale[k]) << what << " t = " << log.times[i];
    EXPECT_LT(std::abs(rate[k]), 1e-12 * scale[k]) << what << " t = " << log.times[i];
    ++checked;
  }
  EXPECT_GT(checked, 100u) << what;
}

TEST(contact, the_guard_and_its_rate_stay_at_zero_while_sticking) {
  for (double tol : {1e-6, 1e-10}) {
    const lagrangian_system<models::bead_on_rod> bead;
    expect_contact_held(bead, run(bead, default_state<models::bead_on_rod>(), tolerance(tol, 6.0)), 0, "bead");
    lagrangian_system<models::double_pendulum_wall> wall;
    wall.p[5] = -0.2;
    wall.p[6] = 0.5;
    expect_contact_held(wall,
                        run(wall, state<models::double_pendulum_wall>({-0.3, -0.3, 0.0, 0.0}), tolerance(tol, 10.0)), 0,
                        "leaning double pendulum");
    const lagrangian_system<models::furze_pivot> pivot;
    expect_contact_held(pivot, run(pivot, default_state<models::furze_pivot>(), tolerance(tol, 5.0)), 1, "pivot");
  }
}

// The rate of a held stop's force that the release scan reads (from differences of M, f, the
// gradient and the curvature, no second solve) is the force's derivative along the motion: for
// a mass matrix and a guard gradient that change with the state (the leaning double pendulum,
// the pivot with derived impacts), a stop that moves by itself (the table), and a stop held by
// its reset's own law (the pivot's buffers: the forces' own difference), from random states.
template <class Model>
void expect_held_force_rates(lagrangian_system<Model> s, std::size_t k, double t_max, const char* what) {
  using vector = typename lagrangian_system<Model>::vector;
  constexpr int n = lagrangian_system<Model>::n;
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> angle(-1.2, 1.2), speed(-3, 3), time(0, t_max);
  s.contact.hold(k, -1);
  const auto c = elgen::testing::check_held_force_rates_at(
      s,
      [&](std::mt19937_64& r) {
        vector y;
        for (int i = 0; i < n; ++i) y[i] = angle(r), y[i + n] = speed(r);
        return std::pair<double, vector>(time(r), y);
      },
      rng);
  EXPECT_LT(c.error, 1e-4) << what;
  EXPECT_GT(c.largest_rate, 1.0) << what;
}

TEST(contact, a_held_forces_rate_is_its_derivative_along_the_motion) {
  expect_held_force_rates(lagrangian_system<models::double_pendulum_wall>{}, 0, 0, "leaning double pendulum");
  expect_held_force_rates(lagrangian_system<models::furze_pivot_impact>{}, 0, 0, "pivot, derived impacts");
  expect_held_force_rates(lagrangian_system<models::furze_pivot>{}, 1, 0, "pivot, reset law");
  lagrangian_system<models::table_ball> table;
  table.p[2] = 0.05;  // A
  expect_held_force_rates(table, 0, 10, "vibrating table");
}

TEST(contact, a_plastic_impact_goes_straight_into_contact) {
  lagrangian_system<models::bouncing_ball> s;
  s.p[2] = 0;  // e = 0
  const auto log = run(s, default_state<models::bouncing_ball>(), tolerance(1e-10, 3.0));
  ASSERT_EQ(log.result.status, outcome::completed) << log.result.message;
  ASSERT_EQ(log.events.size(), 2u);
  EXPECT_EQ(log.events[0].label, "floor");
  EXPECT_EQ(log.events[1].label, "zeno:floor");
  EXPECT_NEAR(log.events[1].time, std::sqrt(2.0 / s.p[0]), 1e-12);
  EXPECT_EQ(log.events[1].zeno_remainder, 0.0);
  EXPECT_LT(std::abs(log.rows.back()[0]), 1e-12);
  EXPECT_LT(std::abs(log.rows.back()[1]), 1e-12);
}

TEST(contact, a_ball_started_on_the_floor_stays_there_or_bounces_off_it) {
  lagrangian_system<models::bouncing_ball> s;
  const auto at_rest = run(s, state<models::bouncing_ball>({0.0, 0.0}), tolerance(1e-10, 2.0));
  ASSERT_EQ(at_rest.result.status, outcome::completed) << at_rest.result.message;
  // At t = 0 the floor's impact finds no approach (v = 0): straight into contact.
  ASSERT_EQ(at_rest.events.size(), 2u);
  EXPECT_EQ(at_rest.events[0].label, "floor");
  EXPECT_EQ(at_rest.events[0].time, 0.0);
  EXPECT_EQ(at_rest.events[0].y_after, at_rest.events[0].y_before);
  EXPECT_EQ(at_rest.events[1].label, "zeno:floor");
  for (const auto& y : at_rest.rows) EXPECT_GT(y[0], -1e-12);
  // Moving down at 1 m/s from the floor: an impact at t = 0 and a rebound at e.
  const auto down = run(s, state<models::bouncing_ball>({0.0, -1.0}), tolerance(1e-10, 0.1));
  ASSERT_EQ(down.result.status, outcome::completed) << down.result.message;
  ASSERT_FALSE(down.events.empty());
  EXPECT_EQ(down.events.front().label, "floor");
  EXPECT_EQ(down.events.front().time, 0.0);
  EXPECT_DOUBLE_EQ(down.events.front().y_after[1], s.p[2]);
  for (const auto& y : down.rows) EXPECT_GT(y[0], -1e-12);
}

TEST(fast_guard, every_crossing_of_a_guard_oscillating_inside_one_step_is_found) {
  const lagrangian_system<models::fast_guard> s;
  const double w = s.p[0], c = s.p[1];
  run_options o = tolerance(1e-8, 3.0, 0.0);
  const auto log = run(s, default_state<models::fast_guard>(), o);
  ASSERT_EQ(log.result.status, outcome::completed) << log.result.message;
  std::vector<double> want;
  for (int k = 0; k < 100; ++k)
    for (double phase : {std::asin(c), M_PI - std::asin(c)}) {
      const double t = (phase + 2 * M_PI * k) / w;
      if (t > 0 && t < o.t_end) want.push_back(t);
    }
  std::sort(want.begin(), want.end());
  // The integrator's steps are long (x moves uniformly): several periods of the guard each.
  EXPECT_LT(log.result.stats.accepted, want.size() / 4);
  ASSERT_EQ(log.events.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(log.events[i].time, want[i], 1e-13) << i;
}

// fast_guard's runs are compiled for dop853 only (elgen_add_model PAIRS dop853): a dopri5 run
// says so instead of running.
TEST(fast_guard, a_run_with_a_pair_left_out_of_its_build_says_so) {
  const lagrangian_system<models::fast_guard> s;
  run_options o = tolerance(1e-8, 0.1, 0.0);
  o.integration = method::dopri5;
  try {
    run(s, default_state<models::fast_guard>(), o);
    ADD_FAILURE() << "the dopri5 run did not throw";
  } catch (const std::logic_error& e) {
    EXPECT_STREQ(e.what(),
                 "the dopri5 runs of the model fast_guard were not compiled (its elgen_add_model has PAIRS without "
                 "dopri5)");
  }
  o.integration = method::dop853;
  EXPECT_EQ(run(s, default_state<models::fast_guard>(), o).result.status, outcome::completed);
}

TEST(moves, events_are_found_during_a_finite_time_move_including_guards_of_the_moving_control) {
  const lagrangian_system<models::mover> s;
  const auto log = run(s, default_state<models::mover>(), tolerance(1e-10, 1.0, 0.01));
  ASSERT_EQ(log.result.status, outcome::completed) << log.result.message;
  std::vector<std::string> labels;
  for (const auto& e : log.events) labels.push_back(e.label);
  ASSERT_EQ(labels, (std::vector<std::string>{"start", "passing", "half"}));
  EXPECT_NEAR(log.events[0].time, 0.4, 1e-14);
  EXPECT_NEAR(log.events[1].time, 0.5, 1e-14);   // x = t
  EXPECT_NEAR(log.events[2].time, 0.55, 1e-12);  // the smoothstep is 1/2 halfway
  EXPECT_NEAR(log.events[2].u_before[0], 0.5, 1e-12);
}
