// A ball on a vibrating table, y_table = A sin(w t), Newton's law on the relative velocity (as an
// impact, and as a reset with a direction), against an independent reference: the free flight is
// a parabola, so each impact is a root of y(t) - A sin(w t) found on a fine grid and bisected; an
// impact below a rebound floor sticks, a stuck ball leaves where the contact force
// m (g - A w^2 sin(w t)) falls through zero. Over e in {0, 0.3, 0.6, 0.9}, a grid of amplitudes
// (the table throwing the ball, A w^2 > g, or not) and starts, at every tolerance 1e-6 ... 1e-13:
// every impact the reference resolves is found (the ball never enters the table: before, impacts
// in chattering sequences were missed and the ball sank up to 15 mm in), releases at the
// reference's times, and the same run whatever t_end.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "elgen/runtime/simulation.hpp"
#include "runtime_support.hpp"
#include "table_ball_reset_runs.hpp"
#include "table_ball_runs.hpp"

using namespace elgen::runtime;
using elgen::testing::set_parameter;
namespace models = elgen::models;

namespace {

const std::vector<double> tolerances = {1e-6, 1e-8, 1e-10, 1e-12, 1e-13};

struct table {
  double g = 9.8, A = 0.01, w = 20.0, e = 0.5;
  double position(double t) const { return A * std::sin(w * t); }
  double velocity(double t) const { return A * w * std::cos(w * t); }
  double acceleration(double t) const { return -A * w * w * std::sin(w * t); }
};

struct reference_event {
  double time;
  bool impact;   // else a release
  double speed;  // of an impact: the approach speed relative to the table
};

// The reference story to t_end: impacts above the rebound floor, contacts, releases.
std::vector<reference_event> reference(const table& tb, double y0, double v0, double t_end) {
  // A rebound below this sticks (or leaves at rest): its flight, u^2 / (2 a) high, stays well
  // above the rounding of y - A sin(w t).
  constexpr double floor_speed = 1e-5;
  std::vector<reference_event> out;
  double t = 0, y = y0, v = v0;
  bool stuck = false;
  auto flight = [&](double s) { return y + v * (s - t) - 0.5 * tb.g * (s - t) * (s - t) - tb.position(s); };
  auto bisect = [](auto&& f, double lo, double hi) {  // f(lo) > 0 >= f(hi)
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (lo + hi);
      (f(mid) > 0 ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  };
  while (t < t_end && out.size() < 100000) {
    if (stuck) {  // until the force m (g + table acceleration) falls through zero
      auto force = [&](double s) { return tb.g + tb.acceleration(s); };
      double s = t;
      while (s < t_end && force(s + 1e-5) > 0) s += 1e-5;
      if (s >= t_end) break;
      t = force(s) > 0 ? bisect(force, s, s + 1e-5) : s;
      y = tb.position(t);
      v = tb.velocity(t);
      out.push_back({t, false, 0});
      stuck = false;
      continue;
    }
    // The next root of the flight: a grid finer than the flight's time scale near its start,
    // growing geometrically (to 1e-4) away from it, then bisection.
    const double u = v - tb.velocity(t), a = -tb.g - tb.acceleration(t);
    double h = 1e-4;
    if (u > 0 && a < 0) h = std::min(h, 2 * u / -a / 50);
    double s = t;
    while (true) {
      const double next = s + std::min(1e-4, std::max(h, (s - t) / 8));
      if (next >= t_end || !(flight(next) > 0)) {
        if (next < t_end)
          s = bisect(flight, s == t ? t + 0.5 * h : s, next);
        else
          s = t_end;
        break;
      }
      s = next;
    }
    if (s >= t_end) break;
    const double vi = v - tb.g * (s - t);
    const double approach = tb.velocity(s) - vi;  // > 0
    out.push_back({s, true, approach});
    t = s;
    y = tb.position(s);
    if (tb.e * approach < floor_speed) {  // sticks where the table pushes, else leaves at rest
      stuck = tb.g + tb.acceleration(s) > 0;
      v = tb.velocity(s);
      if (!stuck) y += 1e-15;  // (departs: the table falls away faster than g)
    } else {
      v = tb.velocity(s) + tb.e * approach;
    }
  }
  return out;
}

template <class Model>
struct run_log {
  run_result result;
  std::vector<event_record<Model>> events;
  double worst_gap = 0;  // the deepest sample below the table
};

template <class Model>
run_log<Model> run(const table& tb, double y0, double v0, double tol, double t_end) {
  lagrangian_system<Model> s;
  set_parameter(s, "g", tb.g);
  set_parameter(s, "A", tb.A);
  set_parameter(s, "w", tb.w);
  set_parameter(s, "e", tb.e);
  run_options o;
  o.t_end = t_end;
  o.sample_dt = 0.0005;
  o.integrator.rtol = o.integrator.atol = tol;
  run_log<Model> out;
  typename lagrangian_system<Model>::vector y(y0, v0);
  out.result = simulate(
      s, y, o,
      [&](double t, const auto& state, const auto&, double) {
        out.worst_gap = std::min(out.worst_gap, state[0] - tb.position(t));
      },
      [&](const event_record<Model>& e) { out.events.push_back(e); });
  return out;
}

// The run's impacts faster than `speed` and its releases, against the reference's.
template <class Model>
void expect_the_reference(const table& tb, double y0, double tol, const std::vector<reference_event>& ref,
                          double t_end) {
  std::ostringstream label;
  label << Model::name << " e = " << tb.e << " A = " << tb.A << " y0 = " << y0 << " at " << tol;
  const std::string what = label.str();
  const auto log = run<Model>(tb, y0, 0.0, tol, t_end);
  ASSERT_EQ(log.result.status, outcome::completed) << what << ": " << log.result.message;
  // Never inside the table beyond the integration error of a departure from it.
  EXPECT_GT(log.worst_gap, -(1e-13 + 1e-2 * tol)) << what;
  constexpr double resolved = 1e-3;  // impacts at least this fast: both must have them
  std::vector<double> impacts, releases, want_impacts, want_releases;
  for (const auto& ev : log.events) {
    if (ev.label == "table" && tb.velocity(ev.time) - ev.y_before[1] > resolved) impacts.push_back(ev.time);
    if (ev.label == "release:table") releases.push_back(ev.time);
  }
  for (const auto& r : ref) {
    if (r.impact && r.speed > resolved) want_impacts.push_back(r.time);
    if (!r.impact) want_releases.push_back(r.time);
  }
  // Near t_end an event of one may fall after the other's end: compare up to t_end - 0.05.
  auto before_end = [&](std::vector<double>& v) {
    v.erase(std::remove_if(v.begin(), v.end(), [&](double t) { return t > t_end - 0.05; }), v.end());
  };
  before_end(impacts);
  before_end(releases);
  before_end(want_impacts);
  before_end(want_releases);
  EXPECT_GE(want_impacts.size(), tb.e > 0 ? 3u : 1u) << what;  // (a plastic impact on a table that never throws: one)
  ASSERT_EQ(impacts.size(), want_impacts.size()) << what;
  ASSERT_EQ(releases.size(), want_releases.size()) << what;
  const double bound = 1e-8 + 1e4 * tol;
  for (std::size_t i = 0; i < impacts.size(); ++i)
    EXPECT_NEAR(impacts[i], want_impacts[i], bound) << what << " impact " << i;
  for (std::size_t i = 0; i < releases.size(); ++i)
    EXPECT_NEAR(releases[i], want_releases[i], bound) << what << " release " << i;
}

}  // namespace

TEST(vibrating_table, every_resolved_impact_and_release_of_the_reference_at_every_tolerance) {
  const double t_end = 3.0;
  for (double e : {0.0, 0.3, 0.6, 0.9})
    for (double A : {0.005, 0.02, 0.05})
      for (double y0 : {0.1, 0.031}) {
        table tb;
        tb.A = A;
        tb.e = e;
        const std::vector<reference_event> ref = reference(tb, y0, 0.0, t_end);
        for (double tol : tolerances) expect_the_reference<models::table_ball>(tb, y0, tol, ref, t_end);
      }
}

TEST(vibrating_table, the_law_written_as_a_reset_with_a_direction_finds_the_same_impacts) {
  const double t_end = 3.0;
  for (double e : {0.3, 0.6})
    for (double A : {0.02, 0.05}) {
      table tb;
      tb.A = A;
      tb.e = e;
      const std::vector<reference_event> ref = reference(tb, 0.1, 0.0, t_end);
      for (double tol : {1e-6, 1e-10, 1e-13}) expect_the_reference<models::table_ball_reset>(tb, 0.1, tol, ref, t_end);
    }
}

TEST(vibrating_table, the_run_does_not_depend_on_t_end) {
  // Before, which impacts were missed depended on t_end (the first step after an impact runs to
  // it in free flight).
  table tb;
  tb.A = 0.05;
  tb.e = 0.6;
  for (double tol : {1e-6, 1e-10}) {
    const auto a = run<models::table_ball>(tb, 0.1, 0.0, tol, 3.0);
    const auto b = run<models::table_ball>(tb, 0.1, 0.0, tol, 4.37);
    std::size_t compared = 0;
    for (std::size_t i = 0; i < a.events.size() && i < b.events.size() && a.events[i].time < 2.9; ++i, ++compared) {
      EXPECT_EQ(a.events[i].label, b.events[i].label) << tol << " event " << i;
      EXPECT_NEAR(a.events[i].time, b.events[i].time, 1e3 * tol) << tol << " event " << i;
    }
    EXPECT_GT(compared, 10u);
  }
}

TEST(table, the_generated_code_knows_the_table_moves_and_the_buffers_do_not) {
  // event_guard_moves: a stop's guard reading t (or a control) moves by itself, and only then
  // does the scan follow its second derivative.
  EXPECT_TRUE(models::table_ball::event_guard_moves[0]);
  EXPECT_TRUE(models::table_ball_reset::event_guard_moves[0]);
}
