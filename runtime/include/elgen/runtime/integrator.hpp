#pragma once
// Embedded Runge–Kutta pairs with dense output and Hairer's step-size control:
// Dormand–Prince 5(4) (as in Hairer's DOPRI5) and 8(5,3) (as in DOP853), after
// E. Hairer, S. P. Nørsett, G. Wanner, Solving Ordinary Differential Equations I, 2nd ed.,
// Springer 1993, sections II.4-II.6 and II.10.
//
// A System has `static constexpr int dimension` and
// `void operator()(double t, const vector& y, vector& dydt) const`. State vectors are
// fixed-size Eigen vectors, or (dimension Eigen::Dynamic, with `static constexpr int
// max_dimension`) of run-time size within a fixed capacity, which the System's operator() gives
// dydt: a step allocates nothing and calls nothing virtually.

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>

#include "elgen/runtime/tableaus.hpp"
#include "elgen/runtime/vectors.hpp"

namespace elgen::runtime {

enum class method { dopri5, dop853 };

const char* method_name(method m);

struct integrator_options {
  double rtol = 1e-10;
  double atol = 1e-10;
  double initial_step = 0;  // 0: chosen by Hairer's starting-step algorithm
  double max_step = std::numeric_limits<double>::infinity();
  double fixed_step = 0;  // > 0: no step control, every step of this size (order studies)
  std::size_t max_steps = 50'000'000;
};

enum class step_status {
  accepted,             // a step was taken; t() moved on
  finished,             // t() == t_end
  step_size_underflow,  // the step size fell below the resolution of t
  non_finite,           // the right-hand side or the state became NaN or infinite
  too_many_steps,
};

struct integrator_stats {
  std::size_t accepted = 0;
  std::size_t rejected = 0;
  std::size_t evaluations = 0;
};

namespace detail {

template <class Vector>
double error_norm(const Vector& error, const Vector& y0, const Vector& y1, double rtol, double atol) {
  const Vector scale = (atol + rtol * y0.cwiseAbs().cwiseMax(y1.cwiseAbs()).array()).matrix();
  return std::sqrt(ordered_squares(error.cwiseQuotient(scale)) / static_cast<double>(error.size()));
}

// Weight vectors of the DOP853 tableau as types, for sums unrolled at compile time: `size`
// weights, the j-th `at(j)`.
template <std::size_t S>
struct dop853_row {  // stage S (12: the solution weights b; 13..15: the dense-output stages)
  static constexpr std::size_t size = S;
  static constexpr double at(std::size_t j) { return dop853_tableau::a[S][j]; }
};
struct dop853_b {
  static constexpr std::size_t size = 12;
  static constexpr double at(std::size_t j) { return dop853_tableau::b[j]; }
};
struct dop853_e5 {
  static constexpr std::size_t size = 12;
  static constexpr double at(std::size_t j) { return dop853_tableau::e5[j]; }
};
struct dop853_er3 {
  static constexpr std::size_t size = 12;
  static constexpr double at(std::size_t j) { return dop853_tableau::er3[j]; }
};
template <std::size_t R>
struct dop853_d {  // row R of the continuous extension
  static constexpr std::size_t size = 16;
  static constexpr double at(std::size_t j) { return dop853_tableau::d[R][j]; }
};

// The indices of W's nonzero weights, in order.
template <class W>
struct nonzero_weights {
  static constexpr std::size_t count = [] {
    std::size_t n = 0;
    for (std::size_t j = 0; j < W::size; ++j) n += W::at(j) != 0.0;
    return n;
  }();
  static constexpr std::array<std::size_t, count> index = [] {
    std::array<std::size_t, count> out{};
    std::size_t n = 0;
    for (std::size_t j = 0; j < W::size; ++j)
      if (W::at(j) != 0.0) out[n++] = j;
    return out;
  }();
};

}  // namespace detail

// The 5(4) pair: 7 stages, first same as last, 4th-order continuous extension.
template <class System>
class dopri5_stages {
 public:
  static constexpr int N = System::dimension;
  using vector = state_vector<System>;
  static constexpr int order = 5;       // order of the propagated solution
  static constexpr double beta = 0.04;  // Lund stabilisation of the step controller
  static constexpr double expo = 0.2 - beta * 0.75;
  static constexpr double fac_min = 0.2, fac_max = 10.0, safety = 0.9;

  // One attempt from (t, y) with f0 = f(t, y); writes y_new, f_new and returns the error norm.
  // (The sums are written out entry by entry, in the order an Eigen expression of them adds:
  // the same bits, and a fraction of the templates to compile per model.)
  double attempt(const System& f, double t, const vector& y, const vector& f0, double h, vector& y_new, vector& f_new,
                 const integrator_options& o, std::size_t& evals) {
    using namespace dopri5_tableau;
    const Eigen::Index n = y.size();
    k1_ = f0;
    y_stage_ = y;  // (its size, for a vector of run-time size)
    for (Eigen::Index i = 0; i < n; ++i) y_stage_[i] = y[i] + h * (a21 * k1_[i]);
    f(t + c2 * h, y_stage_, k2_);
    for (Eigen::Index i = 0; i < n; ++i) y_stage_[i] = y[i] + h * (a31 * k1_[i] + a32 * k2_[i]);
    f(t + c3 * h, y_stage_, k3_);
    for (Eigen::Index i = 0; i < n; ++i) y_stage_[i] = y[i] + h * (a41 * k1_[i] + a42 * k2_[i] + a43 * k3_[i]);
    f(t + c4 * h, y_stage_, k4_);
    for (Eigen::Index i = 0; i < n; ++i)
      y_stage_[i] = y[i] + h * (a51 * k1_[i] + a52 * k2_[i] + a53 * k3_[i] + a54 * k4_[i]);
    f(t + c5 * h, y_stage_, k5_);
    for (Eigen::Index i = 0; i < n; ++i)
      y_stage_[i] = y[i] + h * (a61 * k1_[i] + a62 * k2_[i] + a63 * k3_[i] + a64 * k4_[i] + a65 * k5_[i]);
    f(t + h, y_stage_, k6_);
    y_new = y;
    for (Eigen::Index i = 0; i < n; ++i)
      y_new[i] = y[i] + h * (a71 * k1_[i] + a73 * k3_[i] + a74 * k4_[i] + a75 * k5_[i] + a76 * k6_[i]);
    f(t + h, y_new, f_new);
    evals += 6;
    error_ = y;
    for (Eigen::Index i = 0; i < n; ++i)
      error_[i] = h * (e1 * k1_[i] + e3 * k3_[i] + e4 * k4_[i] + e5 * k5_[i] + e6 * k6_[i] + e7 * f_new[i]);
    return detail::error_norm(error_, y, y_new, o.rtol, o.atol);
  }

  // Called once a step is accepted, before dense() is used in it.
  void prepare_dense(const System&, double, const vector& y, double h, const vector& y_new, const vector& f_new,
                     std::size_t&) {
    using namespace dopri5_tableau;
    r1_ = y;
    r2_ = r3_ = r4_ = r5_ = y;  // (their size)
    for (Eigen::Index i = 0; i < y.size(); ++i) {
      const double ydiff = y_new[i] - y[i];
      r2_[i] = ydiff;
      r3_[i] = h * k1_[i] - ydiff;
      r4_[i] = ydiff - h * f_new[i] - r3_[i];
      r5_[i] = h * (d1 * k1_[i] + d3 * k3_[i] + d4 * k4_[i] + d5 * k5_[i] + d6 * k6_[i] + d7 * f_new[i]);
    }
  }

  void dense(double theta, vector& out) const {
    const double theta1 = 1.0 - theta;
    out = r1_;
    for (Eigen::Index i = 0; i < r1_.size(); ++i)
      out[i] = r1_[i] + theta * (r2_[i] + theta1 * (r3_[i] + theta * (r4_[i] + theta1 * r5_[i])));
  }

 private:
  vector k1_ = initial_vector<vector>(), k2_ = initial_vector<vector>(), k3_ = initial_vector<vector>(),
         k4_ = initial_vector<vector>(), k5_ = initial_vector<vector>(), k6_ = initial_vector<vector>(),
         y_stage_ = initial_vector<vector>(), error_ = initial_vector<vector>();
  vector r1_ = initial_vector<vector>(), r2_ = initial_vector<vector>(), r3_ = initial_vector<vector>(),
         r4_ = initial_vector<vector>(), r5_ = initial_vector<vector>();
};

// The 8(5,3) pair: 12 stages, error from the 5th- and 3rd-order embedded solutions, a
// 7th-order continuous extension from three more stages, computed only when asked for.
template <class System>
class dop853_stages {
 public:
  static constexpr int N = System::dimension;
  using vector = state_vector<System>;
  static constexpr int order = 8;
  static constexpr double beta = 0.0;
  static constexpr double expo = 1.0 / 8.0 - beta * 0.2;
  static constexpr double fac_min = 0.333, fac_max = 6.0, safety = 0.9;

  double attempt(const System& f, double t, const vector& y, const vector& f0, double h, vector& y_new, vector& f_new,
                 const integrator_options& o, std::size_t& evals) {
    k_[0] = f0;
    stages(f, t, y, h, std::index_sequence<1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11>());
    evals += 11;
    y_new = y;  // (its size, for a vector of run-time size)
    for (Eigen::Index i = 0; i < y.size(); ++i) {
      y_new[i] = y[i] + h * weighted_entry<detail::dop853_b>(i);
      error5_[i] = weighted_entry<detail::dop853_e5>(i);
      error3_[i] = weighted_entry<detail::dop853_er3>(i);
    }
    // Hairer's DOP853 error: |h| err5² / sqrt(n (err5² + 0.01 err3²)) in the scaled norm.
    const vector inverse_scale =
        (o.atol + o.rtol * y.cwiseAbs().cwiseMax(y_new.cwiseAbs()).array()).matrix().cwiseInverse();
    const double err5 = ordered_squares(error5_.cwiseProduct(inverse_scale));
    const double err3 = ordered_squares(error3_.cwiseProduct(inverse_scale));
    double deno = err5 + 0.01 * err3;
    if (deno <= 0.0) deno = 1.0;
    (void)f_new;
    return std::abs(h) * err5 / std::sqrt(deno * static_cast<double>(y.size()));
  }

  void prepare_dense(const System& f, double t, const vector& y, double h, const vector& y_new, const vector& f_new,
                     std::size_t& evals) {
    k_[12] = f_new;
    stages(f, t, y, h, std::index_sequence<13, 14, 15>());
    evals += 3;
    y_old_ = y;
    const vector delta = y_new - y;
    r_[0] = delta;
    r_[1] = h * k_[0] - delta;
    r_[2] = 2.0 * delta - h * (f_new + k_[0]);
    for (std::size_t r = 3; r < 7; ++r) r_[r] = delta;  // (their size)
    for (Eigen::Index i = 0; i < y.size(); ++i) {
      r_[3][i] = h * weighted_entry<detail::dop853_d<0>>(i);
      r_[4][i] = h * weighted_entry<detail::dop853_d<1>>(i);
      r_[5][i] = h * weighted_entry<detail::dop853_d<2>>(i);
      r_[6][i] = h * weighted_entry<detail::dop853_d<3>>(i);
    }
  }

  void dense(double theta, vector& out) const {
    const double theta1 = 1.0 - theta;
    out = r_[6];
    out *= theta;
    out += r_[5];
    out *= theta1;
    out += r_[4];
    out *= theta;
    out += r_[3];
    out *= theta1;
    out += r_[2];
    out *= theta;
    out += r_[1];
    out *= theta1;
    out += r_[0];
    out *= theta;
    out += y_old_;
  }

  // The DOP853 step needs f(t + h, y_new) only after acceptance.
  static constexpr bool evaluates_f_new = false;

  dop853_stages() {
    for (auto& k : k_) k.setZero();
    for (auto& r : r_) r.setZero();
  }

 private:
  // Stage S: f at t + c_S h and y + h sum_j a_Sj k_j; the stages in order, unrolled. The last
  // stage's term comes last, by itself: the rest of the sum is ready before that stage is.
  template <std::size_t S>
  void stage(const System& f, double t, const vector& y, double h) {
    using row = detail::dop853_row<S>;
    using nz = detail::nonzero_weights<row>;
    constexpr std::size_t last = nz::index[nz::count - 1];
    y_stage_ = y;  // (its size)
    for (Eigen::Index i = 0; i < y.size(); ++i) {
      if constexpr (nz::count == 1)
        y_stage_[i] = y[i] + (h * row::at(last)) * k_[last][i];
      else
        y_stage_[i] = (y[i] + h * weighted_entry<row>(i, std::make_index_sequence<nz::count - 1>())) +
                      (h * row::at(last)) * k_[last][i];
    }
    f(t + dop853_tableau::c[S] * h, y_stage_, k_[S]);
  }
  template <std::size_t... S>
  void stages(const System& f, double t, const vector& y, double h, std::index_sequence<S...>) {
    (stage<S>(f, t, y, h), ...);
  }

  // Entry i of sum_j W::at(j) k_j over the nonzero weights, known at compile time, added left to
  // right (as the Eigen expression of the sum did, entry by entry: the same bits).
  template <class W>
  double weighted_entry(Eigen::Index i) const {
    return weighted_entry<W>(i, std::make_index_sequence<detail::nonzero_weights<W>::count>());
  }
  template <class W, std::size_t... I>
  double weighted_entry(Eigen::Index i, std::index_sequence<I...>) const {
    using nz = detail::nonzero_weights<W>;
    return (... + (W::at(nz::index[I]) * k_[nz::index[I]][i]));
  }

  vector k_[16];
  vector y_stage_ = initial_vector<vector>(), error5_ = initial_vector<vector>(), error3_ = initial_vector<vector>(),
         y_old_ = initial_vector<vector>();
  vector r_[7];
};

// Integrates a System with one of the pairs above; step() advances by one accepted step.
template <class System, template <class> class Stages>
class integrator {
 public:
  static constexpr int N = System::dimension;
  using vector = state_vector<System>;
  using stages = Stages<System>;

  integrator(const System& system, const integrator_options& options) : f_(system), o_(options) {}

  // Starts at (t0, y0) towards t_end > t0.
  void start(double t0, const vector& y0, double t_end) {
    t_ = t_old_ = t0;
    t_end_ = t_end;
    y_ = y_old_ = y0;
    f_(t_, y_, f0_);
    ++stats_.evaluations;
    dense_ready_ = true;
    dense_constant_ = true;
    facold_ = 1e-4;
    last_rejected_ = false;
    h_ = o_.fixed_step > 0 ? o_.fixed_step : o_.initial_step > 0 ? o_.initial_step : initial_step();
    h_ = std::min(h_, o_.max_step);
  }

  // Starts again from (t0, y0) after a discontinuity (an event), trying `step` first (0: chosen
  // anew); the statistics go on accumulating.
  void restart(double t0, const vector& y0, double step) { restart(t0, y0, step, t_end_); }

  // The same towards a new end time.
  void restart(double t0, const vector& y0, double step, double t_end) {
    const double saved = o_.initial_step;
    o_.initial_step = o_.fixed_step > 0 ? 0 : std::min(step, t_end - t0);
    start(t0, y0, t_end);
    o_.initial_step = saved;
  }

  step_status step() {
    if (t_ >= t_end_) return step_status::finished;
    if (stats_.accepted + stats_.rejected >= o_.max_steps) return step_status::too_many_steps;
    if (!y_.allFinite() || !f0_.allFinite()) return step_status::non_finite;
    int non_finite_attempts = 0;
    while (true) {
      if (stats_.accepted + stats_.rejected >= o_.max_steps) return step_status::too_many_steps;
      double h = h_;
      bool last = false;
      // As in Hairer's codes: stretch the last step by up to 1% rather than leave a sliver.
      if (t_ + 1.01 * h >= t_end_) {
        h = t_end_ - t_;
        last = true;
      }
      if (0.1 * std::abs(h) <= std::abs(t_) * std::numeric_limits<double>::epsilon() || h <= 0.0)
        return step_status::step_size_underflow;
      const double err = stepper_.attempt(f_, t_, y_, f0_, h, y_new_, f_new_, o_, stats_.evaluations);
      if (!std::isfinite(err) || !y_new_.allFinite()) {
        // Shrink and retry: a step into a region where the right-hand side is undefined.
        ++stats_.rejected;
        if (++non_finite_attempts > 60 || o_.fixed_step > 0) return step_status::non_finite;
        h_ = 0.1 * h;
        last_rejected_ = true;
        continue;
      }
      const bool accept = o_.fixed_step > 0 || err <= 1.0;
      if (accept) {
        if (!stepper_evaluated_f_new()) {
          f_(t_ + h, y_new_, f_new_);
          ++stats_.evaluations;
        }
        ++stats_.accepted;
        t_old_ = t_;
        y_old_ = y_;
        h_used_ = h;
        t_ = last ? t_end_ : t_ + h;
        y_ = y_new_;
        f0_ = f_new_;
        dense_ready_ = false;
        dense_constant_ = false;
        if (o_.fixed_step > 0) {
          h_ = o_.fixed_step;
        } else {
          const double fac11 = step_factor(err);
          double fac = stages::beta == 0.0 ? fac11 : fac11 / std::pow(facold_, stages::beta);
          fac = std::clamp(fac / stages::safety, 1.0 / stages::fac_max, 1.0 / stages::fac_min);
          double h_new = h / fac;
          facold_ = std::max(err, 1e-4);
          if (last_rejected_) h_new = std::min(h_new, h);
          h_ = std::min(h_new, o_.max_step);
        }
        last_rejected_ = false;
        return step_status::accepted;
      }
      const double fac11 = step_factor(err);
      h_ = h / std::min(1.0 / stages::fac_min, fac11 / stages::safety);
      ++stats_.rejected;
      last_rejected_ = true;
    }
  }

  // err^expo, Hairer's step-size factor before the safety factor and limits: for DOP853's
  // 1/8 three square roots, a fraction of a call to pow.
  static double step_factor(double err) {
    if constexpr (stages::expo == 0.125) return std::sqrt(std::sqrt(std::sqrt(err)));
    return std::pow(err, stages::expo);
  }

  double t() const { return t_; }
  double t_previous() const { return t_old_; }
  const vector& y() const { return y_; }
  const vector& dydt() const { return f0_; }
  const integrator_stats& stats() const { return stats_; }
  double next_step_size() const { return h_; }

  // The continuous extension on [t_previous(), t()].
  void dense(double t, vector& out) {
    if (dense_constant_) {
      out = y_;
      return;
    }
    if (!dense_ready_) {
      stepper_.prepare_dense(f_, t_old_, y_old_, h_used_, y_, f0_, stats_.evaluations);
      dense_ready_ = true;
    }
    stepper_.dense((t - t_old_) / h_used_, out);
  }

 private:
  static constexpr bool stepper_evaluated_f_new() {
    if constexpr (std::is_same_v<stages, dop853_stages<System>>)
      return false;
    else
      return true;
  }

  double initial_step() {
    const vector scale = (o_.atol + o_.rtol * y_.cwiseAbs().array()).matrix();
    const double dnf = ordered_squares(f0_.cwiseQuotient(scale));
    const double dny = ordered_squares(y_.cwiseQuotient(scale));
    double h = (dnf <= 1e-10 || dny <= 1e-10) ? 1e-6 : std::sqrt(dny / dnf) * 0.01;
    h = std::min({h, o_.max_step, t_end_ - t_});
    const vector y1 = y_ + h * f0_;
    vector f1;
    f_(t_ + h, y1, f1);
    ++stats_.evaluations;
    const double der2 = std::sqrt(ordered_squares((f1 - f0_).cwiseQuotient(scale))) / h;
    const double der12 = std::max(std::abs(der2), std::sqrt(dnf));
    const double h1 = der12 <= 1e-15 ? std::max(1e-6, h * 1e-3) : std::pow(0.01 / der12, 1.0 / stages::order);
    return std::min({100.0 * h, h1, o_.max_step});
  }

  const System& f_;
  integrator_options o_;
  stages stepper_;
  double t_ = 0, t_old_ = 0, t_end_ = 0, h_ = 0, h_used_ = 0, facold_ = 1e-4;
  bool last_rejected_ = false, dense_ready_ = false, dense_constant_ = true;
  vector y_ = initial_vector<vector>(), y_old_ = initial_vector<vector>(), y_new_ = initial_vector<vector>(),
         f0_ = initial_vector<vector>(), f_new_ = initial_vector<vector>();
  integrator_stats stats_;
};

template <class System>
using dopri5 = integrator<System, dopri5_stages>;
template <class System>
using dop853 = integrator<System, dop853_stages>;

}  // namespace elgen::runtime
