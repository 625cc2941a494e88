#include "orbit_commands.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <optional>
#include <sstream>

#include "elgen/runtime/csv.hpp"
#include "streams.hpp"
#include "sweep.hpp"

namespace elsim {
namespace {

// Newton's tolerance follows the integration's (the residual cannot be smaller than its error).
elgen::runtime::orbit_options orbit_options_of(const orbit_command& c, const model_entry& model,
                                               const run_request& request) {
  elgen::runtime::orbit_options o;
  o.event = static_cast<std::size_t>(
      std::find_if(model.events.begin(), model.events.end(), [&](const event_info& e) { return e.name == c.event; }) -
      model.events.begin());
  o.returns = c.returns;
  o.period = c.period;
  o.t_limit = request.options.t_end - request.options.t_start;
  o.run = request.options;
  const auto& i = request.options.integrator;
  o.tolerance = std::max(1e-12, 100 * std::max(i.rtol, i.atol));
  return o;
}

// The seed's distance between section points i and i + K (time included for explicit time).
double return_distance(const std::vector<double>& rows, std::size_t stride, std::size_t n, std::size_t i, std::size_t K,
                       double period) {
  const double* a = rows.data() + i * stride;
  const double* b = rows.data() + (i + K) * stride;
  double scale = 1, gap = 0;
  for (std::size_t j = 1; j <= n; ++j) {
    scale = std::max(scale, std::abs(a[j]));
    gap = std::max(gap, std::abs(b[j] - a[j]));
  }
  double d = gap / scale;
  if (period > 0) d = std::max(d, std::abs(b[0] - a[0] - period) / period);
  return d;
}

// What to try when no orbit is found.
std::string advice(const orbit_command& c, const model_entry& model) {
  std::string a = "; try ";
  if (!c.returns_given) a += "--returns K (returns to the section per period), ";
  if (!model.autonomous) a += "another --period (a multiple of the forcing's), ";
  return a + "a start near the orbit (--initial, --t-start) or a longer --t-end";
}

// The start the command line gives, or the seed (its time, state, controls and K).
bool start_of(const orbit_command& c, const model_entry& model, const run_request& request, run_request& start,
              orbit_command& used, std::optional<orbit_seed>& seed) {
  start = request;
  used = c;
  if (!c.seeded) return true;
  seed = seed_orbit(c, model, request);
  if (!seed->ok) {
    elsim::standard_error() << "elsim: " << model.name << ": no start for the orbit through '" << c.event
                            << "': " << seed->problem << advice(c, model) << "\n";
    return false;
  }
  start.options.t_start = seed->t;
  start.state = seed->state;
  start.controls = seed->controls;
  used.returns = seed->returns;
  elsim::standard_error() << "elsim: " << model.name
                          << ": starting from the plain run's section point at t = " << number_text(seed->t) << " ("
                          << seed->returns << " return" << (seed->returns == 1 ? "" : "s") << " apart by "
                          << number_text(seed->distance) << ", of " << seed->points << " section points)"
                          << (seed->distance > 1e-3
                                  ? "; the run has not settled on a periodic motion there, Newton's method may "
                                    "need a better start"
                                  : "")
                          << "\n";
  return true;
}

std::string seed_json(const std::optional<orbit_seed>& seed) {
  if (!seed) return "";
  return ", \"seed\": {\"t\": " + number_text(seed->t) + ", \"returns\": " + std::to_string(seed->returns) +
         ", \"distance\": " + number_text(seed->distance) + ", \"section_points\": " + std::to_string(seed->points) +
         "}";
}

// An orbit's or a branch's start: the parameters, state, controls and time of `start`.
template <class Request>
void take_start(Request& q, const run_request& start) {
  q.parameters = start.parameters;
  q.state = start.state;
  q.controls = start.controls;
  q.t_start = start.options.t_start;
}

int one_orbit(const orbit_command& c, const model_entry& model, const run_request& request) {
  run_request start;
  orbit_command used;
  std::optional<orbit_seed> seed;
  if (!start_of(c, model, request, start, used, seed)) return 3;
  orbit_request o;
  take_start(o, start);
  o.options = orbit_options_of(used, model, start);
  const elgen::runtime::orbit_result r = model.orbit(o);
  if (!r.converged) {
    elsim::standard_error() << "elsim: " << model.name << ": no periodic orbit through '" << c.event
                            << "' found: " << r.message
                            << (c.seeded || r.message.find("try") == std::string::npos ? advice(used, model) : "")
                            << "\n";
    return 3;
  }
  std::string json = orbit_json(model, c.event, o.options.returns, r);
  json.insert(json.size() - 2, seed_json(seed));  // before "}\n"
  elsim::standard_output() << json;
  return 0;
}

struct range {
  std::size_t parameter = 0;  // into the parameters, or into the controls
  bool control = false;
  std::string name;
  double from = 0, to = 0;
};

// NAME=FROM:TO of a parameter; empty on success, else what is wrong.
std::string read_range(const std::string& text, const model_entry& model, range& r) {
  const auto eq = text.find('='), colon = text.find(':', eq == std::string::npos ? 0 : eq);
  if (eq == std::string::npos || colon == std::string::npos)
    return "--continue " + text + ": write NAME=FROM:TO (a parameter and its range)";
  const std::string name = text.substr(0, eq);
  r.name = name;
  const auto it = std::find(model.parameters.begin(), model.parameters.end(), name);
  const auto control = std::find(model.controls.begin(), model.controls.end(), name);
  if (it == model.parameters.end() && control == model.controls.end()) {
    std::string names;
    for (const auto& p : model.parameters) names += (names.empty() ? "" : ", ") + p;
    for (const auto& u : model.controls) names += (names.empty() ? "" : ", ") + u + " (a control)";
    return "--continue: '" + name + "' is not a parameter or a control of model '" + model.name +
           "' (parameters: " + (names.empty() ? "none" : names) + ")";
  }
  r.control = it == model.parameters.end();
  r.parameter = static_cast<std::size_t>(r.control ? control - model.controls.begin() : it - model.parameters.begin());
  if (!parse_number(text.substr(eq + 1, colon - eq - 1), r.from) || !parse_number(text.substr(colon + 1), r.to))
    return "--continue " + text + ": FROM and TO must be finite numbers";
  if (r.from == r.to) return "--continue " + text + ": FROM and TO are equal (the range is empty)";
  return "";
}

std::vector<std::string> branch_header(const model_entry& model, const std::string& name, std::size_t multipliers) {
  std::vector<std::string> h{name, "period", "returns"};
  if (!model.autonomous) h.emplace_back("t_section");
  for (const auto& q : model.coordinates) h.push_back(q);
  for (const auto& v : model.velocities) h.push_back(v);
  for (std::size_t k = 1; k <= multipliers; ++k) {
    h.push_back("mu" + std::to_string(k) + "_re");
    h.push_back("mu" + std::to_string(k) + "_im");
  }
  for (const char* s : {"stable", "stability", "label"}) h.emplace_back(s);
  return h;
}

void write_branch(elgen::runtime::csv_writer& csv, const model_entry& model, const elgen::runtime::branch_point& p) {
  std::vector<double> v{p.parameter, p.period, static_cast<double>(p.returns)};
  if (!model.autonomous) v.push_back(p.t_section);
  v.insert(v.end(), p.state.begin(), p.state.end());
  for (const auto& m : p.multipliers) {
    v.push_back(m.real());
    v.push_back(m.imag());
  }
  v.push_back(p.stable ? 1 : 0);
  csv.row(v.data(), v.size(), {p.stability, p.label});
}

// --section-points FILE: one row per return of each branch point (NAME, point, return, time,
// state), the points a bifurcation diagram draws (a doubled branch has two per value).
void write_section_points(const std::string& path, const model_entry& model, const std::string& name,
                          const std::vector<elgen::runtime::branch_point>& points) {
  elgen::runtime::csv_writer csv(path);
  std::vector<std::string> h{name, "point", "return", "time"};
  for (const auto& q : model.coordinates) h.push_back(q);
  for (const auto& v : model.velocities) h.push_back(v);
  h.emplace_back("stable");
  csv.header(h);
  for (std::size_t i = 0; i < points.size(); ++i)
    for (std::size_t k = 0; k < points[i].section_points.size(); ++k) {
      std::vector<double> v{points[i].parameter, static_cast<double>(i + 1), static_cast<double>(k + 1)};
      v.insert(v.end(), points[i].section_points[k].begin(), points[i].section_points[k].end());
      v.push_back(points[i].stable ? 1 : 0);
      csv.row(v.data(), v.size());
    }
  csv.flush();
}

std::string branch_json(const orbit_command& c, const model_entry& model, const range& r, const std::string& output,
                        const elgen::runtime::branch_result& b) {
  const std::string& name = r.name;
  std::ostringstream o;
  o << "{\"event\": " << json_text(c.event) << ", \"returns\": " << c.returns << ", \"parameter\": " << json_text(name)
    << ", \"from\": " << number_text(r.from) << ", \"to\": " << number_text(r.to)
    << ",\n \"branch\": {\"output\": " << json_text(output) << ", \"points\": " << b.points.size()
    << ", \"reached\": " << (b.reached ? "true" : "false") << ", \"switched\": " << (b.switched ? "true" : "false")
    << ", \"message\": " << json_text(b.message) << "},\n \"bifurcations\": [";
  bool first = true;
  for (const auto& p : b.points) {
    if (p.label.empty() || p.label == "end") continue;
    o << (first ? "\n  " : ",\n  ") << "{\"label\": " << json_text(p.label) << ", " << json_text(name) << ": "
      << number_text(p.parameter) << ", \"period\": " << number_text(p.period) << ", \"returns\": " << p.returns
      << ", \"t_section\": " << number_text(p.t_section) << ", \"state\": " << state_json(model, p.state)
      << ", \"multipliers\": " << multipliers_json(p.multipliers) << "}";
    first = false;
  }
  o << (first ? "" : "\n ") << "]}\n";
  return o.str();
}

int branch(const orbit_command& c, const model_entry& model, const run_request& request) {
  range r;
  if (const std::string problem = read_range(c.continued, model, r); !problem.empty()) {
    elsim::standard_error() << "elsim: " << problem << "\n";
    return 2;
  }
  if (c.output.empty() || c.output == "-") {
    elsim::standard_error()
        << "elsim: --continue writes the branch to a file: give it with --output FILE (standard output has "
           "the JSON summary)\n";
    return 2;
  }
  if (c.period_exponent != 0 && !(r.from / r.to > 0)) {
    elsim::standard_error() << "elsim: --period-scales: the period scales with " << r.name
                            << ", whose range must not reach 0\n";
    return 2;
  }
  if (c.section_points == "-" || (!c.section_points.empty() && c.section_points == c.output)) {
    elsim::standard_error() << "elsim: --section-points names a file of its own (not '-', not the --output file)\n";
    return 2;
  }
  if (c.step < 0 || c.step > 1) {
    elsim::standard_error() << "elsim: --step is the first step in units of the range: a number in (0, 1]\n";
    return 2;
  }
  run_request at_from = request, start;
  (r.control ? at_from.controls : at_from.parameters)[r.parameter] = r.from;
  orbit_command used;
  std::optional<orbit_seed> seed;
  if (!start_of(c, model, at_from, start, used, seed)) return 3;
  branch_request q;
  take_start(q, start);
  q.options.orbit = orbit_options_of(used, model, start);
  q.options.parameter = r.parameter;
  q.options.control = r.control;
  q.options.from = r.from;
  q.options.to = r.to;
  if (c.step > 0) q.options.step = c.step;
  q.options.switch_at_doubling = c.switch_at_doubling;
  q.options.period_exponent = c.period_exponent;
  const elgen::runtime::branch_result b = model.branch(q);
  if (!b.started) {
    elsim::standard_error() << "elsim: " << model.name << ": no branch: " << b.message << advice(used, model) << "\n";
    return 3;
  }
  elgen::runtime::csv_writer csv(c.output);
  csv.header(branch_header(model, r.name, b.points.front().multipliers.size()));
  for (const auto& p : b.points) write_branch(csv, model, p);
  csv.flush();
  if (!c.section_points.empty()) write_section_points(c.section_points, model, r.name, b.points);
  std::string json = branch_json(used, model, r, c.output, b);
  json.insert(json.size() - 2, seed_json(seed));
  elsim::standard_output() << json;
  if (!b.reached) {
    elsim::standard_error() << "elsim: " << model.name << ": " << b.message << " (the branch up to there is in "
                            << c.output << ")\n";
    return 3;
  }
  return 0;
}

// A found orbit as a row of the branch's CSV (its parameter `value`).
elgen::runtime::branch_point as_point(const elgen::runtime::orbit_result& r, double value, std::size_t returns) {
  elgen::runtime::branch_point p;
  p.parameter = value;
  p.state = r.state;
  p.t_section = r.t_section;
  p.period = r.period;
  p.returns = returns;
  p.multipliers = r.multipliers;
  p.stability = r.stability;
  p.stable = r.stable;
  return p;
}

// --periodic-orbit EVENT --sweep NAME=FROM:TO:COUNT: the orbit at each value in turn, each
// started from the last one found (the first from --initial or the seed); a value without one is
// a row of NaN labelled not_found, and the next starts from the last orbit found.
int orbit_sweep(const orbit_command& c, const model_entry& model, const run_request& request) {
  sweep_axis axis;
  try {
    axis = parse_sweep(c.sweep, model);
  } catch (const std::invalid_argument& e) {
    elsim::standard_error() << "elsim: --sweep " << c.sweep << ": " << e.what() << "\n";
    return 2;
  }
  if (!axis.parameter) {
    elsim::standard_error() << "elsim: --sweep with --periodic-orbit sweeps a parameter; '" << axis.name
                            << "' is an initial value\n";
    return 2;
  }
  if (c.output.empty() || c.output == "-") {
    elsim::standard_error()
        << "elsim: --sweep with --periodic-orbit writes its rows to a file: give it with --output FILE\n";
    return 2;
  }
  if (c.period_exponent != 0 && !(axis.from / axis.to > 0)) {
    elsim::standard_error() << "elsim: --period-scales: the period scales with " << axis.name
                            << ", whose range must not reach 0\n";
    return 2;
  }
  run_request at_first = request, start;
  at_first.parameters[axis.index] = axis.value(0);
  orbit_command used;
  std::optional<orbit_seed> seed;
  if (!start_of(c, model, at_first, start, used, seed)) return 3;
  elgen::runtime::csv_writer csv(c.output);
  const std::size_t n_multipliers = model.default_state.size() + (model.autonomous ? 0 : 1) - 1;
  csv.header(branch_header(model, axis.name, n_multipliers));
  std::size_t found = 0;
  std::string first_problem;
  for (std::size_t i = 0; i < axis.count; ++i) {
    orbit_request o;
    take_start(o, start);
    o.parameters[axis.index] = axis.value(i);
    o.options = orbit_options_of(used, model, start);
    if (c.period_exponent != 0) o.options.period *= std::pow(axis.value(i) / axis.value(0), c.period_exponent);
    const elgen::runtime::orbit_result r = model.orbit(o);
    if (!r.converged) {
      if (first_problem.empty()) first_problem = number_text(axis.value(i)) + ": " + r.message;
      elgen::runtime::branch_point none;
      none.parameter = axis.value(i);
      none.period = none.t_section = std::numeric_limits<double>::quiet_NaN();
      none.returns = used.returns;
      none.state.assign(model.default_state.size(), none.period);
      none.multipliers.assign(n_multipliers, {none.period, none.period});
      none.stability = "none";
      none.label = "not_found";
      write_branch(csv, model, none);
      continue;
    }
    ++found;
    write_branch(csv, model, as_point(r, axis.value(i), used.returns));
    start.parameters = o.parameters;  // the next from this orbit
    start.state = r.state;
    start.options.t_start = r.t_section;
  }
  csv.flush();
  elsim::standard_output() << "{\"event\": " << json_text(c.event) << ", \"returns\": " << used.returns
                           << ", \"parameter\": " << json_text(axis.name) << ", \"from\": " << number_text(axis.from)
                           << ", \"to\": " << number_text(axis.to) << ", \"count\": " << axis.count
                           << ", \"found\": " << found << ", \"output\": " << json_text(c.output) << seed_json(seed)
                           << "}\n";
  if (found < axis.count) {
    elsim::standard_error() << "elsim: " << model.name << ": no orbit at " << axis.count - found << " of " << axis.count
                            << " values (the first at " << axis.name << " = " << first_problem
                            << "); their rows are not_found\n";
    return 3;
  }
  return 0;
}

}  // namespace

orbit_seed seed_orbit(const orbit_command& c, const model_entry& model, const run_request& request) {
  orbit_seed seed;
  run_request r = request;
  r.poincare = c.event;
  r.events.clear();
  r.sensitivity = false;
  r.progress = nullptr;
  std::vector<double> rows;
  std::vector<std::string> columns;
  r.capture = &rows;
  r.capture_columns = &columns;
  const run_summary summary = model.run(r);
  const std::size_t stride = columns.size(), n = model.default_state.size();
  seed.points = stride ? rows.size() / stride : 0;
  // The first half of the section points is the transient; K up to 4 as the rest allows.
  const std::size_t settled = seed.points / 2, K_min = c.returns_given ? c.returns : 1;
  const std::size_t K_max = c.returns_given ? c.returns : std::min<std::size_t>(4, seed.points - settled - 1);
  if (seed.points < 3 || seed.points < settled + K_min + 1) {
    std::ostringstream m;
    m << "the plain run from the initial state passed the section " << seed.points << " time"
      << (seed.points == 1 ? "" : "s") << " up to t = " << number_text(summary.result.t_stop)
      << (summary.result.message.empty() ? "" : " (" + summary.result.message + ")")
      << ", too few for a settled return (the last half of them, " << K_min << " return" << (K_min == 1 ? "" : "s")
      << " apart)";
    seed.problem = m.str();
    return seed;
  }
  // The best return for each K, then the smallest K within 10 times the best of all (a period-1
  // orbit is also a period-2 one).
  std::vector<double> best(K_max + 1, std::numeric_limits<double>::infinity());
  std::vector<std::size_t> where(K_max + 1, 0);
  for (std::size_t K = K_min; K <= K_max; ++K)
    for (std::size_t i = settled; i + K < seed.points; ++i) {
      const double d = return_distance(rows, stride, n, i, K, model.autonomous ? 0.0 : c.period);
      if (d < best[K]) best[K] = d, where[K] = i;
    }
  const double lowest = *std::min_element(best.begin(), best.end());
  std::size_t K = K_min;
  while (best[K] > 10 * lowest + 1e-12) ++K;
  const double* row = rows.data() + where[K] * stride;
  seed.ok = std::isfinite(best[K]);
  seed.t = row[0];
  seed.state.assign(row + 1, row + 1 + n);
  seed.controls.assign(row + 1 + n, row + 1 + n + model.default_controls.size());
  seed.returns = K;
  seed.distance = best[K];
  if (!seed.ok) seed.problem = "the section points are not finite";
  return seed;
}

int run_orbit_command(const orbit_command& c, const model_entry& model, const run_request& request) {
  try {
    if (!c.sweep.empty()) return orbit_sweep(c, model, request);
    return c.continued.empty() ? one_orbit(c, model, request) : branch(c, model, request);
  } catch (const std::exception& e) {
    elsim::standard_error() << "elsim: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace elsim
