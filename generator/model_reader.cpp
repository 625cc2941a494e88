#include "model_reader.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <tuple>
#include <vector>

#include "expression.hpp"
#include "model_error.hpp"

namespace elgen::reading {
namespace {

bool has_non_real_number(const GiNaC::ex& e) {
  if (GiNaC::is_a<GiNaC::numeric>(e)) return !GiNaC::ex_to<GiNaC::numeric>(e).is_real();
  for (std::size_t i = 0; i < e.nops(); ++i)
    if (has_non_real_number(e.op(i))) return true;
  return false;
}

}  // namespace

std::optional<double> at_defaults(const model& m, const GiNaC::ex& e) {
  GiNaC::exmap at;
  for (const auto& p : m.parameters) at[p.symbol] = GiNaC::numeric(p.value);
  const GiNaC::ex v = GiNaC::evalf(e.subs(at));
  if (!GiNaC::is_a<GiNaC::numeric>(v) || !GiNaC::ex_to<GiNaC::numeric>(v).is_real()) return std::nullopt;
  return GiNaC::ex_to<GiNaC::numeric>(v).to_double();
}

bool is_builtin_column(const std::string& name) {
  return name == "time" || name == "energy" || name == "contact_force";
}

bool accepts(const std::string& section, const std::string& key) {
  const auto& keys = keys_of(section);
  return std::find(keys.begin(), keys.end(), key) != keys.end();
}

// " (did you mean 'initial'?)" for a key near one of `expected` (case aside, or a typo or two).
std::string key_suggestion(const std::string& key, const std::vector<std::string>& expected) {
  const auto lower = [](std::string w) {
    for (char& c : w) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return w;
  };
  std::string nearest;
  for (const auto& k : expected)
    if (nearest.empty() && lower(k) == lower(key)) nearest = k;
  if (nearest.empty() && key.size() > 1) nearest = nearest_name(key, expected, key.size() <= 4 ? 1 : 2);
  return nearest.empty() ? "" : " (did you mean '" + nearest + "'?)";
}

// The rule broken by an unknown key: the nearest expected key, then every expected key.
std::string unknown_key(const std::string& key, const std::vector<std::string>& expected, const std::string& where) {
  std::string list;
  for (std::size_t i = 0; i < expected.size(); ++i)
    list += (i == 0 ? "" : i + 1 == expected.size() ? " and " : ", ") + ("'" + expected[i] + "'");
  return "unknown key '" + key + "'" + where + key_suggestion(key, expected) + "; expected " + list;
}

void section_reader::fail(int line, const std::string& item, const std::string& rule) const {
  throw model_error(file_, line, item, rule);
}

std::string section_reader::string_at(const toml_value& table, const std::string& key, const std::string& item,
                                      bool required) {
  if (!table.contains(key)) {
    if (required) fail(line_of(table), item, "is required");
    return {};
  }
  const toml_value& v = table.at(key);
  if (!v.is_string()) fail(line_of(v), item, "must be a string, not " + type_name(v));
  return v.as_string();
}

double section_reader::number(const toml_value& v, const std::string& item, const std::string& what) {
  if (v.is_integer()) {
    // toml11 clamps integers beyond 64 bits (99999999999999999999 reads as 2^63 - 1).
    const std::string written = literal_text(v);
    const bool decimal = !written.empty() && written.find_first_not_of("+-0123456789") == std::string::npos;
    if (decimal && exact_decimal(written) != GiNaC::numeric(std::to_string(v.as_integer()).c_str()))
      fail(line_of(v), item, what + " " + written + " is beyond a 64-bit integer; write it as a decimal (1e20)");
    return static_cast<double>(v.as_integer());
  }
  if (v.is_floating()) {
    if (!std::isfinite(v.as_floating())) fail(line_of(v), item, what + " " + value_text(v) + " is not a finite number");
    // toml11 clamps what double precision cannot hold (1e400 reads as 1.8e308, 1e-400 as 0).
    if (const std::string written = literal_text(v); !written.empty()) {
      try {
        exact_decimal(written);
      } catch (const expression_error&) {
        fail(line_of(v), item, what + " " + written + " is out of the range of double precision");
      }
    }
    return v.as_floating();
  }
  if (v.is_string()) {
    // A constant expression such as "Pi/4" is a number too.
    GiNaC::symtab constants;
    constants["Pi"] = GiNaC::Pi;
    try {
      return to_double(parse_expression(v.as_string(), constants));
    } catch (const expression_error& e) {
      // A value that names something is not a constant; one that is out of range, divides
      // by zero or is complex says so.
      const std::string why = e.what();
      if (why.rfind("unknown symbol", 0) != 0)
        fail(line_of(v), item,
             why == "is not a real number" ? what + " " + value_text(v) + " is not a real number" : what + ": " + why);
    }
  }
  fail(line_of(v), item,
       "non-numeric " + what + " " + value_text(v) + ": write a number or a constant expression such as \"Pi/4\"");
}

std::string section_reader::value_text(const toml_value& v) {
  if (v.is_string()) return "\"" + v.as_string() + "\"";
  // One line: arrays and tables print over several lines.
  std::string out;
  for (char c : v.text()) {
    if (c == '\n') {
      if (!out.empty() && out.back() != ' ' && out.back() != '[' && out.back() != '{') out += ' ';
      continue;
    }
    out += c;
  }
  while (!out.empty() && (out.back() == ' ' || out.back() == ',')) out.pop_back();
  // toml11 leaves a trailing comma before a closing bracket: "[1, 2, ]".
  for (const std::string tail : {", ]", ", }"}) {
    std::size_t pos;
    while ((pos = out.find(tail)) != std::string::npos) out.erase(pos, 2);
  }
  return out;
}

// Parses an expression of the model; `allow_velocities` is false for positions.
GiNaC::ex section_reader::expression(const toml_value& v, const std::string& item, bool allow_velocities) {
  if (!v.is_string() && !v.is_integer() && !v.is_floating())
    fail(line_of(v), item, "must be an expression in a string, not " + type_name(v));
  const std::string text = v.is_string() ? v.as_string() : value_text(v);
  GiNaC::ex e;
  try {
    e = parse_expression(text, m_.table);
  } catch (const expression_error& err) {
    std::string rule = err.what();
    for (const auto& c : m_.coordinates)
      if (rule.find("'" + c.name + "_ddot'") != std::string::npos)
        rule += " (accelerations may not appear in a model's expressions)";
    fail(line_of(v), item, rule);
  }
  if (has_non_real_number(e))
    fail(line_of(v), item,
         "contains a complex number (I, sqrt of a negative number, log of one): the model's "
         "quantities are real");
  if (!allow_velocities) {
    for (const auto& c : m_.coordinates)
      if (e.has(c.q_dot)) fail(line_of(v), item, "a position may not depend on the velocity '" + c.name + "_dot'");
    for (const auto& c : m_.controls)
      if (e.has(c.u_dot)) fail(line_of(v), item, "a position may not depend on the velocity '" + c.name + "_dot'");
  }
  return e;
}

// A coordinate, a velocity or a control: what an experiment or an assumption may set.
bool section_reader::is_state_variable(const std::string& c) const {
  for (const auto& q : m_.coordinates)
    if (c == q.name || c == q.name + "_dot") return true;
  for (const auto& u : m_.controls)
    if (c == u.name) return true;
  return false;
}

std::string section_reader::declared_kind(const std::string& name) const {
  for (const auto& p : m_.parameters)
    if (p.name == name) return "parameter";
  for (const auto& c : m_.coordinates)
    if (c.name == name) return "coordinate";
  for (const auto& c : m_.controls)
    if (c.name == name) return "control";
  for (const auto& o : m_.outputs)
    if (o.name == name) return "output";
  return "";
}

}  // namespace elgen::reading

namespace elgen {
namespace {

// Every top-level key is known.
void check_top_level(const std::string& file, const toml_node& root) {
  const auto& known = keys_of("top level");
  for (const auto& [key, value] : root.as_table()) {
    if (!reading::accepts("top level", key))
      throw model_error(file, line_of(*value), "'" + key + "'",
                        "unknown top-level key" + reading::key_suggestion(key, known) +
                            "; expected one of name, title, description, [parameters], "
                            "[coordinates], [controls], [lagrangian], [[body]], [[point]], [forces], [outputs], "
                            "[[event]], [[constraint]], [[expect]], [[experiment]]");
  }
}

model read(const std::string& text, const std::string& file) {
  const toml_document document(text, file);
  const toml_node& root = document.root();
  if (!root.is_table() || root.as_table().empty())
    throw model_error(file, 1, "model file",
                      "the file is empty: a model needs at least 'name', [coordinates] and a "
                      "Lagrangian");
  model m;
  m.file = file;
  m.table["t"] = m.t;
  m.table["Pi"] = GiNaC::Pi;
  check_top_level(file, root);
  reading::read_mechanics(file, m, root);
  reading::read_events(file, m, root);
  reading::read_constraints(file, m, root);
  reading::read_expectations(file, m, root);
  reading::read_experiments(file, m, root);
  return m;
}

}  // namespace

model parse_model(const std::string& text, const std::string& file) { return read(text, file); }

}  // namespace elgen
