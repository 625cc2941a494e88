// Events: location, order, directions, conditions, grazing, terminal events, the jump
// conditions of sudden control moves and derived impacts, against closed forms.
#include "events.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <iostream>
#include <sstream>
#include <vector>

#include "bouncing_ball_runs.hpp"
#include "clock_runs.hpp"
#include "double_pendulum_wall_runs.hpp"
#include "elgen/runtime/events/jump.hpp"
#include "elgen/runtime/simulation.hpp"
#include "expression.hpp"
#include "furze_pivot_runs.hpp"
#include "growing_bounces_runs.hpp"
#include "lifted_ball_runs.hpp"
#include "model_error.hpp"
#include "reverser_runs.hpp"
#include "runtime_support.hpp"
#include "seated_swing_move_runs.hpp"
#include "seated_swing_runs.hpp"
#include "sideways_push_runs.hpp"
#include "slider_quadrature_runs.hpp"
#include "slider_runs.hpp"
#include "standing_swing_runs.hpp"

using namespace elgen::runtime;
using elgen::testing::default_state;
namespace models = elgen::models;
using ::testing::HasSubstr;

namespace {

template <class Model>
struct run_log {
  using vector = typename lagrangian_system<Model>::vector;
  run_result result;
  std::vector<event_record<Model>> events;
  std::vector<std::pair<double, vector>> rows;
  std::vector<double> contact_force;  // per row
};

template <class Model>
run_log<Model> run(const lagrangian_system<Model>& s, const typename lagrangian_system<Model>::vector& y0,
                   run_options o) {
  run_log<Model> out;
  out.result = simulate(
      s, y0, o,
      [&](double t, const auto& y, const auto&, double lambda) {
        out.rows.emplace_back(t, y);
        out.contact_force.push_back(lambda);
      },
      [&](const event_record<Model>& e) { out.events.push_back(e); });
  return out;
}

// Event times located to a few ulps of t.
bool within_ulps(double t, double expected, double ulps = 8) {
  return std::abs(t - expected) <= ulps * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(expected));
}

}  // namespace

TEST(events, every_crossing_in_order_with_directions_conditions_and_touches) {
  using clock = models::clock;
  const lagrangian_system<clock> s;
  run_options o;
  o.t_end = 2.0;
  o.sample_dt = 0.05;
  o.integrator.fixed_step = 0.25;  // x(t) = t; step boundaries at 0.25, 0.5, ...
  const auto log = run(s, default_state<clock>(), o);
  struct expected {
    const char* label;
    double time;
  };
  const std::vector<expected> want = {
      {"double", 0.3},        {"double", 0.301},       // twice inside one step
      {"grazing:touch", 0.4},                          // touched, not applied
      {"boundary", 0.5},                               // exactly at a step boundary
      {"first_of_two", 0.6},  {"second_of_two", 0.7},  // two guards in one step
      {"same_a", 1.0},        {"same_b", 1.0},         // simultaneous: file order
      {"stop", 1.2},                                   // terminal
  };
  ASSERT_EQ(log.events.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(log.events[i].label, want[i].label) << i;
    EXPECT_TRUE(within_ulps(log.events[i].time, want[i].time)) << want[i].label << " at " << log.events[i].time;
    EXPECT_EQ(log.events[i].index, i + 1);
  }
  EXPECT_EQ(log.result.status, outcome::terminal_event);
  EXPECT_THAT(log.result.message, HasSubstr("terminal event 'stop'"));
  EXPECT_TRUE(within_ulps(log.result.t_stop, 1.2));
  // The touch was not applied and 'blocked', 'wrong_way' did not fire: x = t throughout.
  for (const auto& [t, y] : log.rows) {
    EXPECT_NEAR(y[0], t, 1e-14);
    EXPECT_DOUBLE_EQ(y[1], 1.0);
  }
  EXPECT_TRUE(within_ulps(log.rows.back().first, 1.2));  // the last row is where it stopped
}

TEST(events, the_same_crossings_with_adaptive_steps) {
  using clock = models::clock;
  const lagrangian_system<clock> s;
  run_options o;
  o.t_end = 2.0;
  const auto log = run(s, default_state<clock>(), o);
  std::vector<std::string> labels;
  for (const auto& e : log.events) labels.push_back(e.label);
  EXPECT_EQ(labels, (std::vector<std::string>{"double", "double", "grazing:touch", "boundary", "first_of_two",
                                              "second_of_two", "same_a", "same_b", "stop"}));
}

TEST(events, an_event_does_not_refire_on_the_state_its_reset_produced) {
  using rev = models::reverser;
  const lagrangian_system<rev> s;
  run_options o;
  o.t_end = 3.0;
  const auto log = run(s, default_state<rev>(), o);
  ASSERT_EQ(log.events.size(), 1u);
  EXPECT_TRUE(within_ulps(log.events[0].time, 1.0));
  EXPECT_DOUBLE_EQ(log.events[0].y_after[1], -1.0);
  EXPECT_NEAR(log.rows.back().second[0], -1.0, 1e-12);  // x(3) = 1 − (3 − 1)
}

TEST(events, max_events_stops_the_run_and_keeps_the_output) {
  using ball = models::bouncing_ball;
  const lagrangian_system<ball> s;
  run_options o;
  o.t_end = 3.0;
  o.max_events = 3;
  const auto log = run(s, default_state<ball>(), o);
  EXPECT_EQ(log.result.status, outcome::too_many_events);
  EXPECT_THAT(log.result.message, HasSubstr("more than --max-events = 3"));
  EXPECT_EQ(log.events.size(), 3u);
  EXPECT_DOUBLE_EQ(log.rows.back().first, log.events.back().time);
}

TEST(events, bouncing_ball_impacts_follow_the_closed_form) {
  using ball = models::bouncing_ball;
  const lagrangian_system<ball> s;
  const double g = s.p[0], e = s.p[2], h0 = ball::default_state[0];
  const double v1 = std::sqrt(2 * g * h0);
  std::vector<double> times{std::sqrt(2 * h0 / g)}, speeds{e * v1};
  for (int k = 1; k < 20; ++k) {
    times.push_back(times.back() + 2 * speeds.back() / g);
    speeds.push_back(e * speeds.back());
  }
  run_options o;
  o.t_end = times.back() + 0.01;
  o.integrator.rtol = o.integrator.atol = 1e-13;
  const auto log = run(s, default_state<ball>(), o);
  ASSERT_EQ(log.result.status, outcome::completed) << log.result.message;
  ASSERT_EQ(log.events.size(), 20u);
  for (std::size_t k = 0; k < 20; ++k) {
    EXPECT_NEAR(log.events[k].time / times[k], 1.0, 1e-12) << "impact " << k + 1;
    const double height = log.events[k].y_after[1] * log.events[k].y_after[1] / (2 * g);  // apex after it
    const double expected = speeds[k] * speeds[k] / (2 * g);
    EXPECT_NEAR(height / expected, 1.0, 1e-12) << "height after impact " << k + 1;
    EXPECT_LT(std::abs(log.events[k].y_before[0]), 1e-12);  // on the floor
  }
}

TEST(events, seated_swing_gains_a2_over_l2_plus_a2_phi_star_each_half_swing) {
  using sw = models::seated_swing;
  const lagrangian_system<sw> s;
  const double l = s.p[2], a = s.p[3], phi_star = s.p[4];
  const double gain = a * a / (l * l + a * a) * phi_star;  // (3.5)
  // From the generated jump map.
  const double y[2] = {0.3, 0.0}, u0[1] = {0.0};
  double q[1] = {0};
  sw::event_configuration(0, 0.0, y, u0, s.p.data(), q);  // lean_back: phi 0 -> phi_star
  EXPECT_NEAR(q[0] - 0.3, gain, 1e-15);
  // From a simulation: the amplitude after each move grows by the gain.
  run_options o;
  o.t_end = 16.0;
  o.integrator.rtol = o.integrator.atol = 1e-12;
  const auto log = run(s, default_state<sw>(), o);
  ASSERT_EQ(log.result.status, outcome::completed) << log.result.message;
  std::vector<double> amplitudes;
  for (const auto& e : log.events)
    if (e.u_after[0] != e.u_before[0]) amplitudes.push_back(std::abs(e.y_after[0]));
  ASSERT_GE(amplitudes.size(), 6u);
  for (std::size_t k = 1; k < amplitudes.size(); ++k)
    EXPECT_NEAR(amplitudes[k] - amplitudes[k - 1], gain, 1e-10) << "half swing " << k;
  // Between moves the velocity is continuous at the turning points (p = 0 before and after).
  for (const auto& e : log.events) EXPECT_LT(std::abs(e.y_after[1]), 1e-12);
}

TEST(events, standing_swing_amplitudes_follow_4_5) {
  using st = models::standing_swing;
  const lagrangian_system<st> s;
  const double l = s.p[2], h = s.p[3], alpha = s.p[4];
  const double ratio3 = std::pow((l - alpha * h) / (l - h), 3);
  run_options o;
  o.t_end = 12.0;
  o.integrator.rtol = o.integrator.atol = 1e-13;
  const auto log = run(s, default_state<st>(), o);
  ASSERT_EQ(log.result.status, outcome::completed) << log.result.message;
  std::vector<double> amplitudes{st::default_state[0]};
  for (const auto& e : log.events)
    if (e.label == "squat") amplitudes.push_back(std::abs(e.y_before[0]));
  ASSERT_GE(amplitudes.size(), 5u);
  for (std::size_t k = 1; k < amplitudes.size(); ++k)
    EXPECT_NEAR((1 - std::cos(amplitudes[k])) / (ratio3 * (1 - std::cos(amplitudes[k - 1]))), 1.0, 1e-9)
        << "half swing " << k;
  // (4.4) at every stand-up: theta_dot+ = (L_sq/L_st)^2 theta_dot-.
  for (const auto& e : log.events) {
    if (e.label == "stand") {
      EXPECT_NEAR(e.y_after[1] / e.y_before[1], std::pow((l - alpha * h) / (l - h), 2), 1e-12);
    }
  }
}

// (4.6) is where one half swing from the widest swing a taut rope allows (theta = pi/2 at rest,
// squatting) reaches the top: after standing up at the bottom, H = L_st theta_dot^2 / 2 - g cos
// theta (4.3) reaches g, the value at the top at rest, exactly when (L_sq/L_st)^3 = 2. There the
// tension m (L theta_dot^2 + g cos theta) = m (2 H + 3 g cos theta) is -m g: the rope has gone
// slack on the way up, on both sides of (4.6). Over the top with the rope taut needs
// 2 H - 3 g >= 0 at the top, (L_sq/L_st)^3 >= 5/2 (derived here by hand): bracketed by runs.
TEST(events, standing_swing_turnover_threshold_4_6_is_bracketed) {
  using st = models::standing_swing;
  const double l = st::default_parameters[2], g = st::default_parameters[1], alpha = 0.5;
  auto threshold = [&](double ratio3) {  // h where (L_sq/L_st)^3 = ratio3
    const double c = std::pow(ratio3, -1.0 / 3.0);
    return (1 - c) / (1 - c * alpha) * l;
  };
  const double h_4_6 = threshold(2.0), h_taut = threshold(2.5);
  struct half_swing {
    double H = 0;               // after standing up
    bool over_the_top = false;  // theta < -pi before the run ended
    outcome status = outcome::completed;
  };
  auto from_the_widest_swing = [&](double h) {
    lagrangian_system<st> s;
    s.p[3] = h;
    s.p[4] = alpha;
    s.u[0] = l - alpha * h;
    run_options o;
    o.t_end = 4.0;
    o.sample_dt = 0.001;
    o.integrator.rtol = o.integrator.atol = 1e-12;
    const auto log = run(s, lagrangian_system<st>::vector(M_PI / 2, 0.0), o);
    half_swing out;
    out.status = log.result.status;
    for (const auto& e : log.events)
      if (e.label == "stand") {
        out.H = (l - h) * e.y_after[1] * e.y_after[1] / 2 - g;
        break;
      }
    for (const auto& [t, y] : log.rows) out.over_the_top = out.over_the_top || y[0] < -M_PI;
    return out;
  };
  const half_swing below = from_the_widest_swing(h_4_6 * (1 - 1e-3)), above = from_the_widest_swing(h_4_6 * (1 + 1e-3));
  EXPECT_LT(below.H, g);
  EXPECT_GT(above.H, g);
  for (const half_swing& r : {below, above}) {
    EXPECT_EQ(r.status, outcome::slack);  // before the top: the run ends there
    EXPECT_FALSE(r.over_the_top);
  }
  const half_swing slack = from_the_widest_swing(h_taut * (1 - 1e-3)),
                   taut = from_the_widest_swing(h_taut * (1 + 1e-3));
  EXPECT_EQ(slack.status, outcome::slack);
  EXPECT_FALSE(slack.over_the_top);
  EXPECT_NEAR(slack.H, 1.5 * g, 1e-2 * g);
  EXPECT_TRUE(taut.over_the_top) << outcome_name(taut.status);
}

namespace {

// G = d(x2 − d)/dq for the double pendulum against the wall, by hand.
Eigen::Vector2d wall_gradient(const Eigen::Vector4d& y, double l1, double l2) {
  return {l1 * std::cos(y[0]), l2 * std::cos(y[1])};
}

}  // namespace

TEST(events, derived_impact_conserves_energy_when_elastic) {
  using dw = models::double_pendulum_wall;
  lagrangian_system<dw> s;
  s.p[6] = 1.0;  // e = 1
  run_options o;
  o.t_end = 10.0;
  o.integrator.rtol = o.integrator.atol = 1e-12;
  const auto log = run(s, default_state<dw>(), o);
  ASSERT_GE(log.events.size(), 2u);
  for (const auto& e : log.events) {
    EXPECT_NEAR(e.energy_after / e.energy_before, 1.0, 1e-12);
    // and the normal velocity is reversed: the lower mass leaves the wall.
    const Eigen::Vector2d G = wall_gradient(e.y_after, s.p[3], s.p[4]);
    EXPECT_NEAR(G.dot(e.y_after.tail<2>()) / G.dot(e.y_before.tail<2>()), -1.0, 1e-12);
  }
}

TEST(events, derived_impact_loses_the_predicted_energy_and_keeps_the_orthogonal_momentum) {
  using dw = models::double_pendulum_wall;
  const lagrangian_system<dw> s;
  const double e = s.p[6], l1 = s.p[3], l2 = s.p[4];
  run_options o;
  o.t_end = 10.0;
  o.integrator.rtol = o.integrator.atol = 1e-12;
  const auto log = run(s, default_state<dw>(), o);
  ASSERT_GE(log.events.size(), 1u);
  for (const auto& ev : log.events) {
    const Eigen::Vector4d before = ev.y_before, after = ev.y_after;
    Eigen::Matrix2d M;
    dw::mass_matrix(ev.time, before.data(), nullptr, s.p.data(), M.data());
    const Eigen::Vector2d G = wall_gradient(before, l1, l2), v = before.tail<2>(), w = after.tail<2>();
    // Kinetic energy lost by a Newton impact: (1 − e²)/2 (G v)² / (G M^-1 G^T).
    const double predicted = (1 - e * e) / 2 * std::pow(G.dot(v), 2) / G.dot(M.inverse() * G);
    EXPECT_NEAR((ev.energy_before - ev.energy_after) / predicted, 1.0, 1e-10);
    // The normal velocity is reversed and scaled by e.
    EXPECT_NEAR(G.dot(w) / G.dot(v), -e, 1e-12);
    // The momentum change M (w − v) is along G: no component orthogonal to it.
    const Eigen::Vector2d dp = M * (w - v), orthogonal(G[1], -G[0]);
    EXPECT_LT(std::abs(orthogonal.dot(dp)), 1e-12 * (M * v).norm());
    // The configuration does not jump.
    EXPECT_EQ(after.head<2>(), before.head<2>());
  }
}

TEST(events, a_move_that_makes_dL_dq_unbounded_is_refused) {
  const std::string text = R"toml(name = "m"
[coordinates]
theta = 0.1
[controls]
phi = 0
[lagrangian]
L = "1/2*theta_dot^2 + theta*theta_dot*phi_dot + 1/2*phi_dot^2 - 1/2*theta^2"
[[event]]
name = "move"
when = "theta"
set = { phi = "1" }
)toml";
  const elgen::model m = elgen::parse_model(text, "models/m.toml");
  const elgen::derivation d = elgen::derive(m);
  try {
    elgen::derive_events(m, d);
    FAIL() << "the model was accepted";
  } catch (const elgen::model_error& e) {
    EXPECT_THAT(std::string(e.what()),
                ::testing::AllOf(HasSubstr("models/m.toml:8: event 'move': dL/dtheta contains "), HasSubstr("phi_dot"),
                                 HasSubstr("unbounded during a sudden move of 'phi'"),
                                 HasSubstr("use an explicit 'reset' or a finite-time move")));
  }
}

TEST(events, a_move_with_a_bounded_dL_dq_is_accepted_with_its_jump) {
  // The seated swing's derived jump map is (3.5) with momentum continuity.
  const elgen::model m = elgen::read_model(std::string(ELGEN_MODELS_DIR) + "/seated_swing.toml");
  const elgen::derivation d = elgen::derive(m);
  const elgen::events_derivation e = elgen::derive_events(m, d);
  ASSERT_EQ(e.events.size(), 2u);
  EXPECT_TRUE(e.events[0].configuration_jumps);
  EXPECT_TRUE(e.events[0].closed_form);
  const GiNaC::ex expected = elgen::parse_expression("theta + a^2/(l^2+a^2)*(phi_star - phi)", m.table);
  EXPECT_TRUE(GiNaC::normal(e.events[0].q_after[0] - expected).is_zero()) << e.events[0].q_after[0];
}

TEST(events, an_impact_on_a_moving_stop_acts_on_the_relative_normal_velocity) {
  // y_dot+ = -e y_dot- + (1 + e) A w cos(w t): the table's velocity enters, derived from the
  // guard's explicit time dependence (Newton's law on dg/dt, not on G q_dot).
  const elgen::model m = elgen::read_model(std::string(ELGEN_TEST_DIR) + "/models/table_ball.toml");
  const elgen::derivation d = elgen::derive(m);
  const elgen::events_derivation e = elgen::derive_events(m, d);
  ASSERT_EQ(e.events.size(), 1u);
  ASSERT_EQ(e.events[0].jump.size(), 1u);
  EXPECT_EQ(e.events[0].jump[0].first, "y_dot");
  const GiNaC::ex expected = elgen::parse_expression("-e*y_dot + (1 + e)*A*w*cos(w*t)", m.table);
  EXPECT_TRUE(GiNaC::normal(e.events[0].jump[0].second - expected).is_zero()) << e.events[0].jump[0].second;
  const GiNaC::ex v = elgen::parse_expression("y_dot - A*w*cos(w*t)", m.table);
  EXPECT_TRUE(GiNaC::normal(e.events[0].normal_velocity - v).is_zero()) << e.events[0].normal_velocity;
  // The contact's curvature d2g/dt2 at q_ddot = 0 is the table's acceleration, reversed.
  EXPECT_TRUE(GiNaC::normal(e.events[0].curvature - elgen::parse_expression("A*w^2*sin(w*t)", m.table)).is_zero())
      << e.events[0].curvature;
}

TEST(events, a_configuration_jump_integrates_dq_du_in_closed_form_where_an_antiderivative_is_known) {
  // dx/du = -cos(u) (GiNaC's integrator leaves it) and dtheta/ds = -l/(l^2 + s^2) (an arctangent).
  using sl = models::slider;
  static_assert(sl::event_configuration_jumps[0] && sl::event_configuration_closed_form[0]);
  const elgen::model m = elgen::read_model(std::string(ELGEN_TEST_DIR) + "/models/sideways_push.toml");
  const elgen::events_derivation e = elgen::derive_events(m, elgen::derive(m));
  ASSERT_TRUE(e.events[0].closed_form);
  const GiNaC::ex expected = elgen::parse_expression("theta - atan((s + 1)/l) + atan(s/l)", m.table);
  EXPECT_TRUE(GiNaC::normal(e.events[0].q_after[0] - expected).is_zero()) << e.events[0].q_after[0];
  // The generated closed form against the runtime's quadrature of the same rate.
  using push = models::sideways_push;
  static_assert(push::event_configuration_closed_form[0]);
  const lagrangian_system<push> s;
  run_options o;
  o.t_end = 8.0;  // the first forward turning point is a period 2 pi sqrt((l^2 + s^2)/k) = 6.7 in
  o.integrator.rtol = o.integrator.atol = 1e-12;
  const auto log = run(s, default_state<push>(), o);
  ASSERT_GE(log.events.size(), 1u);
  const auto& ev = log.events[0];
  const auto q = move_configuration<push>(s, ev.time, ev.y_before, ev.u_before, ev.u_after);
  EXPECT_NEAR(ev.y_after[0], q[0], 1e-13);
  const double l = s.p[0], s0 = ev.u_before[0], s1 = ev.u_after[0];
  EXPECT_NEAR(ev.y_after[0], ev.y_before[0] - std::atan(s1 / l) + std::atan(s0 / l), 1e-14);
}

TEST(events, a_configuration_jump_without_closed_form_is_integrated_by_quadrature) {
  using sq = models::slider_quadrature;
  static_assert(sq::event_configuration_jumps[0] && !sq::event_configuration_closed_form[0]);
  const lagrangian_system<sq> q;
  run_options oq;
  oq.t_end = 1.0;
  oq.integrator.rtol = oq.integrator.atol = 1e-12;
  const auto lq = run(q, default_state<sq>(), oq);
  ASSERT_EQ(lq.events.size(), 1u);
  // x+ = x- - the integral of 1/(2 + sin u) over [u-, u+], by the half-angle substitution.
  auto F = [](double u) { return 2 / std::sqrt(3.0) * std::atan((2 * std::tan(u / 2) + 1) / std::sqrt(3.0)); };
  const auto& eq = lq.events[0];
  EXPECT_NEAR(eq.y_after[0], eq.y_before[0] - (F(eq.u_after[0]) - F(eq.u_before[0])), 1e-13);
  using sl = models::slider;
  const lagrangian_system<sl> s;
  run_options o;
  o.t_end = 1.0;
  o.integrator.rtol = o.integrator.atol = 1e-12;
  const auto log = run(s, default_state<sl>(), o);
  ASSERT_EQ(log.events.size(), 1u);
  const auto& e = log.events[0];
  const double u0 = e.u_before[0], u1 = e.u_after[0];
  EXPECT_DOUBLE_EQ(u1, u0 + 1);
  // dx/du = −cos(u): x+ = x- − (sin(u+) − sin(u-)); the momentum x_dot + cos(u) u_dot is
  // continuous with u_dot = 0 on both sides, so x_dot does not jump.
  EXPECT_NEAR(e.y_after[0], e.y_before[0] - (std::sin(u1) - std::sin(u0)), 1e-12);
  EXPECT_NEAR(e.y_after[1], e.y_before[1], 1e-14);
}

TEST(events, finite_moves_converge_to_the_derived_jump_as_their_duration_shrinks) {
  // The seated swinger leaning back over tau (controls on a smoothstep, the equations keeping
  // their phi_dot and phi_ddot terms) against the sudden move of the derived jump map.
  using sudden = models::seated_swing;
  using finite = models::seated_swing_move;
  static_assert(finite::event_has_move[0] && !sudden::event_has_move[0]);
  run_options o;
  o.t_end = 4.0;  // after the first lean-back (t ≈ 3.23)
  o.integrator.rtol = o.integrator.atol = 1e-12;
  const auto reference = run(lagrangian_system<sudden>(), default_state<sudden>(), o);
  ASSERT_EQ(reference.result.status, outcome::completed);
  ASSERT_EQ(reference.events.size(), 2u);
  const auto y_ref = reference.rows.back().second;
  std::vector<double> errors;
  const std::vector<double> durations = {0.04, 0.02, 0.01, 0.005};
  for (double tau : durations) {
    lagrangian_system<finite> s;
    s.p[5] = tau;
    const auto log = run(s, default_state<finite>(), o);
    ASSERT_EQ(log.result.status, outcome::completed) << log.result.message;
    // The two turning points of the sudden run; the turning-point guard theta_dot may cross zero
    // again during a move (events are looked for during moves), setting the control to where the
    // move goes already: such a firing changes nothing.
    ASSERT_GE(log.events.size(), 2u);
    EXPECT_EQ(log.events[0].label, "sit_up");
    EXPECT_EQ(log.events[1].label, "lean_back");
    for (std::size_t i = 2; i < log.events.size(); ++i) {
      EXPECT_LT(log.events[i].time - log.events[1].time, tau) << "only during the move";
      EXPECT_EQ(log.events[i].y_after, log.events[i].y_before);
      EXPECT_EQ(log.events[i].u_after, log.events[i].u_before);
    }
    EXPECT_DOUBLE_EQ(log.events[1].y_after[0], log.events[1].y_before[0]);  // nothing jumps
    errors.push_back((log.rows.back().second - y_ref).norm());
  }
  std::ostringstream orders;
  for (std::size_t i = 1; i < errors.size(); ++i) {
    const double order = std::log2(errors[i - 1] / errors[i]);
    orders << (i > 1 ? ", " : "") << order;
    EXPECT_GT(order, 0.8) << "tau " << durations[i];
    EXPECT_LT(order, 2.5) << "tau " << durations[i];
  }
  ::testing::Test::RecordProperty("observed_orders", orders.str());
  std::cout << "finite move -> sudden jump: errors";
  for (double e : errors) std::cout << " " << e;
  std::cout << "; observed orders " << orders.str() << "\n";
  EXPECT_LT(errors.back(), 1e-2);
}

TEST(zeno, bouncing_ball_stops_at_the_accumulation_time_of_the_closed_form) {
  using ball = models::bouncing_ball;
  for (double e : {0.5, 0.9}) {
    lagrangian_system<ball> s;
    s.p[2] = e;
    const double g = s.p[0], h0 = ball::default_state[0];
    const double t0 = std::sqrt(2 * h0 / g), v0 = e * std::sqrt(2 * g * h0);  // first impact, rebound
    const double t_inf = t0 + 2 * v0 / (g * (1 - e));
    run_options o;
    o.t_end = 30.0;
    o.integrator.rtol = o.integrator.atol = 1e-10;
    o.zeno_follow = false;  // --zeno stop
    const auto log = run(s, default_state<ball>(), o);
    ASSERT_EQ(log.result.status, outcome::zeno) << log.result.message;
    EXPECT_NEAR(log.result.t_stop / t_inf, 1.0, 1e-10) << "e = " << e;
    // The remainder was tiny and its error bound smaller still compared with the tolerance.
    EXPECT_LT(log.result.zeno_remainder, 100 * o.integrator.rtol * t_inf);
    EXPECT_LT(log.result.zeno_error, 1e-3 * log.result.zeno_remainder + 1e-15);
    ASSERT_FALSE(log.events.empty());
    EXPECT_EQ(log.events.back().label, "zeno:floor");
    EXPECT_NEAR(log.events.back().time / t_inf, 1.0, 1e-10);
    // At the limit the ball lies on the floor at rest.
    EXPECT_LT(std::abs(log.rows.back().second[0]), 1e-12);
    EXPECT_EQ(log.rows.back().second[1], 0.0);
    EXPECT_GT(log.result.zeno_impacts, 20u);
  }
}

TEST(zeno, flights_that_shrink_and_grow_again_are_not_a_zeno_sequence) {
  using gb = models::growing_bounces;
  const lagrangian_system<gb> s;
  run_options o;
  o.t_end = 6.0;
  const auto log = run(s, default_state<gb>(), o);
  EXPECT_EQ(log.result.status, outcome::completed) << log.result.message;
  ASSERT_GE(log.events.size(), 6u);
  // The flights did shrink at first and grow later.
  std::vector<double> flights;
  for (std::size_t i = 1; i < log.events.size(); ++i) flights.push_back(log.events[i].time - log.events[i - 1].time);
  EXPECT_LT(flights[1], flights[0]);
  EXPECT_GT(flights.back(), flights[flights.size() - 2]);
  for (const auto& e : log.events) EXPECT_EQ(e.label, "floor");
}

TEST(zeno, a_ball_that_comes_to_rest_stays_on_the_floor_with_lambda_mg) {
  using ball = models::bouncing_ball;
  for (double e : {0.5, 0.9}) {
    lagrangian_system<ball> s;
    s.p[2] = e;
    const double g = s.p[0], m = s.p[1], h0 = ball::default_state[0];
    const double t_inf = std::sqrt(2 * h0 / g) + 2 * e * std::sqrt(2 * g * h0) / (g * (1 - e));
    run_options o;
    o.t_end = t_inf + 5;
    o.integrator.rtol = o.integrator.atol = 1e-10;
    const auto log = run(s, default_state<ball>(), o);
    ASSERT_EQ(log.result.status, outcome::completed) << log.result.message;
    // The accumulation is logged with the impacts resolved before it and the remainder.
    const auto zeno =
        std::find_if(log.events.begin(), log.events.end(), [](const auto& ev) { return ev.label == "zeno:floor"; });
    ASSERT_NE(zeno, log.events.end());
    EXPECT_NEAR(zeno->time / t_inf, 1.0, 1e-10);
    EXPECT_GT(zeno->zeno_impacts, 20u);
    EXPECT_GT(zeno->zeno_remainder, 0.0);
    EXPECT_EQ(log.events.back().label, "zeno:floor");  // never released
    for (std::size_t i = 0; i < log.rows.size(); ++i) {
      const auto& [t, y] = log.rows[i];
      if (t <= t_inf) continue;
      EXPECT_LT(std::abs(y[0]), 1e-12) << "t = " << t;
      EXPECT_LT(std::abs(y[1]), 1e-12) << "t = " << t;
      EXPECT_NEAR(log.contact_force[i] / (m * g), 1.0, 1e-10) << "t = " << t;
    }
  }
}

TEST(zeno, a_ball_lifted_off_the_floor_leaves_when_the_contact_force_vanishes) {
  using lb = models::lifted_ball;
  const lagrangian_system<lb> s;
  const double g = s.p[0], m = s.p[1], A = s.p[2];
  run_options o;
  o.t_end = 5.0;
  o.integrator.rtol = o.integrator.atol = 1e-12;
  const auto log = run(s, default_state<lb>(), o);
  ASSERT_EQ(log.result.status, outcome::completed) << log.result.message;
  const auto release =
      std::find_if(log.events.begin(), log.events.end(), [](const auto& ev) { return ev.label == "release:floor"; });
  ASSERT_NE(release, log.events.end());
  ASSERT_NE(release, log.events.begin());
  EXPECT_EQ(std::prev(release)->label, "zeno:floor");
  EXPECT_NEAR(release->time / (g / A), 1.0, 1e-8);  // lambda = m (g − A t) = 0
  // While in contact the force is m (g − A t); after the release the ball lifts off.
  for (std::size_t i = 0; i < log.rows.size(); ++i) {
    const auto& [t, y] = log.rows[i];
    if (t > std::prev(release)->time + 1e-6 && t < release->time - 1e-6) {
      EXPECT_NEAR(log.contact_force[i], m * (g - A * t), 1e-9 * m * g) << "t = " << t;
    }
    if (t > release->time + 0.1) {
      EXPECT_GT(y[0], 0.0);
      EXPECT_EQ(log.contact_force[i], 0.0);
    }
  }
}

TEST(zeno, the_pivot_with_buffers_runs_to_t_20_through_its_accumulations) {
  using fp = models::furze_pivot;
  const lagrangian_system<fp> s;
  run_options o;
  o.t_end = 20.0;
  o.sample_dt = 0.001;
  const auto log = run(s, default_state<fp>(), o);
  ASSERT_EQ(log.result.status, outcome::completed) << log.result.message;
  const double theta_star = s.p[5];
  double worst = 0;
  for (const auto& [t, y] : log.rows) worst = std::max(worst, std::abs(y[0]) - theta_star);
  EXPECT_LT(worst, 1e-9);
  std::size_t zenos = 0;
  for (std::size_t i = 0; i < log.events.size(); ++i) {
    const std::string& label = log.events[i].label;
    if (label.rfind("zeno:", 0) != 0) continue;
    ++zenos;
    // Each accumulation is followed by a release of the same buffer (before the run ends).
    ASSERT_LT(i + 1, log.events.size()) << "stuck at the end";
    EXPECT_EQ(log.events[i + 1].label, "release:" + label.substr(5));
    // Released, the body leaves the buffer: its velocity towards the buffer, zero while stuck,
    // is a rounding residue of either sign, not a touch of the buffer nanoseconds later.
    if (i + 2 < log.events.size()) {
      const auto& next = log.events[i + 2];
      EXPECT_FALSE(next.label == "grazing:" + label.substr(5) && next.time - log.events[i + 1].time < 1e-6)
          << next.label << " at t = " << next.time << ", " << next.time - log.events[i + 1].time
          << " after the release";
    }
  }
  EXPECT_GE(zenos, 1u);
}

TEST(zeno, stop_mode_ends_the_pivot_at_its_first_accumulation_without_passing_a_buffer) {
  using fp = models::furze_pivot;
  const lagrangian_system<fp> s;
  run_options o;
  o.t_end = 20.0;
  o.sample_dt = 0.001;
  o.zeno_follow = false;
  const auto log = run(s, default_state<fp>(), o);
  ASSERT_EQ(log.result.status, outcome::zeno) << log.result.message;
  EXPECT_EQ(log.events.back().label, "zeno:lower_buffer");
  const double theta_star = s.p[5];
  for (const auto& [t, y] : log.rows) EXPECT_LE(std::abs(y[0]), theta_star + 1e-9) << "t = " << t;
}

TEST(events, a_stop_whose_guard_reads_t_or_a_control_moves_by_itself) {
  // guard_moves: the scan follows such a guard's second derivative; a fixed stop's guard, or an
  // event that is no stop, does not move.
  const std::string head = R"toml(name = "m"
[parameters]
g = 9.8
[controls]
w = { initial = 0.5 }
[coordinates]
x = { initial = 1.0, velocity = 0.0 }
[lagrangian]
L = "1/2*x_dot^2 - g*x"
)toml";
  auto moves = [&](const std::string& when, const std::string& effect) {
    const elgen::model m = elgen::parse_model(
        head + "[[event]]\nname = \"e\"\nwhen = \"" + when + "\"\ndirection = \"falling\"\n" + effect + "\n",
        "models/m.toml");
    const elgen::derivation d = elgen::derive(m);
    return elgen::derive_events(m, d).events.at(0).guard_moves;
  };
  const std::string impact = "impact = { restitution = \"0.5\" }";
  EXPECT_FALSE(moves("x", impact));
  EXPECT_TRUE(moves("x - 0.1*sin(3*t)", impact));
  EXPECT_TRUE(moves("x - w", impact));
  EXPECT_TRUE(moves("x - w", "reset = { x_dot = \"-x_dot\" }"));
  EXPECT_FALSE(moves("x - w", "terminal = true"));  // not a stop
}
