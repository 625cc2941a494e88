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
  typename lagrangian_system<Constrained>::controls u_rate{}, u_acceleration{};  // zero between moves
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

// The follower's steps: a taut phase (the constrained model to its rope's slack event), a slack
// phase (the twin to the jerk), the maps between their states, and the hand-out of samples and
// records.
template <template <class> class Stages, class Constrained, class Relaxed>
class slack_follower {
 public:
  using cvector = typename lagrangian_system<Constrained>::vector;
  using rvector = typename lagrangian_system<Relaxed>::vector;
  static constexpr std::size_t n = Constrained::n_coordinates;
  static_assert(Relaxed::n_coordinates == n + 1, "follow_slack follows one rope: its twin has one coordinate more");

  slack_follower(const lagrangian_system<Constrained>& constrained, const lagrangian_system<Relaxed>& relaxed,
                 const run_options& options, const follow_sample_function<Constrained>& sink,
                 const event_function<Constrained>& log)
      : c_(constrained), r_(relaxed), o_(options), sink_(sink), log_(log) {
    for (std::size_t k = 0; k < Relaxed::n_events; ++k)
      if (std::string(Relaxed::event_names[k]).rfind("taut:", 0) == 0) stop_ = k;
    if (stop_ == Relaxed::n_events) throw std::logic_error("follow_slack: the relaxed model has no taut: stop");
    rope_ = std::string(Relaxed::event_names[stop_]).substr(5);
    slack_label_ = std::string(slack_event_prefix) + rope_;
    release_label_ = std::string("release:") + Relaxed::event_names[stop_];
    if (std::isnan(o_.sample_origin)) o_.sample_origin = o_.t_start;
  }

  run_result run(cvector y) {
    while (true) {
      const run_result taut = taut_phase(y);
      if (taut.status != outcome::slack) return finish(taut);
      if (storm_at(taut.t_stop))
        return finish(outcome::event_storm, "the rope '" + rope_ + "' goes slack and taut again and again at t = " +
                                                std::to_string(taut.t_stop));
      detail::stop_at_jerk<Relaxed> watch(stop_);
      const run_result slack = slack_phase(taut.t_stop, y, watch);
      if (!watch.jerked || slack.status != outcome::completed || slack.t_stop >= o_.t_end) return finish(slack);
      y = file_state(jerk_.y_after);  // taut again: the constrained model from the state after the jerk
      detail::copy_controls(jerk_.u_after, c_.u);
      o_.t_start = slack.t_stop;
    }
  }

 private:
  // The constrained model from (t_start, y) to t_end or its rope's slack event; y becomes the
  // state where it went slack. A phase that starts slack logs its slack:<name> row here.
  run_result taut_phase(cvector& y) {
    bool slack_logged = false;
    const sample_function<Constrained> samples = [&](double t, const cvector& s, const auto& u, double contact) {
      sample_.t = t, sample_.y = s, sample_.u = u, sample_.contact = contact;
      sample_.u_rate = u.rate, sample_.u_acceleration = u.acceleration;
      sample_.rope = rope_value(t, rvector::Zero(), u), sample_.rope_rate = 0;
      sample_.slack = false, sample_.energy = c_.energy(t, s);
      hand_out();
    };
    const event_function<Constrained> events = [&](const event_record<Constrained>& e) {
      if (e.label == slack_label_) {
        y = e.y_after;
        c_.u = e.u_after;
        slack_logged = true;
      }
      log(e);
    };
    const run_result r = simulate_pair<Constrained, Stages>(c_, y, o_, samples, events, nullptr);
    add(r);
    if (r.status == outcome::slack && !slack_logged) log(slack_record(r.t_stop, y));
    return r;
  }

  // The twin from where the rope went slack (r at its value, at rest along it) until the jerk
  // (watch ends it there when the jerk is plastic) or t_end.
  run_result slack_phase(double ts, const cvector& y, detail::stop_at_jerk<Relaxed>& watch) {
    detail::copy_controls(c_.u, r_.u);
    rvector yr = rvector::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      yr[static_cast<Eigen::Index>(i)] = y[static_cast<Eigen::Index>(i)];
      yr[static_cast<Eigen::Index>(n + 1 + i)] = y[static_cast<Eigen::Index>(n + i)];
    }
    yr[static_cast<Eigen::Index>(n)] = rope_value(ts, yr, c_.u);
    o_.t_start = ts;
    const sample_function<Relaxed> samples = [&](double t, const rvector& s, const auto& u, double contact) {
      sample_.t = t, sample_.y = file_state(s), sample_.contact = contact;
      detail::copy_controls(u, sample_.u);
      detail::copy_controls(u.rate, sample_.u_rate);
      detail::copy_controls(u.acceleration, sample_.u_acceleration);
      sample_.rope = s[static_cast<Eigen::Index>(n)], sample_.rope_rate = s[static_cast<Eigen::Index>(2 * n + 1)];
      sample_.slack = true, sample_.energy = r_.energy(t, s);
      hand_out();
    };
    const event_function<Relaxed> events = [&](const event_record<Relaxed>& e) {
      jerk_ = e;
      log(as_record(e));
    };
    const run_result r = simulate_pair<Relaxed, Stages>(r_, yr, o_, samples, events, &watch);
    add(r);
    return r;
  }

  // The rope's value at (t, y) with the controls u (a rope may hold a control): the twin's stop
  // guard, value - r, at r = 0.
  template <class Controls>
  double rope_value(double t, rvector y, const Controls& u) const {
    y[static_cast<Eigen::Index>(n)] = 0;
    typename lagrangian_system<Relaxed>::controls ur{}, held{};  // (a twin has no finite-time moves)
    detail::copy_controls(u, ur);
    std::array<double, Relaxed::n_events> g{};
    Relaxed::guards(t, y.data(), ur.data(), r_.p.data(), held.data(), held.data(), g.data());
    return g[stop_];
  }

  // The twin's state without r.
  static cvector file_state(const rvector& y) {
    cvector c;
    for (std::size_t i = 0; i < n; ++i) {
      c[static_cast<Eigen::Index>(i)] = y[static_cast<Eigen::Index>(i)];
      c[static_cast<Eigen::Index>(n + i)] = y[static_cast<Eigen::Index>(n + 1 + i)];
    }
    return c;
  }

  // A twin's record as the constrained model's (a release from the stop is the rope going slack).
  event_record<Constrained> as_record(const event_record<Relaxed>& e) const {
    event_record<Constrained> c;
    c.time = e.time;
    c.event = Constrained::n_events;  // (no event of the constrained model)
    c.label = e.label == release_label_ ? slack_label_ : e.label;
    c.energy_before = e.energy_before;
    c.energy_after = e.energy_after;
    c.y_before = file_state(e.y_before);
    c.y_after = file_state(e.y_after);
    detail::copy_controls(e.u_before, c.u_before);
    detail::copy_controls(e.u_after, c.u_after);
    c.zeno_impacts = e.zeno_impacts;
    c.zeno_remainder = e.zeno_remainder;
    return c;
  }

  // The row of a rope slack at a taut phase's start (after a jerk, or at the run's start).
  event_record<Constrained> slack_record(double t, const cvector& y) const {
    event_record<Constrained> e;
    e.time = t;
    e.event = Constrained::n_events;
    e.label = slack_label_;
    e.energy_before = e.energy_after = c_.energy(t, y);
    e.y_before = e.y_after = y;
    e.u_before = e.u_after = c_.u;
    return e;
  }

  // Numbered over the whole run.
  void log(event_record<Constrained> e) {
    e.index = ++events_;
    if (log_) log_(e);
  }

  // Each sample is handed out when the next one is later: at a switch's instant the phase after
  // it replaces the row of the phase before (the state after the jerk is the taut rope's).
  void hand_out() {
    if (has_pending_ && sample_.t != pending_.t && sink_) sink_(pending_);
    pending_ = sample_;
    has_pending_ = true;
  }

  // Switches less than 1000 ulps of t apart, more than 20 in a row: a storm, not progress.
  bool storm_at(double t) {
    const double window = 1e3 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(t));
    switches_here_ = t - last_switch_ <= window ? switches_here_ + 1 : 0;
    last_switch_ = t;
    return switches_here_ > 20;
  }

  void add(const run_result& r) {
    total_.stats.accepted += r.stats.accepted;
    total_.stats.rejected += r.stats.rejected;
    total_.stats.evaluations += r.stats.evaluations;
    total_.t_stop = r.t_stop;
  }

  run_result finish(const run_result& last) { return finish(last.status, last.message); }
  run_result finish(outcome status, const std::string& message) {
    if (has_pending_ && sink_) sink_(pending_);
    has_pending_ = false;
    total_.status = status;
    total_.message = message;
    total_.events = events_;
    return total_;
  }

  lagrangian_system<Constrained> c_;
  lagrangian_system<Relaxed> r_;
  run_options o_;
  const follow_sample_function<Constrained>& sink_;
  const event_function<Constrained>& log_;
  std::size_t stop_ = Relaxed::n_events;
  std::string rope_;
  std::string slack_label_, release_label_;  // slack:<name>; the twin's release from its stop
  run_result total_;
  std::size_t events_ = 0;
  follow_sample<Constrained> sample_, pending_;
  bool has_pending_ = false;
  event_record<Relaxed> jerk_{};
  std::size_t switches_here_ = 0;
  double last_switch_ = -std::numeric_limits<double>::infinity();
};

}  // namespace detail

// The run from y0 (the constrained model's state) with its rope followed through slack phases,
// with the integration pair Stages (both models' runs of that pair are called). `relaxed`
// carries the same parameters; its controls follow the constrained run's.
template <template <class> class Stages, class Constrained, class Relaxed>
run_result follow_slack_pair(const lagrangian_system<Constrained>& constrained,
                             const lagrangian_system<Relaxed>& relaxed,
                             const typename lagrangian_system<Constrained>::vector& y0, const run_options& options,
                             const typename detail::not_deduced<follow_sample_function<Constrained>>::type& sink,
                             const typename detail::not_deduced<event_function<Constrained>>::type& log = {}) {
  return detail::slack_follower<Stages, Constrained, Relaxed>(constrained, relaxed, options, sink, log).run(y0);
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
