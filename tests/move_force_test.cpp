// Forces while the controls move over a finite time: a rope's force reads the controls' rates,
// which runs pass to it (zero between moves), and a stop carried by a move holds its contact with
// the moving controls' accelerations. Against references written here:
// a pendulum whose rope is paid out along the runtime's smoothstep (tests/models/reeled_rope.toml),
// its tension by Newton's radial balance T = m (g cos(theta) + length theta_dot^2 - length_ddot),
// its motion by an RK4 of theta_ddot = -(g sin(theta) + 2 length_dot theta_dot) / length written
// here; and the seated swing leaning over a finite time with its rope declared, whose tension the
// lean's rates do not change (the two halves' centre of mass stays at the seat); a ball on a table
// raised along the smoothstep (tests/models/raised_table.toml), pushed with m (g + h_ddot), let go
// where h_ddot = -g, landing where its parabola meets the table.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "elgen/runtime/simulation.hpp"
#include "raised_table_runs.hpp"
#include "reeled_rope_runs.hpp"
#include "seated_rope_move_runs.hpp"

using namespace elgen::runtime;
namespace models = elgen::models;

namespace {

run_options tolerance(double rtol, double t_end, double sample_dt) {
  run_options o;
  o.t_end = t_end;
  o.sample_dt = sample_dt;
  o.integrator.rtol = rtol;
  o.integrator.atol = rtol * 1e-2;
  return o;
}

// Every sample with the controls' values and rates as the run handed them out.
template <class Model>
struct move_log {
  run_result result;
  std::vector<event_record<Model>> events;
  std::vector<double> times;
  std::vector<typename lagrangian_system<Model>::vector> rows;
  std::vector<sampled_controls<Model>> controls;
  std::vector<double> contact;  // the held stops' force (0 in free flight)
};

template <class Model>
move_log<Model> record(const lagrangian_system<Model>& s, const typename lagrangian_system<Model>::vector& y0,
                       const run_options& o) {
  move_log<Model> out;
  out.result = simulate(
      s, y0, o,
      [&](double t, const auto& y, const sampled_controls<Model>& u, double lambda) {
        out.times.push_back(t);
        out.rows.push_back(y);
        out.controls.push_back(u);
        out.contact.push_back(lambda);
      },
      [&](const event_record<Model>& e) { out.events.push_back(e); });
  return out;
}

// ---- the rope paid out ------------------------------------------------------------------------

using reeled = models::reeled_rope;
constexpr double m = 2, g = 9.8, t_pay = 0.5, l_in = 1, l_out = 1.5;

// A control moved from `from` to `to` over [t0, t0 + tau] along S(s) = 10 s^3 - 15 s^4 + 6 s^5:
// its value and first three derivatives at t.
struct smoothstep_at {
  double x, x_dot, x_ddot, x_dddot;
  smoothstep_at(double t, double t0, double tau, double from, double to) {
    const double s = std::min(std::max((t - t0) / tau, 0.0), 1.0), d = to - from;
    const bool moving = t > t0 && t < t0 + tau;
    x = from + d * (10 * std::pow(s, 3) - 15 * std::pow(s, 4) + 6 * std::pow(s, 5));
    x_dot = moving ? d * (30 * s * s - 60 * std::pow(s, 3) + 30 * std::pow(s, 4)) / tau : 0;
    x_ddot = moving ? d * (60 * s - 180 * s * s + 120 * std::pow(s, 3)) / (tau * tau) : 0;
    x_dddot = moving ? d * (60 - 360 * s + 360 * s * s) / (tau * tau * tau) : 0;
  }
};

// The rope's length paid out over tau from t_pay.
struct length_at {
  double l, l_dot, l_ddot, l_dddot;
  length_at(double t, double tau) {
    const smoothstep_at x(t, t_pay, tau, l_in, l_out);
    l = x.x, l_dot = x.x_dot, l_ddot = x.x_ddot, l_dddot = x.x_dddot;
  }
};

double tension_by_hand(double t, double theta, double theta_dot, double tau) {
  const length_at L(t, tau);
  return m * (g * std::cos(theta) + L.l * theta_dot * theta_dot - L.l_ddot);
}

// dT/dt along the motion: m (-g sin(theta) theta_dot + length_dot theta_dot^2 + 2 length
// theta_dot theta_ddot - length_dddot).
double tension_rate_by_hand(double t, double theta, double theta_dot, double tau) {
  const length_at L(t, tau);
  const double theta_ddot = -(g * std::sin(theta) + 2 * L.l_dot * theta_dot) / L.l;
  return m * (-g * std::sin(theta) * theta_dot + L.l_dot * theta_dot * theta_dot + 2 * L.l * theta_dot * theta_ddot -
              L.l_dddot);
}

// (theta, theta_dot) by RK4 of the paid-out pendulum, steps of h from (0, y) to t.
struct rk4_pendulum {
  double tau, h;
  std::array<double, 2> rate(double t, const std::array<double, 2>& y) const {
    const length_at L(t, tau);
    return {y[1], -(g * std::sin(y[0]) + 2 * L.l_dot * y[1]) / L.l};
  }
  std::array<double, 2> step(double t, const std::array<double, 2>& y, double dt) const {
    const auto add = [](const std::array<double, 2>& a, const std::array<double, 2>& b, double c) {
      return std::array<double, 2>{a[0] + c * b[0], a[1] + c * b[1]};
    };
    const auto k1 = rate(t, y), k2 = rate(t + dt / 2, add(y, k1, dt / 2)), k3 = rate(t + dt / 2, add(y, k2, dt / 2)),
               k4 = rate(t + dt, add(y, k3, dt));
    return {y[0] + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]),
            y[1] + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])};
  }
  // Steps to t_pay and to the move's end land on the grid: the profile is smooth within a step.
  std::array<double, 2> at(double t) const {
    std::array<double, 2> y{0.4, 0.0};
    double now = 0;
    for (const double stop : {t_pay, t_pay + tau, t}) {
      const double to = std::min(stop, t);
      if (to <= now) continue;
      const int steps = static_cast<int>(std::ceil((to - now) / h));
      const double dt = (to - now) / steps;
      for (int i = 0; i < steps; ++i) y = step(now + i * dt, y, dt);
      now = to;
    }
    return y;
  }
};

lagrangian_system<reeled> paid_out_over(double tau) {
  lagrangian_system<reeled> s;
  s.p[4] = tau;
  return s;
}

std::array<double, reeled::n_outputs> outputs_of(const lagrangian_system<reeled>& s, const move_log<reeled>& log,
                                                 std::size_t i) {
  std::array<double, reeled::n_outputs> out{};
  const auto& u = log.controls[i];
  reeled::outputs(log.times[i], log.rows[i].data(), u.data(), s.p.data(), u.rate.data(), u.acceleration.data(),
                  out.data());
  return out;
}

TEST(rope_move, the_paid_out_ropes_tension_reads_the_lengths_acceleration_during_the_move) {
  ASSERT_STREQ(reeled::parameter_names[4], "tau");
  constexpr double tau = 0.6;
  const auto s = paid_out_over(tau);
  const auto log = record(s, lagrangian_system<reeled>::vector(0.4, 0.0), tolerance(1e-12, 2, 0.005));
  ASSERT_EQ(log.result.status, outcome::completed) << log.result.message;  // taut throughout
  std::size_t moving = 0;
  double held_error = 0;  // how wrong the force between moves would be during it
  for (std::size_t i = 0; i < log.times.size(); ++i) {
    const double t = log.times[i], theta = log.rows[i][0], theta_dot = log.rows[i][1];
    const length_at L(t, tau);
    SCOPED_TRACE("t = " + std::to_string(t));
    EXPECT_NEAR(log.controls[i][0], L.l, 1e-13);
    EXPECT_NEAR(log.controls[i].rate[0], L.l_dot, 1e-12);
    EXPECT_NEAR(log.controls[i].acceleration[0], L.l_ddot, 1e-11);
    const double T = tension_by_hand(t, theta, theta_dot, tau);
    EXPECT_GT(T, 0.0);
    EXPECT_NEAR(outputs_of(s, log, i)[0], T, 1e-12 * m * g);
    if (L.l_ddot != 0) ++moving;
    held_error = std::max(held_error, std::abs(m * L.l_ddot));
  }
  EXPECT_GT(moving, 100u);
  EXPECT_GT(held_error, 10.0);  // the rates matter: m length_ddot reaches 16 N
  const rk4_pendulum ref{tau, 1e-4};
  for (const double t : {0.9, 1.1, 2.0}) {
    const std::size_t i = static_cast<std::size_t>(std::lround(t / 0.005));
    ASSERT_NEAR(log.times[i], t, 1e-12);
    const auto y = ref.at(t);
    EXPECT_NEAR(log.rows[i][0], y[0], 1e-9) << t;
    EXPECT_NEAR(log.rows[i][1], y[1], 1e-9) << t;
  }
}

TEST(rope_move, the_slack_guards_rate_reads_the_lengths_jerk) {
  constexpr double tau = 0.6;
  const auto s = paid_out_over(tau);
  const auto log = record(s, lagrangian_system<reeled>::vector(0.4, 0.0), tolerance(1e-12, 1.2, 0.01));
  ASSERT_EQ(reeled::n_events, 2u);
  ASSERT_STREQ(reeled::event_names[1], "slack:tension");
  std::size_t moving = 0;
  for (std::size_t i = 0; i < log.times.size(); ++i) {
    const double t = log.times[i];
    const length_at L(t, tau);
    lagrangian_system<reeled>::vector dydt(log.rows[i][1], 0.0);  // theta_ddot by hand (s holds no move)
    dydt[1] = -(g * std::sin(log.rows[i][0]) + 2 * L.l_dot * log.rows[i][1]) / L.l;
    std::array<double, 2> g_values{}, rates{};
    const std::array<double, 1> jerk{L.l_dddot};
    const auto& u = log.controls[i];
    reeled::guards(t, log.rows[i].data(), u.data(), s.p.data(), u.rate.data(), u.acceleration.data(), g_values.data());
    reeled::guard_rates(t, log.rows[i].data(), u.data(), s.p.data(), dydt.data(), u.rate.data(), u.acceleration.data(),
                        jerk.data(), rates.data());
    EXPECT_NEAR(g_values[1], tension_by_hand(t, log.rows[i][0], log.rows[i][1], tau), 1e-12 * m * g) << t;
    EXPECT_NEAR(rates[1], tension_rate_by_hand(t, log.rows[i][0], log.rows[i][1], tau), 1e-10 * m * g) << t;
    if (L.l_dddot != 0) ++moving;
  }
  EXPECT_GT(moving, 50u);
}

// The first zero of the tension by hand along the RK4 reference (on a grid of h, then bisection
// by RK4 substeps from the grid point before it).
double slack_time_by_hand(double tau) {
  const rk4_pendulum ref{tau, 2e-5};
  const auto T = [&](double t, const std::array<double, 2>& y) { return tension_by_hand(t, y[0], y[1], tau); };
  std::array<double, 2> y = ref.at(t_pay);
  const double h = 1e-4;
  double t = t_pay;
  while (t < t_pay + tau) {
    const std::array<double, 2> next = ref.step(t, y, h);
    if (T(t + h, next) < 0) {
      double lo = 0, hi = h;
      for (int i = 0; i < 60; ++i) {
        const double mid = (lo + hi) / 2;
        (T(t + mid, ref.step(t, y, mid)) > 0 ? lo : hi) = mid;
      }
      return t + (lo + hi) / 2;
    }
    y = next;
    t += h;
  }
  return std::nan("");
}

TEST(rope_move, a_rope_paid_out_fast_goes_slack_during_the_move_where_its_tension_by_hand_is_zero) {
  constexpr double tau = 0.25;  // length_ddot reaches 46 m/s^2: more than g pulls the bob out
  const double ref = slack_time_by_hand(tau);
  ASSERT_GT(ref, t_pay);
  ASSERT_LT(ref, t_pay + tau / 2);  // while the length accelerates
  const auto s = paid_out_over(tau);
  for (const double rtol : {1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13}) {
    SCOPED_TRACE("rtol = " + std::to_string(rtol));
    const auto log = record(s, lagrangian_system<reeled>::vector(0.4, 0.0), tolerance(rtol, 3, 0.01));
    ASSERT_EQ(log.result.status, outcome::slack) << log.result.message;
    ASSERT_EQ(log.events.size(), 2u);  // pay_out, then the slack
    EXPECT_EQ(log.events[0].label, "pay_out");
    const auto& e = log.events[1];
    EXPECT_EQ(e.label, "slack:tension");
    EXPECT_NEAR(e.time, ref, 100 * rtol + 1e-11);
    EXPECT_NEAR(tension_by_hand(e.time, e.y_before[0], e.y_before[1], tau), 0.0, 1e-9 * m * g);
    EXPECT_GT(e.u_acceleration_after[0], g);  // the row says how fast the length moved there
    for (std::size_t i = 0; i + 1 < log.times.size(); ++i) EXPECT_GT(outputs_of(s, log, i)[0], 0.0) << log.times[i];
  }
}

// ---- the seated swing leaning over a finite time -----------------------------------------------

using seated = models::seated_rope_move;

TEST(rope_move, the_seated_swings_rope_pulls_as_its_seat_needs_through_the_finite_leans) {
  const lagrangian_system<seated> s;
  ASSERT_STREQ(seated::output_names[1], "rope");
  const double mass = s.p[0], gravity = s.p[1], l = s.p[2];
  const auto log = record(s, lagrangian_system<seated>::vector(0.3, 0.0), tolerance(1e-11, 8, 0.0005));
  ASSERT_EQ(log.result.status, outcome::completed) << log.result.message;
  std::size_t leaning = 0;
  for (std::size_t i = 0; i < log.times.size(); ++i) {
    std::array<double, seated::n_outputs> out{};
    const auto& u = log.controls[i];
    seated::outputs(log.times[i], log.rows[i].data(), u.data(), s.p.data(), u.rate.data(), u.acceleration.data(),
                    out.data());
    const double theta = log.rows[i][0], theta_dot = log.rows[i][1];
    EXPECT_NEAR(out[1], mass * (l * theta_dot * theta_dot + gravity * std::cos(theta)), 1e-12 * mass * gravity)
        << log.times[i];
    if (std::abs(u.acceleration[0]) > 1) ++leaning;
  }
  EXPECT_GT(leaning, 20u);  // samples inside the 0.01 s leans, where phi_ddot reaches 1e3
}

// ---- a stop carried by a finite-time move ---------------------------------------------------------

using table = models::raised_table;
constexpr double raise_at = 0.1, raise_tau = 0.5;

smoothstep_at table_at(double t) { return smoothstep_at(t, raise_at, raise_tau, 0, 1); }

// Where the table decelerates at g: h_ddot = -g in the move's second half (bisection on s).
double release_by_hand() {
  double lo = raise_at + raise_tau / 2, hi = raise_at + raise_tau * (1 - 1e-9);
  for (int i = 0; i < 200; ++i) {
    const double mid = (lo + hi) / 2;
    (table_at(mid).x_ddot > -g ? lo : hi) = mid;
  }
  return (lo + hi) / 2;
}

TEST(moving_stop, a_raised_table_pushes_m_g_plus_h_ddot_and_lets_the_ball_fly_where_it_decelerates_faster_than_g) {
  ASSERT_STREQ(table::parameter_names[2], "tau");
  const lagrangian_system<table> s;
  const double mass = s.p[0];
  const double t_release = release_by_hand();
  const smoothstep_at at_release = table_at(t_release);
  ASSERT_LT(at_release.x, 1.0);
  // The parabola from the table's height and speed there meets the table at rest at height 1.
  const double v = at_release.x_dot, rise = 1 - at_release.x;
  const double t_land = t_release + (v + std::sqrt(v * v - 2 * g * rise)) / g;
  ASSERT_GT(t_land, raise_at + raise_tau);
  const auto parabola = [&](double t) {
    return at_release.x + v * (t - t_release) - g / 2 * std::pow(t - t_release, 2);
  };
  for (const double rtol : {1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13}) {
    SCOPED_TRACE("rtol = " + std::to_string(rtol));
    const auto log = record(s, lagrangian_system<table>::vector(0.0, 0.0), tolerance(rtol, 1.5, 0.01));
    ASSERT_EQ(log.result.status, outcome::completed) << log.result.message;
    std::vector<std::string> labels;
    for (const auto& e : log.events) labels.push_back(e.label);
    // (At rest on the table at the start: the contact is found at once.)
    ASSERT_EQ(labels,
              (std::vector<std::string>{"table", "zeno:table", "raise", "release:table", "table", "zeno:table"}));
    EXPECT_NEAR(log.events[3].time, t_release, 100 * rtol + 1e-11);
    EXPECT_NEAR(log.events[4].time, t_land, 100 * rtol + 1e-11);
    std::size_t pushed = 0, flying = 0;
    for (std::size_t i = 0; i < log.times.size(); ++i) {
      const double t = log.times[i], z = log.rows[i][0];
      const smoothstep_at h = table_at(t);
      EXPECT_GE(z - h.x, -1e-9) << t;  // never into the table
      if (t < t_release - 1e-6 || t > t_land + 1e-6) {
        EXPECT_NEAR(z, h.x, 1e-9) << t;
        if (t > 0) {  // (the contact is found just after the row at t = 0)
          EXPECT_NEAR(log.contact[i], mass * (g + h.x_ddot), 1e-8 * mass * g) << t;
        }
        if (h.x_ddot != 0) ++pushed;
      } else if (t > t_release + 1e-6 && t < t_land - 1e-6) {
        EXPECT_EQ(log.contact[i], 0.0) << t;
        EXPECT_NEAR(z, parabola(t), 100 * rtol + 1e-10) << t;
        ++flying;
      }
    }
    EXPECT_GT(pushed, 20u);
    EXPECT_GT(flying, 40u);
  }
}

// The rate of the table's push that the release scan reads, during the move: d/dt m (g + h_ddot)
// = m h_dddot (the stop's curvature and the controls a step ahead, from the move's own law).
TEST(moving_stop, the_rate_of_a_raised_tables_push_is_m_h_dddot) {
  lagrangian_system<table> s;
  s.move.active = true;
  s.move.t0 = raise_at;
  s.move.duration = raise_tau;
  s.move.from = {0.0};
  s.move.to = {1.0};
  s.contact.hold(1, 1);
  const double mass = s.p[0];
  for (int i = 1; i < 50; ++i) {
    const double t = raise_at + raise_tau * i / 50.0;
    const smoothstep_at h = table_at(t);
    const lagrangian_system<table>::vector y(h.x, h.x_dot);
    lagrangian_system<table>::held_solution now;
    lagrangian_system<table>::coordinates z_ddot;
    s.contact_force(t, y, &z_ddot, nullptr, &now);
    EXPECT_NEAR(now.lambda[0], mass * (g + h.x_ddot), 1e-12 * mass * g) << t;
    lagrangian_system<table>::contact_forces rate{};
    s.held_force_rates(t, y, lagrangian_system<table>::vector(y[1], z_ddot[0]), now, rate);
    EXPECT_NEAR(rate[0], mass * h.x_dddot, 1e-5 * mass * (std::abs(h.x_dddot) + g / raise_tau)) << t;
  }
}

}  // namespace
