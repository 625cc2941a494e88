#pragma once
// Following a rope through its slack phases: the constrained model (its rope taut) runs until
// its slack:<name> event; the relaxed twin (elgen generate --relaxed: the rope's quantity a
// coordinate r, bounded by the stop taut:<name>) flies from there, r = value and r_dot = 0,
// until the rope is taut again (the taut:<name> impact, with the constraint's restitution);
// then the constrained model again from the state after the jerk. Both models' runs are the
// ones compiled in their libraries; this is the glue between them.
//
// One rope (a twin with one coordinate more). A restitution above zero leaves the bob bouncing
// off the rope's reach: the twin goes on to the end of the run (its contact with the stop is the
// taut rope, its release the rope going slack again, logged as slack:<name>).
//
// What the follower hands out is the file's state (q, q_dot), the controls, the contact force,
// the rope's free length r (its value while taut) and whether the rope is slack; events are
// logged as the constrained model's records (the twin's states without r), numbered over the
// whole run. A switch is no sample of its own: each instant is handed out once, by the phase
// that begins there.

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>

#include "elgen/runtime/simulation.hpp"

namespace elgen::runtime {

// A sample of a followed run: the file's state and controls, the contact force, the rope's free
// length and rate (its value and 0 while taut), whether it is slack, and the energy (the twin's
// while slack: the motion along the rope counts).
template <class Constrained>
struct follow_sample {
  double t = 0;
  typename lagrangian_system<Constrained>::vector y;
  typename lagrangian_system<Constrained>::controls u{};
  double contact = 0, rope = 0, rope_rate = 0, energy = 0;
  bool slack = false;
};
template <class Constrained>
using follow_sample_function = std::function<void(const follow_sample<Constrained>&)>;

namespace detail {

template <class T>
struct not_deduced {
  using type = T;
};

// The controls of one model's array into the other's (the twin has the file's controls).
template <class From, class To>
void copy_controls(const From& from, To& to) {
  std::copy_n(from.begin(), to.size(), to.begin());
}

// Ends a twin's run at its first impact on the rope's stop (the jerk), when that impact is
// plastic: the constrained model goes on from there.
template <class Model>
class stop_at_jerk : public run_observer<Model> {
 public:
  using system_t = lagrangian_system<Model>;
  using vector = typename system_t::vector;
  explicit stop_at_jerk(std::size_t stop) : stop_(stop) {}
  void restarted(double, const vector&, const system_t&) override {}
  bool jumped(std::size_t k, double t, int, const system_t& before, const vector& y, const system_t&,
              const vector&) override {
    if (k != stop_) return true;
    jerked = before.model.event_restitution(k, t, y.data(), before.u.data(), before.p.data()) == 0.0;
    return !jerked;
  }
  void not_differentiable(double, const std::string&) override {}
  bool jerked = false;

 private:
  std::size_t stop_;
};

}  // namespace detail

// The run from y0 (the constrained model's state) with its rope followed through slack phases.
// `relaxed` carries the same parameters; its controls follow the constrained run's.
// With the integration pair Stages (both models' runs of that pair are called).
template <template <class> class Stages, class Constrained, class Relaxed>
run_result follow_slack_pair(const lagrangian_system<Constrained>& constrained,
                             const lagrangian_system<Relaxed>& relaxed,
                             const typename lagrangian_system<Constrained>::vector& y0, const run_options& options,
                             const typename detail::not_deduced<follow_sample_function<Constrained>>::type& sink,
                             const typename detail::not_deduced<event_function<Constrained>>::type& log = {}) {
  using cvector = typename lagrangian_system<Constrained>::vector;
  using rvector = typename lagrangian_system<Relaxed>::vector;
  constexpr std::size_t n = Constrained::n_coordinates;
  static_assert(Relaxed::n_coordinates == n + 1, "follow_slack follows one rope: its twin has one coordinate more");
  // The twin's stop and the rope's value there (its guard is value - r).
  std::size_t stop = Relaxed::n_events;
  for (std::size_t k = 0; k < Relaxed::n_events; ++k)
    if (std::string(Relaxed::event_names[k]).rfind("taut:", 0) == 0) stop = k;
  if (stop == Relaxed::n_events) throw std::logic_error("follow_slack: the relaxed model has no taut: stop");
  const std::string rope = std::string(Relaxed::event_names[stop]).substr(5);

  run_result total;
  std::size_t events = 0;
  // Each sample is handed out when the next one is later: at a switch's instant the phase after
  // it replaces the row of the phase before (the state after the jerk is the taut rope's).
  follow_sample<Constrained> sample, pending;
  bool has_pending = false;
  auto hand_out = [&]() {
    if (has_pending && sample.t != pending.t && sink) sink(pending);
    pending = sample;
    has_pending = true;
  };
  auto flush = [&]() {
    if (has_pending && sink) sink(pending);
    has_pending = false;
  };
  auto file_state = [&](const rvector& y) {
    cvector c;
    for (std::size_t i = 0; i < n; ++i) {
      c[static_cast<Eigen::Index>(i)] = y[static_cast<Eigen::Index>(i)];
      c[static_cast<Eigen::Index>(n + i)] = y[static_cast<Eigen::Index>(n + 1 + i)];
    }
    return c;
  };
  auto as_record = [&](const event_record<Relaxed>& e) {
    event_record<Constrained> c;
    c.index = ++events;
    c.time = e.time;
    c.event = Constrained::n_events;  // (no event of the constrained model)
    c.label = e.label == "release:taut:" + rope ? "slack:" + rope : e.label;
    c.energy_before = e.energy_before;
    c.energy_after = e.energy_after;
    c.y_before = file_state(e.y_before);
    c.y_after = file_state(e.y_after);
    detail::copy_controls(e.u_before, c.u_before);
    detail::copy_controls(e.u_after, c.u_after);
    c.zeno_impacts = e.zeno_impacts;
    c.zeno_remainder = e.zeno_remainder;
    return c;
  };
  auto rope_value = [&](double t, const rvector& y, const lagrangian_system<Relaxed>& s) {
    rvector at = y;
    at[static_cast<Eigen::Index>(n)] = 0;
    std::array<double, Relaxed::n_events> g{};
    Relaxed::guards(t, at.data(), s.u.data(), s.p.data(), g.data());
    return g[stop];
  };

  lagrangian_system<Constrained> c = constrained;
  lagrangian_system<Relaxed> r = relaxed;
  run_options o = options;
  o.sample_origin = std::isnan(options.sample_origin) ? options.t_start : options.sample_origin;
  cvector y = y0;
  std::size_t switches_here = 0;
  double last_switch = -std::numeric_limits<double>::infinity();
  while (true) {
    // Taut: the constrained model, to t_end or its rope's slack event.
    event_record<Constrained> last{};
    bool any = false;
    const double value = rope_value(o.t_start, rvector::Zero(), r);
    const sample_function<Constrained> taut_samples = [&](double t, const cvector& s, const auto& u, double contact) {
      sample.t = t, sample.y = s, sample.u = u, sample.contact = contact;
      sample.rope = value, sample.rope_rate = 0, sample.slack = false, sample.energy = c.energy(t, s);
      hand_out();
    };
    const event_function<Constrained> taut_events = [&](const event_record<Constrained>& e) {
      last = e;
      any = true;
      event_record<Constrained> numbered = e;
      numbered.index = ++events;
      if (log) log(numbered);
    };
    const run_result taut = simulate_pair<Constrained, Stages>(c, y, o, taut_samples, taut_events, nullptr);
    total.stats.accepted += taut.stats.accepted;
    total.stats.rejected += taut.stats.rejected;
    total.stats.evaluations += taut.stats.evaluations;
    total.t_stop = taut.t_stop;
    total.events = events;
    if (taut.status != outcome::slack) {
      total.status = taut.status;
      total.message = taut.message;
      flush();
      return total;
    }
    const double ts = taut.t_stop;
    if (any && last.time == ts && last.label == "slack:" + rope) {
      y = last.y_after;
      c.u = last.u_after;
    } else if (log) {  // slack at the start of this phase (after a jerk, or at the run's start)
      event_record<Constrained> e;
      e.index = ++events;
      e.time = ts;
      e.event = Constrained::n_events;
      e.label = "slack:" + rope;
      e.energy_before = e.energy_after = c.energy(ts, y);
      e.y_before = e.y_after = y;
      e.u_before = e.u_after = c.u;
      log(e);
    }
    switches_here = ts - last_switch <= 1e3 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(ts))
                        ? switches_here + 1
                        : 0;
    last_switch = ts;
    if (switches_here > 20) {
      total.status = outcome::event_storm;
      total.message = "the rope '" + rope + "' goes slack and taut again and again at t = " + std::to_string(ts);
      flush();
      return total;
    }
    // Slack: the twin from the rope's value, at rest along it.
    detail::copy_controls(c.u, r.u);
    rvector yr = rvector::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      yr[static_cast<Eigen::Index>(i)] = y[static_cast<Eigen::Index>(i)];
      yr[static_cast<Eigen::Index>(n + 1 + i)] = y[static_cast<Eigen::Index>(n + i)];
    }
    yr[static_cast<Eigen::Index>(n)] = rope_value(ts, yr, r);
    o.t_start = ts;
    detail::stop_at_jerk<Relaxed> watch(stop);
    event_record<Relaxed> jerk{};
    const sample_function<Relaxed> slack_samples = [&](double t, const rvector& s, const auto& u, double contact) {
      sample.t = t, sample.y = file_state(s), sample.contact = contact;
      detail::copy_controls(u, sample.u);
      sample.rope = s[static_cast<Eigen::Index>(n)], sample.rope_rate = s[static_cast<Eigen::Index>(2 * n + 1)];
      sample.slack = true, sample.energy = r.energy(t, s);
      hand_out();
    };
    const event_function<Relaxed> slack_events = [&](const event_record<Relaxed>& e) {
      jerk = e;
      if (log) log(as_record(e));
    };
    const run_result slack = simulate_pair<Relaxed, Stages>(r, yr, o, slack_samples, slack_events, &watch);
    total.stats.accepted += slack.stats.accepted;
    total.stats.rejected += slack.stats.rejected;
    total.stats.evaluations += slack.stats.evaluations;
    total.t_stop = slack.t_stop;
    total.events = events;
    if (!watch.jerked || slack.status != outcome::completed || slack.t_stop >= o.t_end) {
      total.status = slack.status;
      total.message = slack.message;
      flush();
      return total;
    }
    // Taut again: the constrained model from the state after the jerk.
    y = file_state(jerk.y_after);
    detail::copy_controls(jerk.u_after, c.u);
    o.t_start = slack.t_stop;
  }
}

// With the pair options.integration names.
template <class Constrained, class Relaxed>
run_result follow_slack(const lagrangian_system<Constrained>& constrained, const lagrangian_system<Relaxed>& relaxed,
                        const typename lagrangian_system<Constrained>::vector& y0, const run_options& options,
                        const typename detail::not_deduced<follow_sample_function<Constrained>>::type& sink,
                        const typename detail::not_deduced<event_function<Constrained>>::type& log = {}) {
  if (options.integration == method::dopri5)
    return follow_slack_pair<dopri5_stages>(constrained, relaxed, y0, options, sink, log);
  return follow_slack_pair<dop853_stages>(constrained, relaxed, y0, options, sink, log);
}

}  // namespace elgen::runtime
