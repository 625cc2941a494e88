#include "model.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "model_error.hpp"
#include "names.hpp"

namespace elgen {

bool is_reserved_name(const std::string& name) { return !reserved_name_reason(name).empty(); }

bool is_identifier(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  return std::all_of(s.begin(), s.end(),
                     [](char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_'; });
}

const std::vector<std::pair<std::string, std::vector<std::string>>>& model_file_keys() {
  static const std::vector<std::pair<std::string, std::vector<std::string>>> keys = {
      {"top level",
       {"name", "title", "description", "parameters", "coordinates", "controls", "lagrangian", "body", "point",
        "forces", "outputs", "event", "constraint", "expect", "experiment"}},
      {"parameter", {"value", "unit"}},
      {"coordinate", {"initial", "velocity", "unit"}},
      {"control", {"initial", "unit"}},
      {"lagrangian", {"L", "T", "V", "gravity"}},
      {"body", {"name", "mass", "position"}},
      {"point", {"name", "position", "from"}},
      {"forces", {"dissipation"}},  // and one key per coordinate
      {"event", {"name", "when", "direction", "if", "reset", "set", "impact", "terminal", "move"}},
      {"impact", {"restitution"}},
      {"constraint", {"name", "relax", "unilateral", "restitution", "lagrangian"}},
      {"move", {"duration"}},
      {"expect", {"what", "value", "source", "expected", "where", "given", "note", "about", "order"}},
      {"experiment",
       {"name",   "title",   "parameters", "initial",  "t_end",       "sample_dt",    "rtol",           "atol",
        "method", "plots",   "sweep",      "poincare", "transient",   "slack",        "periodic_orbit", "continue",
        "period", "returns", "step",       "switch",   "brute_force", "period_scales"}},
      {"plot", {"x", "y", "title"}},
  };
  return keys;
}

const std::vector<std::string>& keys_of(const std::string& section) {
  for (const auto& [name, keys] : model_file_keys())
    if (name == section) return keys;
  throw std::logic_error("no key section '" + section + "'");
}

std::string read_model_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw model_error(path, 0, "", "cannot open the model file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw model_error(path, 0, "", "cannot read the model file");
  return text.str();
}

model read_model(const std::string& path) { return parse_model(read_model_file(path), path); }

GiNaC::exmap initial_point(const model& m) {
  GiNaC::exmap point;
  for (const auto& p : m.parameters) point[p.symbol] = GiNaC::numeric(p.value);
  for (const auto& c : m.coordinates) {
    point[c.q] = GiNaC::numeric(c.initial);
    point[c.q_dot] = GiNaC::numeric(c.velocity);
  }
  for (const auto& c : m.controls) {
    point[c.u] = GiNaC::numeric(c.initial);
    point[c.u_dot] = 0;
  }
  point[m.t] = 0;
  return point;
}

}  // namespace elgen
