// Benchmark 3 of the performance issue: the furze_pivot model (buffers at |theta1| = 0.5 with
// theta1_dot -> -r theta1_dot), t = 0..20, with elgen's simulate (events on the dense output,
// Zeno detection and sticking), Boost.Odeint's dense-output dopri5 with a hand-made event loop
// (a sign check at step ends, bisection on the dense output, as users write it), and SUNDIALS
// CVODE (Adams, functional iteration) with its root finding. The error is that of the first 8
// impact times against a reference computed here: RKF78 in long double at tolerance 1e-18 with
// the crossings located by bisection to long double precision, with steps short enough that no
// crossing falls between two step ends.
// Prints a Markdown table (standard output); the console report goes to standard error.
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <array>
#include <boost/numeric/odeint.hpp>
#include <boost/numeric/odeint/external/eigen/eigen.hpp>
#include <cmath>

#include "bench_support.hpp"
#include "elgen/runtime/detail/hybrid_run.hpp"  // simulate_inline: the sinks inlined, as measured before
#include "furze_pivot.hpp"
#include "reference.hpp"

namespace {

namespace odeint = boost::numeric::odeint;
using model = elgen::models::furze_pivot;
using system_t = elgen::runtime::lagrangian_system<model>;
using vec = system_t::vector;
constexpr double t_end = 20;
constexpr std::size_t compared = 8;        // impact times compared with the reference
constexpr std::size_t impact_cap = 20000;  // a loop without Zeno handling stops here
const double tolerances[] = {1e-8, 1e-10};

// Parameters in the model's order: g, m1, m2, l1, l2, theta_star, r.
double parameter(const char* name) {
  for (std::size_t i = 0; i < model::n_parameters; ++i)
    if (std::string(model::parameter_names[i]) == name) return model::default_parameters[i];
  std::abort();
}
const double theta_star = parameter("theta_star"), restitution = parameter("r");

vec initial_state() {
  vec y;
  for (int i = 0; i < 4; ++i) y[i] = model::default_state[static_cast<std::size_t>(i)];
  return y;
}

// ---- reference ---------------------------------------------------------------------------
using bench::lstate;
void rhs_long(const lstate& y, lstate& dy, long double) {
  static const bench::orthogonal_parameters p{parameter("g"), parameter("m1"), parameter("m2"), parameter("l1"),
                                              parameter("l2")};
  bench::orthogonal_rhs(p, y, dy);
}

// Which buffer a step from a to b crosses: lower (theta1 + theta* falls through 0), upper
// (theta1 - theta* rises through 0), or none.
template <class T>
int crossing(T a, T b) {
  const T ts = static_cast<T>(theta_star);
  if (a + ts > 0 && b + ts <= 0) return -1;
  if (a - ts < 0 && b - ts >= 0) return 1;
  return 0;
}

std::vector<long double> reference_impacts(long double tol = 1e-18L, long double max_step = 2e-5L) {
  const vec y0 = initial_state();
  lstate y{y0[0], y0[1], y0[2], y0[3]};
  long double t = 0, h = 1e-4L;
  auto stepper = odeint::make_controlled(tol, tol, odeint::runge_kutta_fehlberg78<lstate, long double>());
  odeint::runge_kutta_fehlberg78<lstate, long double> single;
  std::vector<long double> impacts;
  while (impacts.size() < compared && t < t_end) {
    // Steps of at most 2e-5: the sign check at step ends cannot miss a flight between two
    // impacts (the first 8 are more than 1e-3 apart).
    lstate next = y;
    long double t_next = t, h_try = std::min(h, max_step);
    while (stepper.try_step(rhs_long, next, t_next, h_try) == odeint::fail) {
    }
    const int side = crossing(y[0], next[0]);
    if (side == 0) {
      y = next, t = t_next, h = h_try;
      continue;
    }
    // Bisection on single RKF78 steps from (t, y): each is accurate to the tolerance.
    long double lo = 0, hi = t_next - t;
    for (int i = 0; i < 80; ++i) {
      const long double mid = (lo + hi) / 2;
      lstate z = y;
      single.do_step(rhs_long, z, t, mid);
      if (crossing(y[0], z[0]) == side)
        hi = mid;
      else
        lo = mid;
    }
    lstate z = y;
    single.do_step(rhs_long, z, t, hi);
    t += hi;
    z[0] = side * static_cast<long double>(theta_star);
    z[2] = -static_cast<long double>(restitution) * z[2];
    y = z;
    impacts.push_back(t);
  }
  return impacts;
}

const std::vector<long double>& reference() {
  static const std::vector<long double> r = reference_impacts();
  return r;
}

struct outcome {
  std::vector<double> impacts;  // impact times (every impact, up to the cap)
  std::size_t zeno = 0;         // Zeno points resolved (elgen only)
  double t_reached = 0;
  double evaluations = 0;
};

double impact_error(const outcome& o) {
  double e = 0;
  for (std::size_t i = 0; i < compared; ++i) {
    if (i >= o.impacts.size()) return std::numeric_limits<double>::infinity();
    e = std::max(e, std::fabs(static_cast<double>(o.impacts[i] - reference()[i])));
  }
  return e;
}

// ---- elgen ---------------------------------------------------------------------------------
outcome run_elgen(double tol) {
  const system_t s;
  elgen::runtime::run_options o;
  o.t_end = t_end;
  o.sample_dt = t_end;  // no trajectory rows to speak of: start and end
  o.integrator.rtol = o.integrator.atol = tol;
  outcome out;
  auto sink = [](double, const vec&, const system_t::controls&) {};
  auto log = [&](const elgen::runtime::event_record<model>& e) {
    if (e.label == "lower_buffer" || e.label == "upper_buffer")
      out.impacts.push_back(e.time);
    else if (e.label.rfind("zeno:", 0) == 0)
      ++out.zeno;
  };
  const auto r =
      o.integration == elgen::runtime::method::dopri5
          ? elgen::runtime::simulate_inline<model, elgen::runtime::dopri5_stages>(s, initial_state(), o, sink, log)
          : elgen::runtime::simulate_inline<model, elgen::runtime::dop853_stages>(s, initial_state(), o, sink, log);
  out.t_reached = r.t_stop;
  out.evaluations = static_cast<double>(r.stats.evaluations);
  return out;
}

// ---- Odeint with a hand-made event loop -----------------------------------------------------
using odeint_dopri5 = odeint::runge_kutta_dopri5<vec, double, vec, double, odeint::vector_space_algebra>;

outcome run_odeint(double tol) {
  const system_t s;
  std::size_t evaluations = 0;
  auto f = [&](const vec& y, vec& dy, double t) {
    ++evaluations;
    s(t, y, dy);
  };
  auto stepper = odeint::make_dense_output(tol, tol, odeint_dopri5());
  stepper.initialize(initial_state(), 0.0, 1e-3);
  outcome out;
  while (stepper.current_time() < t_end && out.impacts.size() < impact_cap) {
    const auto [t0, t1] = stepper.do_step(f);
    const int side = crossing(stepper.previous_state()[0], stepper.current_state()[0]);
    if (side == 0) continue;
    double lo = t0, hi = t1;
    vec x;
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (lo + hi);
      stepper.calc_state(mid, x);
      if (crossing(stepper.previous_state()[0], x[0]) == side)
        hi = mid;
      else
        lo = mid;
    }
    stepper.calc_state(hi, x);
    x[0] = side * theta_star;
    x[2] = -restitution * x[2];
    out.impacts.push_back(hi);
    stepper.initialize(x, hi, std::max(1e-12, stepper.current_time_step()));
  }
  out.t_reached = std::min(stepper.current_time(), t_end);
  out.evaluations = static_cast<double>(evaluations);
  return out;
}

// ---- CVODE ---------------------------------------------------------------------------------
struct cvode_data {
  system_t s;
  std::size_t evaluations = 0;
};

int cvode_rhs(realtype t, N_Vector y, N_Vector ydot, void* user) {
  auto* d = static_cast<cvode_data*>(user);
  ++d->evaluations;
  const Eigen::Map<const vec> in(N_VGetArrayPointer(y));
  vec out;
  d->s(t, in, out);
  Eigen::Map<vec>(N_VGetArrayPointer(ydot)) = out;
  return 0;
}

int cvode_roots(realtype, N_Vector y, realtype* g, void*) {
  const double theta1 = N_VGetArrayPointer(y)[0];
  g[0] = theta1 + theta_star;  // lower buffer, falling
  g[1] = theta1 - theta_star;  // upper buffer, rising
  return 0;
}

outcome run_cvode(double tol) {
  SUNContext ctx;
  SUNContext_Create(nullptr, &ctx);
  cvode_data data;
  N_Vector y = N_VNew_Serial(4, ctx);
  Eigen::Map<vec>(N_VGetArrayPointer(y)) = initial_state();
  void* mem = CVodeCreate(CV_ADAMS, ctx);
  CVodeInit(mem, cvode_rhs, 0.0, y);
  CVodeSStolerances(mem, tol, tol);
  CVodeSetUserData(mem, &data);
  CVodeSetMaxNumSteps(mem, 1000000);
  SUNNonlinearSolver nls = SUNNonlinSol_FixedPoint(y, 0, ctx);
  CVodeSetNonlinearSolver(mem, nls);
  CVodeRootInit(mem, 2, cvode_roots);
  int directions[2] = {-1, 1};
  CVodeSetRootDirection(mem, directions);
  outcome out;
  realtype t = 0;
  while (t < t_end && out.impacts.size() < impact_cap) {
    const int flag = CVode(mem, t_end, y, &t, CV_NORMAL);
    if (flag == CV_ROOT_RETURN) {
      int found[2] = {0, 0};
      CVodeGetRootInfo(mem, found);
      double* x = N_VGetArrayPointer(y);
      x[0] = found[0] ? -theta_star : theta_star;
      x[2] = -restitution * x[2];
      out.impacts.push_back(t);
      CVodeReInit(mem, t, y);
    } else if (flag < 0) {
      break;  // CVODE gave up (e.g. too much work near the accumulation point)
    }
  }
  out.t_reached = t;
  out.evaluations = static_cast<double>(data.evaluations);
  SUNNonlinSolFree(nls);
  CVodeFree(&mem);
  N_VDestroy(y);
  SUNContext_Free(&ctx);
  return out;
}

template <class Run>
void measure(benchmark::State& state, Run run) {
  const double tol = tolerances[state.range(0)];
  outcome last;
  for (auto _ : state) {
    last = run(tol);
    benchmark::DoNotOptimize(last.impacts.data());
  }
  state.counters["error"] = impact_error(last);
  state.counters["impacts"] = static_cast<double>(last.impacts.size());
  state.counters["zeno"] = static_cast<double>(last.zeno);
  state.counters["t_reached"] = last.t_reached;
  state.counters["evaluations"] = last.evaluations;
}

const char* names[] = {"elgen", "odeint_dopri5_bisection", "cvode_adams_roots"};
const char* titles[] = {"elgen (dense output, Zeno)", "Odeint dopri5 + sign check + bisection",
                        "CVODE Adams + root finding"};

}  // namespace

int main(int argc, char** argv) {
  auto add = [](const char* name, auto run) {
    benchmark::RegisterBenchmark(name, [run](benchmark::State& st) { measure(st, run); })
        ->DenseRange(0, 1)
        ->Unit(benchmark::kMillisecond)
        ->MinTime(0.2);
  };
  add(names[0], run_elgen);
  add(names[1], run_odeint);
  add(names[2], run_cvode);
  const auto r = bench::run_all(argc, argv, 5);
  std::vector<std::string> expected;
  for (const char* n : names)
    for (int k = 0; k < 2; ++k) expected.push_back(std::string(n) + "/" + std::to_string(k));
  if (!bench::complete(r, expected)) return 0;
  const std::vector<long double> looser = reference_impacts(1e-16L, 4e-5L);
  long double self = 0;
  for (std::size_t i = 0; i < compared; ++i) self = std::max(self, std::fabs(looser[i] - reference()[i]));
  std::printf("## 3. Events: furze_pivot, t = 0..20 (median of 5 runs)\n\n");
  std::printf(
      "Error: largest error of the first %zu impact times against RKF78 in long double at 1e-18 with "
      "bisection, which differs from the same at 1e-16 with steps of at most 4e-5 by %.1Le (first impact at t = "
      "%.15Lg). Runs without "
      "Zeno handling stop after %zu impacts.\n\n",
      compared, self, reference()[0], impact_cap);
  std::printf(
      "| rtol = atol | tool | time (ms) | ratio to elgen | impacts found | reached t | error of the first %zu impact "
      "times |\n"
      "|---|---|---|---|---|---|---|\n",
      compared);
  for (int k = 0; k < 2; ++k) {
    const double base = r.at(std::string(names[0]) + "/" + std::to_string(k)).time;
    for (int m = 0; m < 3; ++m) {
      const auto& x = r.at(std::string(names[m]) + "/" + std::to_string(k));
      std::string impacts = bench::fmt("%.0f", x.counters.at("impacts"));
      if (x.counters.at("zeno") > 0)
        impacts += bench::fmt(" + %.0f Zeno accumulations (sticking)", x.counters.at("zeno"));
      std::printf("| %.0e | %s | %.2f | %.2f | %s | %.6g | %.1e |\n", tolerances[k], titles[m], x.time, x.time / base,
                  impacts.c_str(), x.counters.at("t_reached"), x.counters.at("error"));
    }
  }
  // For benchmark 5 (scripts/bench): elgen's buffered run at 1e-10, in seconds.
  std::printf("\n<!-- elgen_buffered_run_seconds %.9g -->\n", r.at(std::string(names[0]) + "/1").time * 1e-3);
  return 0;
}
