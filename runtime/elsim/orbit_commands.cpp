#include "orbit_commands.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>

#include "elgen/runtime/csv.hpp"

namespace elsim {
namespace {

// Newton's tolerance follows the integration's (the residual cannot be smaller than its error).
elgen::runtime::orbit_options orbit_options_of(const orbit_command& c, const model_entry& model,
                                               const run_request& request) {
  elgen::runtime::orbit_options o;
  o.event = static_cast<std::size_t>(std::find_if(model.events.begin(), model.events.end(),
                                                  [&](const event_info& e) { return e.name == c.event; }) -
                                     model.events.begin());
  o.returns = c.returns;
  o.period = c.period;
  o.t_limit = request.options.t_end - request.options.t_start;
  o.run = request.options;
  const auto& i = request.options.integrator;
  o.tolerance = std::max(1e-12, 100 * std::max(i.rtol, i.atol));
  return o;
}

int one_orbit(const orbit_command& c, const model_entry& model, const run_request& request) {
  orbit_request o;
  o.parameters = request.parameters;
  o.state = request.state;
  o.controls = request.controls;
  o.t_start = request.options.t_start;
  o.options = orbit_options_of(c, model, request);
  const elgen::runtime::orbit_result r = model.orbit(o);
  if (!r.converged) {
    std::cerr << "elsim: " << model.name << ": no periodic orbit through '" << c.event << "' found: " << r.message
              << "\n";
    return 3;
  }
  std::cout << orbit_json(model, c.event, o.options.returns, r);
  return 0;
}

struct range {
  std::size_t parameter = 0;
  double from = 0, to = 0;
};

bool read_number(const std::string& text, double& v) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  v = std::strtod(text.c_str(), &end);
  return end && *end == '\0' && errno == 0 && std::isfinite(v);
}

// NAME=FROM:TO of a parameter; empty on success, else what is wrong.
std::string read_range(const std::string& text, const model_entry& model, range& r) {
  const auto eq = text.find('='), colon = text.find(':', eq == std::string::npos ? 0 : eq);
  if (eq == std::string::npos || colon == std::string::npos)
    return "--continue " + text + ": write NAME=FROM:TO (a parameter and its range)";
  const std::string name = text.substr(0, eq);
  const auto it = std::find(model.parameters.begin(), model.parameters.end(), name);
  if (it == model.parameters.end()) {
    std::string names;
    for (const auto& p : model.parameters) names += (names.empty() ? "" : ", ") + p;
    return "--continue: '" + name + "' is not a parameter of model '" + model.name +
           "' (parameters: " + (names.empty() ? "none" : names) + ")";
  }
  r.parameter = static_cast<std::size_t>(it - model.parameters.begin());
  if (!read_number(text.substr(eq + 1, colon - eq - 1), r.from) || !read_number(text.substr(colon + 1), r.to))
    return "--continue " + text + ": FROM and TO must be finite numbers";
  if (r.from == r.to) return "--continue " + text + ": FROM and TO are equal (the range is empty)";
  return "";
}

std::vector<std::string> branch_header(const model_entry& model, const std::string& name, std::size_t multipliers) {
  std::vector<std::string> h{name, "period"};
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
  std::vector<double> v{p.parameter, p.period};
  if (!model.autonomous) v.push_back(p.t_section);
  v.insert(v.end(), p.state.begin(), p.state.end());
  for (const auto& m : p.multipliers) {
    v.push_back(m.real());
    v.push_back(m.imag());
  }
  v.push_back(p.stable ? 1 : 0);
  csv.row(v.data(), v.size(), {p.stability, p.label});
}

std::string branch_json(const orbit_command& c, const model_entry& model, const range& r, const std::string& output,
                        const elgen::runtime::branch_result& b) {
  const std::string& name = model.parameters[r.parameter];
  std::ostringstream o;
  o << "{\"event\": " << json_text(c.event) << ", \"returns\": " << c.returns << ", \"parameter\": " << json_text(name)
    << ", \"from\": " << number_text(r.from) << ", \"to\": " << number_text(r.to) << ",\n \"branch\": {\"output\": "
    << json_text(output) << ", \"points\": " << b.points.size() << ", \"reached\": " << (b.reached ? "true" : "false")
    << ", \"message\": " << json_text(b.message) << "},\n \"bifurcations\": [";
  bool first = true;
  for (const auto& p : b.points) {
    if (p.label.empty() || p.label == "end") continue;
    o << (first ? "\n  " : ",\n  ") << "{\"label\": " << json_text(p.label) << ", " << json_text(name) << ": "
      << number_text(p.parameter) << ", \"period\": " << number_text(p.period)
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
    std::cerr << "elsim: " << problem << "\n";
    return 2;
  }
  if (c.output.empty() || c.output == "-") {
    std::cerr << "elsim: --continue writes the branch to a file: give it with --output FILE (standard output has "
                 "the JSON summary)\n";
    return 2;
  }
  if (c.step < 0 || c.step > 1) {
    std::cerr << "elsim: --step is the first step in units of the range: a number in (0, 1]\n";
    return 2;
  }
  branch_request q;
  q.parameters = request.parameters;
  q.parameters[r.parameter] = r.from;
  q.state = request.state;
  q.controls = request.controls;
  q.t_start = request.options.t_start;
  q.options.orbit = orbit_options_of(c, model, request);
  q.options.parameter = r.parameter;
  q.options.from = r.from;
  q.options.to = r.to;
  if (c.step > 0) q.options.step = c.step;
  const elgen::runtime::branch_result b = model.branch(q);
  if (!b.started) {
    std::cerr << "elsim: " << model.name << ": no branch: " << b.message << "\n";
    return 3;
  }
  elgen::runtime::csv_writer csv(c.output);
  csv.header(branch_header(model, model.parameters[r.parameter], b.points.front().multipliers.size()));
  for (const auto& p : b.points) write_branch(csv, model, p);
  csv.flush();
  std::cout << branch_json(c, model, r, c.output, b);
  if (!b.reached) {
    std::cerr << "elsim: " << model.name << ": " << b.message << " (the branch up to there is in " << c.output
              << ")\n";
    return 3;
  }
  return 0;
}

}  // namespace

int run_orbit_command(const orbit_command& c, const model_entry& model, const run_request& request) {
  try {
    return c.continued.empty() ? one_orbit(c, model, request) : branch(c, model, request);
  } catch (const std::exception& e) {
    std::cerr << "elsim: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace elsim
