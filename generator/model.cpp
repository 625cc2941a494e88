#include "model.hpp"

#include "names.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <tuple>
#include <vector>
#include <toml.hpp>

#include "expression.hpp"
#include "model_error.hpp"
#include "polynomial.hpp"

namespace elgen {
namespace {

using toml_value = toml::value;

// Where a value starts in its file. toml11 counts the newlines before a value every time its
// location is asked for (linear in the offset), which made reading a file with thousands of
// entries quadratic; this keeps one index of the newlines of the file being read.
struct value_position {
  std::size_t offset = 0;
  int line = 0;
};

value_position position_of(const toml_value& v) {
  thread_local std::shared_ptr<const std::vector<char>> source;  // held: its address stays ours
  thread_local std::vector<std::size_t> newlines;
  const auto* reg = dynamic_cast<const toml::detail::region*>(toml::detail::get_region(v));
  if (!reg || !reg->source()) {
    const auto loc = v.location();
    return {static_cast<std::size_t>(loc.line()) << 20 | loc.column(), static_cast<int>(loc.line())};
  }
  if (reg->source() != source) {
    source = reg->source();
    newlines.clear();
    for (std::size_t i = 0; i < source->size(); ++i)
      if ((*source)[i] == '\n') newlines.push_back(i);
  }
  const auto offset = static_cast<std::size_t>(reg->first() - source->cbegin());
  const auto before = std::lower_bound(newlines.begin(), newlines.end(), offset) - newlines.begin();
  return {offset, static_cast<int>(before) + 1};
}

// A value as written in the file ("1e400"), without TOML's digit separators; empty when toml11
// keeps no source for it.
std::string literal_text(const toml_value& v) {
  const auto* reg = toml::detail::get_region(v);
  if (!reg) return "";
  std::string out;
  for (char c : reg->str())
    if (c != '_') out += c;
  return out;
}

int line_of(const toml_value& v) { return position_of(v).line; }

// The entries of a table in the order they are written in the file (toml11 keeps tables
// unordered; the order of coordinates is part of the model).
std::vector<std::pair<std::string, const toml_value*>> in_file_order(const toml_value& table) {
  std::vector<std::tuple<std::size_t, std::string, const toml_value*>> entries;
  for (const auto& [key, value] : table.as_table()) entries.emplace_back(position_of(value).offset, key, &value);
  std::sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) {
    if (std::get<0>(a) != std::get<0>(b)) return std::get<0>(a) < std::get<0>(b);
    return std::get<1>(a) < std::get<1>(b);
  });
  std::vector<std::pair<std::string, const toml_value*>> ordered;
  ordered.reserve(entries.size());
  for (auto& [offset, key, value] : entries) ordered.emplace_back(std::move(key), value);
  return ordered;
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
std::string unknown_key(const std::string& key, const std::vector<std::string>& expected, const std::string& where = "") {
  std::string list;
  for (std::size_t i = 0; i < expected.size(); ++i)
    list += (i == 0 ? "" : i + 1 == expected.size() ? " and " : ", ") + ("'" + expected[i] + "'");
  return "unknown key '" + key + "'" + where + key_suggestion(key, expected) + "; expected " + list;
}

std::string type_name(const toml_value& v) {
  std::ostringstream s;
  s << v.type();
  return s.str();
}

bool has_non_real_number(const GiNaC::ex& e) {
  if (GiNaC::is_a<GiNaC::numeric>(e)) return !GiNaC::ex_to<GiNaC::numeric>(e).is_real();
  for (std::size_t i = 0; i < e.nops(); ++i)
    if (has_non_real_number(e.op(i))) return true;
  return false;
}

// The value of a constant expression of the parameters at their defaults, if it has one.
std::optional<double> at_defaults(const model& m, const GiNaC::ex& e) {
  GiNaC::exmap at;
  for (const auto& p : m.parameters) at[p.symbol] = GiNaC::numeric(p.value);
  const GiNaC::ex v = GiNaC::evalf(e.subs(at));
  if (!GiNaC::is_a<GiNaC::numeric>(v) || !GiNaC::ex_to<GiNaC::numeric>(v).is_real()) return std::nullopt;
  return GiNaC::ex_to<GiNaC::numeric>(v).to_double();
}

// A factor of `guard` raised to a power of 2 or more that depends on the state or t (z^2,
// (x - l)^2 once expanded), printed, and whether the power is even; empty when there is none.
std::pair<std::string, bool> repeated_factor(const model& m, const GiNaC::ex& guard) {
  GiNaC::ex factored;
  try {
    factored = GiNaC::factor(GiNaC::expand(guard), GiNaC::factor_options::all);
  } catch (const std::exception&) {
    return {};
  }
  const auto of_configuration = [&](const GiNaC::ex& f) {
    for (const auto& c : m.coordinates)
      if (f.has(c.q) || f.has(c.q_dot)) return true;
    return f.has(m.t);
  };
  const auto repeated = [&](const GiNaC::ex& f) {
    return GiNaC::is_a<GiNaC::power>(f) && GiNaC::is_a<GiNaC::numeric>(f.op(1)) &&
           GiNaC::ex_to<GiNaC::numeric>(f.op(1)) > 1 && of_configuration(f.op(0));
  };
  std::vector<GiNaC::ex> factors;
  if (GiNaC::is_a<GiNaC::mul>(factored))
    for (std::size_t i = 0; i < factored.nops(); ++i) factors.push_back(factored.op(i));
  else
    factors.push_back(factored);
  for (const auto& f : factors)
    if (repeated(f)) {
      std::ostringstream s;
      s << f;
      return {s.str(), GiNaC::ex_to<GiNaC::numeric>(f.op(1)).is_even()};
    }
  return {};
}

class reader {
 public:
  reader(std::string file) : file_(std::move(file)) {}
  reader(const reader&) = delete;  // velocity_rule_ refers to this reader
  reader& operator=(const reader&) = delete;

  // TOML files are UTF-8, and toml11 reads past the end of its buffer on a malformed sequence
  // inside a string (found by fuzzing: the three bytes ' 0xC6 '), so none reaches it.
  void check_utf8(const std::string& text) const {
    int line = 1;
    for (std::size_t i = 0; i < text.size();) {
      const auto byte = static_cast<unsigned char>(text[i]);
      if (byte == '\n') ++line;
      std::size_t length = byte < 0x80 ? 1 : (byte >> 5) == 0x6 ? 2 : (byte >> 4) == 0xe ? 3 : (byte >> 3) == 0x1e ? 4 : 0;
      bool valid = length > 0 && i + length <= text.size();
      std::uint32_t code = length == 1 ? byte : length == 2 ? byte & 0x1f : length == 3 ? byte & 0x0f : byte & 0x07;
      for (std::size_t k = 1; valid && k < length; ++k) {
        const auto next = static_cast<unsigned char>(text[i + k]);
        valid = (next >> 6) == 0x2;
        code = (code << 6) | (next & 0x3f);
      }
      // No overlong forms, surrogates or code points beyond U+10FFFF.
      static const std::uint32_t smallest[] = {0, 0, 0x80, 0x800, 0x10000};
      valid = valid && code >= smallest[length] && !(code >= 0xd800 && code <= 0xdfff) && code <= 0x10ffff;
      if (!valid) {
        char hex[8];
        std::snprintf(hex, sizeof hex, "0x%02X", byte);
        fail(line, "model file", std::string("is not valid UTF-8 (byte ") + hex + "); TOML files are UTF-8");
      }
      i += length;
    }
  }

  model read(const std::string& text) {
    toml_value root;
    check_utf8(text);
    check_toml_nesting(text);
    try {
      std::istringstream in(text);
      root = toml::parse(in, file_);
    } catch (const toml::syntax_error& e) {
      throw model_error(file_, static_cast<int>(e.location().line()), "TOML syntax error",
                        first_line_of(e.what()));
    } catch (const toml::exception& e) {
      throw model_error(file_, static_cast<int>(e.location().line()), "TOML error",
                        first_line_of(e.what()));
    }
    if (!root.is_table() || root.as_table().empty())
      throw model_error(file_, 1, "model file",
                        "the file is empty: a model needs at least 'name', [coordinates] and a "
                        "Lagrangian");

    m_.file = file_;
    m_.table["t"] = m_.t;
    m_.table["Pi"] = GiNaC::Pi;
    check_top_level(root);
    read_header(root);
    read_parameters(root);
    read_coordinates(root);
    read_controls(root);
    check_derived_names();
    read_lagrangian(root);
    read_points(root);
    read_forces(root);
    read_outputs(root);
    check_derived_names();  // outputs too: an output theta_dot would be a second theta_dot column
    read_events(root);
    read_expectations(root);
    read_experiments(root);
    return std::move(m_);
  }

 private:
  static std::string first_line_of(const std::string& what) {
    std::string s = what;
    const auto nl = s.find('\n');
    if (nl != std::string::npos) s = s.substr(0, nl);
    // toml11 prefixes "[error] " and the name of its function ("toml::parse_table: ").
    const std::string prefix = "[error] ";
    if (s.rfind(prefix, 0) == 0) s = s.substr(prefix.size());
    if (s.rfind("toml::", 0) == 0) {
      const auto colon = s.find(": ");
      if (colon != std::string::npos) s = s.substr(colon + 2);
    }
    // "value ("l") already exists." is a key written twice.
    const std::string twice = "value (\"";
    if (s.rfind(twice, 0) == 0 && s.find("already exists") != std::string::npos) {
      const auto end = s.find('"', twice.size());
      s = "the key '" + s.substr(twice.size(), end - twice.size()) + "' is defined twice";
    }
    return s;
  }

  [[noreturn]] void fail(int line, const std::string& item, const std::string& rule) const {
    throw model_error(file_, line, item, rule);
  }

  void check_top_level(const toml_value& root) {
    const auto& known = keys_of("top level");
    for (const auto& [key, value] : in_file_order(root)) {
      if (!accepts("top level", key))
        fail(line_of(*value), "'" + key + "'",
             "unknown top-level key" + key_suggestion(key, known) +
                 "; expected one of name, title, description, [parameters], "
                 "[coordinates], [controls], [lagrangian], [[body]], [[point]], [forces], [outputs], "
                 "[[event]], [[expect]], [[experiment]]");
    }
  }

  std::string string_at(const toml_value& table, const std::string& key, const std::string& item,
                        bool required) {
    if (!table.contains(key)) {
      if (required) fail(line_of(table), item, "is required");
      return {};
    }
    const toml_value& v = table.at(key);
    if (!v.is_string())
      fail(line_of(v), item, "must be a string, not " + type_name(v));
    return v.as_string().str;
  }

  void read_header(const toml_value& root) {
    m_.name = string_at(root, "name", "name", true);
    const int line = line_of(root.at("name"));
    if (!is_identifier(m_.name))
      fail(line, "name '" + m_.name + "'", "must be a C++ identifier (letters, digits, '_')");
    if (m_.name.back() == '_')
      fail(line, "name '" + m_.name + "'", "names ending in '_' are reserved for generated code");
    if (const std::string reason = reserved_name_reason(m_.name); !reason.empty())
      fail(line, "name '" + m_.name + "'", reason);
    std::string stem = file_;
    const auto slash = stem.find_last_of('/');
    if (slash != std::string::npos) stem = stem.substr(slash + 1);
    const auto dot = stem.rfind('.');
    if (dot != std::string::npos) stem = stem.substr(0, dot);
    if (stem != m_.name && file_ != standard_input_name)
      fail(line, "name '" + m_.name + "'", "must equal the file name's stem '" + stem + "'");
    m_.title = string_at(root, "title", "title", false);
    if (m_.title.empty()) m_.title = m_.name;
    m_.description = string_at(root, "description", "description", false);
  }

  // A name declared by the model: an identifier, not reserved, not declared twice.
  void declare(const std::string& name, const std::string& kind, int line) {
    const std::string item = kind + " '" + name + "'";
    if (!is_identifier(name))
      fail(line, item, "a name must be an identifier (letters, digits, '_', not starting with a "
                       "digit)");
    if (name.back() == '_')
      fail(line, item, "names ending in '_' are reserved for generated code");
    for (const char* suffix : {"_before"}) {
      const std::string sfx = suffix;
      if (name.size() > sfx.size() && name.compare(name.size() - sfx.size(), sfx.size(), sfx) == 0)
        fail(line, item, "names ending in '" + sfx + "' are reserved (the event log's pre-event columns are named so)");
    }
    if (const std::string reason = reserved_name_reason(name); !reason.empty()) fail(line, item, reason);
    const auto it = declared_.find(name);
    if (it != declared_.end())
      fail(line, item,
           "duplicate name: already declared as a " + it->second.first + " on line " +
               std::to_string(it->second.second));
    declared_[name] = {kind, line};
  }

  const toml_value* table_at(const toml_value& root, const std::string& key) {
    if (!root.contains(key)) return nullptr;
    const toml_value& v = root.at(key);
    if (!v.is_table()) fail(line_of(v), "[" + key + "]", "must be a table, not " + type_name(v));
    return &v;
  }

  double number(const toml_value& v, const std::string& item, const std::string& what) {
    if (v.is_integer()) {
      // toml11 clamps integers beyond 64 bits (99999999999999999999 reads as 2^63 - 1).
      const std::string written = literal_text(v);
      const bool decimal = !written.empty() && written.find_first_not_of("+-0123456789") == std::string::npos;
      if (decimal && exact_decimal(written) != GiNaC::numeric(std::to_string(v.as_integer()).c_str()))
        fail(line_of(v), item, what + " " + written + " is beyond a 64-bit integer; write it as a decimal (1e20)");
      return static_cast<double>(v.as_integer());
    }
    if (v.is_floating()) {
      if (!std::isfinite(v.as_floating()))
        fail(line_of(v), item, what + " " + value_text(v) + " is not a finite number");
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
        return to_double(parse_expression(v.as_string().str, constants));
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
         "non-numeric " + what + " " + value_text(v) +
             ": write a number or a constant expression such as \"Pi/4\"");
  }

  static std::string value_text(const toml_value& v) {
    if (v.is_string()) return "\"" + v.as_string().str + "\"";
    std::ostringstream s;
    s << v;
    // One line: arrays and tables print over several lines.
    std::string out;
    for (char c : s.str()) {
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

  void read_parameters(const toml_value& root) {
    const toml_value* params = table_at(root, "parameters");
    if (!params) return;
    for (const auto& [name, value] : in_file_order(*params)) {
      declare(name, "parameter", line_of(*value));
      parameter p;
      p.name = name;
      p.symbol = GiNaC::realsymbol(name);
      p.line = line_of(*value);
      if (value->is_table()) {
        // `m = { value = 30, unit = "kg" }`
        bool has_value = false;
        for (const auto& [key, entry] : in_file_order(*value)) {
          if (key == "value") p.value = number(*entry, "parameter '" + name + "'", "default"), has_value = true;
          else if (key == "unit") p.unit = unit_text(*entry, "parameter '" + name + "'");
          else fail(line_of(*entry), "parameter '" + name + "'", unknown_key(key, keys_of("parameter")));
        }
        if (!has_value) fail(line_of(*value), "parameter '" + name + "'", "needs a 'value' (its default)");
      } else {
        p.value = number(*value, "parameter '" + name + "'", "default");
      }
      m_.table[name] = p.symbol;
      m_.parameters.push_back(std::move(p));
    }
  }

  // A unit as given (`unit = "rad"`): printable text for labels, without markup characters.
  std::string unit_text(const toml_value& v, const std::string& item) {
    if (!v.is_string()) fail(line_of(v), item, "'unit' must be a string, not " + type_name(v));
    const std::string u = v.as_string().str;
    if (u.empty() || u.size() > 24) fail(line_of(v), item, "'unit' must have 1 to 24 characters");
    for (unsigned char c : u)
      if (c < 0x20 || c == 0x7F || std::string("\\\"'`$|<>&{}_@~#").find(static_cast<char>(c)) != std::string::npos)
        fail(line_of(v), item, "'unit' may not contain control characters or any of \\ \" ' ` $ | < > & { } _ @ ~ # (write powers as m/s^2)");
    return u;
  }

  // `x = 0.3` or `x = { initial = 0.3, velocity = 0, unit = "rad" }`
  void read_state_entry(const toml_value& v, const std::string& item, bool with_velocity,
                        double& initial, double& velocity, std::string& unit) {
    if (!v.is_table()) {
      initial = number(v, item, "initial value");
      return;
    }
    for (const auto& [key, entry] : in_file_order(v)) {
      if (key == "initial")
        initial = number(*entry, item, "initial value");
      else if (key == "velocity" && with_velocity)
        velocity = number(*entry, item, "initial velocity");
      else if (key == "unit")
        unit = unit_text(*entry, item);
      else
        fail(line_of(*entry), item,
             unknown_key(key, keys_of(with_velocity ? "coordinate" : "control")));
    }
  }

  void read_coordinates(const toml_value& root) {
    const toml_value* coords = table_at(root, "coordinates");
    if (!coords || coords->as_table().empty())
      fail(coords ? line_of(*coords) : 1, "[coordinates]",
           "a model needs at least one generalized coordinate");
    for (const auto& [name, value] : in_file_order(*coords)) {
      const int line = line_of(*value);
      declare(name, "coordinate", line);
      coordinate c;
      c.name = name;
      c.line = line;
      c.q = GiNaC::realsymbol(name);
      c.q_dot = GiNaC::realsymbol(name + "_dot");
      c.q_ddot = GiNaC::realsymbol(name + "_ddot");
      read_state_entry(*value, "coordinate '" + name + "'", true, c.initial, c.velocity, c.unit);
      m_.table[name] = c.q;
      m_.table[name + "_dot"] = c.q_dot;
      m_.coordinates.push_back(std::move(c));
    }
  }

  void read_controls(const toml_value& root) {
    const toml_value* controls = table_at(root, "controls");
    if (!controls) return;
    for (const auto& [name, value] : in_file_order(*controls)) {
      const int line = line_of(*value);
      declare(name, "control", line);
      control c;
      c.name = name;
      c.line = line;
      c.u = GiNaC::realsymbol(name);
      c.u_dot = GiNaC::realsymbol(name + "_dot");
      c.u_ddot = GiNaC::realsymbol(name + "_ddot");
      double unused = 0;
      read_state_entry(*value, "control '" + name + "'", false, c.initial, unused, c.unit);
      m_.table[name] = c.u;
      m_.table[name + "_dot"] = c.u_dot;
      m_.controls.push_back(std::move(c));
    }
  }

  // `x` and a parameter `x_dot` would name the same thing twice.
  void check_derived_names() {
    auto check = [&](const std::string& base, const std::string& kind) {
      for (const std::string suffix : {"_dot", "_ddot"}) {
        const auto it = declared_.find(base + suffix);
        if (it != declared_.end())
          fail(it->second.second, it->second.first + " '" + base + suffix + "'",
               "name clash: '" + base + suffix + "' is the " +
                   (suffix == std::string("_dot") ? "velocity" : "acceleration") + " of " + kind +
                   " '" + base + "'");
      }
    };
    for (const auto& c : m_.coordinates) check(c.name, "coordinate");
    for (const auto& c : m_.controls) check(c.name, "control");
  }

  // Parses an expression of the model; `allow_velocities` is false for positions.
  GiNaC::ex expression(const toml_value& v, const std::string& item, bool allow_velocities) {
    if (!v.is_string() && !v.is_integer() && !v.is_floating())
      fail(line_of(v), item, "must be an expression in a string, not " + type_name(v));
    const std::string text = v.is_string() ? v.as_string().str : value_text(v);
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
      fail(line_of(v), item, "contains a complex number (I, sqrt of a negative number, log of one): the model's "
                             "quantities are real");
    if (!allow_velocities) {
      for (const auto& c : m_.coordinates)
        if (e.has(c.q_dot))
          fail(line_of(v), item, "a position may not depend on the velocity '" + c.name + "_dot'");
      for (const auto& c : m_.controls)
        if (e.has(c.u_dot))
          fail(line_of(v), item, "a position may not depend on the velocity '" + c.name + "_dot'");
    }
    return e;
  }

  GiNaC::ex time_derivative_of_position(const GiNaC::ex& r) {
    // By the chain rule on the atoms of r as a polynomial (sin q, l, ...): each atom is
    // differentiated once, by the symbols it contains only.
    return ring_.to_ex(ring_.derivative(ring_.from_ex(r), velocity_rule_));
  }

  // d/dt of one atom, by the coordinates and controls (all declared before positions are read).
  GiNaC::ex atom_velocity(const GiNaC::ex& a) const {
    GiNaC::ex d = a.has(m_.t) ? a.diff(m_.t) : GiNaC::ex(0);
    for (const auto& c : m_.coordinates)
      if (a.has(c.q)) d += a.diff(c.q) * c.q_dot;
    for (const auto& c : m_.controls)
      if (a.has(c.u)) d += a.diff(c.u) * c.u_dot;
    return d;
  }

  void read_lagrangian(const toml_value& root) {
    const toml_value* lag = table_at(root, "lagrangian");
    const bool has_bodies = root.contains("body");
    std::map<std::string, const toml_value*> given;
    if (lag) {
      m_.lagrangian_line = line_of(*lag);
      for (const auto& [key, value] : in_file_order(*lag)) {
        if (!accepts("lagrangian", key))
          fail(line_of(*value), "[lagrangian] " + key,
               "unknown key" + key_suggestion(key, keys_of("lagrangian")) +
                   "; expected L, or T and V, or gravity (with [[body]])");
        given[key] = value;
      }
    }
    auto line_at = [&](const std::string& key) { return line_of(*given.at(key)); };
    const bool has_L = given.count("L"), has_T = given.count("T"), has_V = given.count("V");
    if (!has_L && !has_T && !has_bodies)
      fail(lag ? m_.lagrangian_line : 1, "[lagrangian]",
           "missing Lagrangian: give L = \"...\", or T = \"...\" and V = \"...\", or [[body]] "
           "point masses");
    if (has_L && (has_T || has_V))
      fail(line_at(has_T ? "T" : "V"), "[lagrangian]",
           "conflicting Lagrangian: L is given, so T and V must not be");
    if (has_L && has_bodies)
      fail(line_at("L"), "[lagrangian]",
           "conflicting Lagrangian: L is given and [[body]] masses too; use one of them");
    if (has_T && has_bodies)
      fail(line_at("T"), "[lagrangian]",
           "conflicting Lagrangian: [[body]] masses give T, so T must not be given (V adds a "
           "potential)");
    if (given.count("gravity") && !has_bodies)
      fail(line_at("gravity"), "[lagrangian] gravity", "gravity applies to [[body]] masses only");

    if (has_L) {
      m_.form = lagrangian_form::lagrangian;
      m_.lagrangian = expression(*given.at("L"), "[lagrangian] L", true);
      m_.lagrangian_text.push_back("L = " + value_text(*given.at("L")));
      m_.kinetic = m_.potential = GiNaC::ex();
      return;
    }
    GiNaC::ex V = 0;
    if (has_V) {
      V = expression(*given.at("V"), "[lagrangian] V", true);
    }
    if (has_T) {
      m_.form = lagrangian_form::kinetic_potential;
      m_.kinetic = expression(*given.at("T"), "[lagrangian] T", true);
      m_.potential = V;
      m_.lagrangian = m_.kinetic - m_.potential;
      m_.lagrangian_text.push_back("T = " + value_text(*given.at("T")));
      m_.lagrangian_text.push_back("V = " + (has_V ? value_text(*given.at("V")) : std::string("0")));
      return;
    }
    // Point masses.
    m_.form = lagrangian_form::bodies;
    const toml_value& bodies = root.at("body");
    if (!bodies.is_array())
      fail(line_of(bodies), "[[body]]", "must be an array of tables ([[body]])");
    if (given.count("gravity")) {
      m_.gravity = expression(*given.at("gravity"), "[lagrangian] gravity", false);
    } else if (m_.table.count("g") && declared_.at("g").first == "parameter") {
      m_.gravity = m_.table.at("g");
    } else {
      fail(line_of(bodies), "[[body]]",
           "point masses need gravity: declare a parameter 'g' or write gravity = \"...\" in "
           "[lagrangian] (\"0\" for none)");
    }
    GiNaC::ex T = 0, Vb = 0;
    std::size_t dimension = 0;
    int index = 0;
    for (const toml_value& b : bodies.as_array()) {
      ++index;
      const std::string item = "body " + std::to_string(index);
      if (!b.is_table()) fail(line_of(b), item, "must be a table with 'mass' and 'position'");
      body bd;
      bd.line = line_of(b);
      for (const auto& [key, value] : in_file_order(b))
        if (!accepts("body", key)) fail(line_of(*value), item, unknown_key(key, keys_of("body")));
      if (!b.contains("mass")) fail(bd.line, item, "'mass' is required");
      if (!b.contains("position")) fail(bd.line, item, "'position' is required");
      bd.name = string_at(b, "name", item + " name", false);
      bd.mass = expression(b.at("mass"), item + " mass", false);
      bd.mass_text = value_text(b.at("mass"));
      const toml_value& pos = b.at("position");
      if (!pos.is_array())
        fail(line_of(pos), item, "'position' must be an array of 2 or 3 expressions");
      const auto& comps = pos.as_array();
      if (comps.size() != 2 && comps.size() != 3)
        fail(line_of(pos), item + " position",
             "has " + std::to_string(comps.size()) +
                 " components; a position has 2 or 3 (the last one is up)");
      if (dimension != 0 && comps.size() != dimension)
        fail(line_of(pos), item + " position",
             "has " + std::to_string(comps.size()) + " components, but body 1 has " +
                 std::to_string(dimension) + "; all bodies live in the same space");
      dimension = comps.size();
      GiNaC::ex speed2 = 0;
      for (std::size_t k = 0; k < comps.size(); ++k) {
        const GiNaC::ex r = expression(comps[k], item + " position[" + std::to_string(k) + "]", false);
        bd.position.push_back(r);
        bd.position_text.push_back(comps[k].is_string() ? comps[k].as_string().str
                                                         : value_text(comps[k]));
        const GiNaC::ex v = time_derivative_of_position(r);
        speed2 += v * v;
      }
      T += bd.mass * speed2 / 2;
      Vb += bd.mass * m_.gravity * bd.position.back();
      m_.bodies.push_back(std::move(bd));
    }
    if (m_.bodies.empty()) fail(line_of(bodies), "[[body]]", "no point masses are given");
    m_.kinetic = T;
    m_.potential = Vb + V;
    m_.lagrangian = m_.kinetic - m_.potential;
    if (has_V) m_.lagrangian_text.push_back("V = " + value_text(*given.at("V")) + " (added)");
  }

  // [[point]]: positions drawn in the mechanism pictures.
  void read_points(const toml_value& root) {
    if (!root.contains("point")) return;
    const toml_value& points = root.at("point");
    if (!points.is_array()) fail(line_of(points), "[[point]]", "must be an array of tables ([[point]])");
    std::set<std::string> names = {"pivot"};
    for (const auto& b : m_.bodies)
      if (!b.name.empty()) names.insert(b.name);
    std::size_t dimension = m_.bodies.empty() ? 0 : m_.bodies.front().position.size();
    int index = 0;
    for (const toml_value& v : points.as_array()) {
      ++index;
      const std::string item = "point " + std::to_string(index);
      if (!v.is_table()) fail(line_of(v), item, "must be a table with 'position'");
      drawn_point p;
      p.line = line_of(v);
      for (const auto& [key, value] : in_file_order(v))
        if (!accepts("point", key)) fail(line_of(*value), item, unknown_key(key, keys_of("point")));
      if (!v.contains("position")) fail(p.line, item, "'position' is required");
      p.name = string_at(v, "name", item + " name", false);
      if (!p.name.empty() && names.count(p.name))
        fail(line_of(v.at("name")), item, "the name '" + p.name + "' is already taken (by a body, a point or the pivot)");
      p.from = string_at(v, "from", item + " from", false);
      if (!p.from.empty() && !names.count(p.from))
        fail(line_of(v.at("from")), item,
             "'from' names '" + p.from + "', which is no earlier point or body" + key_suggestion(p.from, std::vector<std::string>(names.begin(), names.end())));
      const toml_value& pos = v.at("position");
      if (!pos.is_array() || (pos.as_array().size() != 2 && pos.as_array().size() != 3))
        fail(line_of(pos), item, "'position' must be an array of 2 or 3 expressions (the last one is up)");
      if (dimension != 0 && pos.as_array().size() != dimension)
        fail(line_of(pos), item + " position",
             "has " + std::to_string(pos.as_array().size()) + " components, but the " +
                 (m_.bodies.empty() ? "first point" : "bodies") + " have " + std::to_string(dimension));
      dimension = pos.as_array().size();
      for (std::size_t k = 0; k < pos.as_array().size(); ++k)
        p.position.push_back(expression(pos.as_array()[k], item + " position[" + std::to_string(k) + "]", false));
      if (!p.name.empty()) names.insert(p.name);
      m_.points.push_back(std::move(p));
    }
  }

  void read_forces(const toml_value& root) {
    m_.dissipation = 0;
    m_.generalized_forces.assign(m_.n(), GiNaC::ex(0));
    m_.force_text.assign(m_.n(), std::string());
    const toml_value* forces = table_at(root, "forces");
    if (!forces) return;
    m_.forces_line = line_of(*forces);
    for (const auto& [key, value] : in_file_order(*forces)) {
      if (key == "dissipation") {
        m_.dissipation = expression(*value, "[forces] dissipation", true);
        m_.dissipation_text = value_text(*value);
        continue;
      }
      const std::string& named = key;  // a structured binding cannot be captured in C++17
      const auto it = std::find_if(m_.coordinates.begin(), m_.coordinates.end(),
                                   [&](const coordinate& c) { return c.name == named; });
      if (it == m_.coordinates.end()) {
        const bool is_control = std::any_of(m_.controls.begin(), m_.controls.end(),
                                            [&](const control& c) { return c.name == named; });
        fail(line_of(*value), "[forces] " + key,
             is_control ? "'" + key + "' is a control: it is prescribed, so a force on it has "
                                       "no effect"
                        : "'" + key + "' is not a coordinate; [forces] holds 'dissipation' and "
                                      "generalized forces named by coordinate");
      }
      const std::size_t k = static_cast<std::size_t>(it - m_.coordinates.begin());
      m_.generalized_forces[k] = expression(*value, "[forces] " + key, true);
      m_.force_text[k] = value_text(*value);
    }
  }

  void read_outputs(const toml_value& root) {
    const toml_value* outputs = table_at(root, "outputs");
    if (!outputs) return;
    for (const auto& [name, value] : in_file_order(*outputs)) {
      declare(name, "output", line_of(*value));
      named_expression out;
      out.name = name;
      out.line = line_of(*value);
      out.value = expression(*value, "output '" + name + "'", true);
      out.text = value_text(*value);
      m_.outputs.push_back(std::move(out));
    }
  }

  // toml11 parses arrays and inline tables recursively: a file nested deeper than max_nesting
  // would exhaust the stack, so it is refused before parsing (brackets in strings and comments
  // do not count).
  void check_toml_nesting(const std::string& text) const {
    int depth = 0, line = 1;
    char quote = 0;
    bool comment = false;
    for (std::size_t i = 0; i < text.size(); ++i) {
      const char c = text[i];
      if (c == '\n') {
        ++line;
        comment = false;
        if (quote == '"' || quote == '\'') quote = 0;  // basic strings end at the line (multi-line: rare here)
        continue;
      }
      if (comment) continue;
      if (quote) {
        if (c == '\\' && quote == '"') ++i;
        else if (c == quote) quote = 0;
        continue;
      }
      if (c == '#') comment = true;
      else if (c == '"' || c == '\'') quote = c;
      else if (c == '[' || c == '{') {
        if (++depth > max_nesting)
          throw model_error(file_, line, "TOML", "arrays or inline tables nested more than " +
                                                     std::to_string(max_nesting) + " levels deep");
      } else if (c == ']' || c == '}') {
        --depth;
      }
    }
  }

  // condition := conjunction ('||' conjunction)*; conjunction := atom ('&&' atom)*;
  // atom := '(' condition ')' | expression relop expression.
  condition parse_condition(const std::string& text, int line, const std::string& item) {
    try {
      check_expression_text(text);  // nesting and empty calls, before the recursion
    } catch (const expression_error& e) {
      fail(line, item, e.what());
    }
    auto trim = [](std::string s) {
      const auto a = s.find_first_not_of(" \t"), b = s.find_last_not_of(" \t");
      return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
    };
    const std::string t = trim(text);
    if (t.empty()) fail(line, item, "the condition is empty");
    // Split at top-level || (lowest precedence), then &&.
    for (const std::string sep : {"||", "&&"}) {
      std::vector<std::string> pieces;
      int depth = 0;
      std::size_t start = 0;
      for (std::size_t i = 0; i < t.size(); ++i) {
        if (t[i] == '(') ++depth;
        if (t[i] == ')') --depth;
        if (depth == 0 && t.compare(i, 2, sep) == 0) {
          pieces.push_back(t.substr(start, i - start));
          start = i + 2;
          ++i;
        }
      }
      if (pieces.empty()) continue;
      pieces.push_back(t.substr(start));
      condition c;
      c.type = sep == "||" ? condition::kind::any : condition::kind::all;
      for (const auto& piece : pieces) c.parts.push_back(parse_condition(piece, line, item));
      return c;
    }
    // One comparison, or a parenthesised condition.
    int depth = 0;
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (t[i] == '(') ++depth;
      if (t[i] == ')') --depth;
      if (depth != 0) continue;
      for (const std::string op : {"<=", ">=", "==", "!=", "<", ">"}) {
        if (t.compare(i, op.size(), op) != 0) continue;
        condition c;
        c.op = op;
        const std::string lhs = t.substr(0, i), rhs = t.substr(i + op.size());
        for (const auto& [side, name] : {std::pair{lhs, "left"}, std::pair{rhs, "right"}})
          if (trim(side).empty())
            fail(line, item, "\"" + text + "\": the " + name + " side of '" + op + "' is empty");
        try {
          c.lhs = parse_expression(lhs, m_.table);
          c.rhs = parse_expression(rhs, m_.table);
        } catch (const expression_error& e) {
          fail(line, item, e.what());
        }
        return c;
      }
    }
    if (t.front() == '(' && t.back() == ')') return parse_condition(t.substr(1, t.size() - 2), line, item);
    fail(line, item, "\"" + text + "\" is not a condition: compare with <, <=, >, >=, ==, != and join with && and ||");
  }

  // The index of a state variable (q, then q_dot) named `name`, or -1.
  long state_index(const std::string& name) const {
    for (std::size_t k = 0; k < m_.n(); ++k) {
      if (m_.coordinates[k].name == name) return static_cast<long>(k);
      if (m_.coordinates[k].name + "_dot" == name) return static_cast<long>(m_.n() + k);
    }
    return -1;
  }

  long control_index(const std::string& name) const {
    for (std::size_t k = 0; k < m_.controls.size(); ++k)
      if (m_.controls[k].name == name) return static_cast<long>(k);
    return -1;
  }

  void read_events(const toml_value& root) {
    if (!root.contains("event")) return;
    const toml_value& events = root.at("event");
    if (!events.is_array()) fail(line_of(events), "[[event]]", "must be an array of tables ([[event]])");
    std::set<std::string> names;
    int index = 0;
    for (const toml_value& e : events.as_array()) {
      ++index;
      if (!e.is_table()) fail(line_of(e), "event " + std::to_string(index), "must be a table");
      event ev;
      ev.line = line_of(e);
      ev.name = e.contains("name") ? string_at(e, "name", "event " + std::to_string(index) + " name", true) : "";
      if (ev.name.empty()) fail(ev.line, "event " + std::to_string(index), "'name' is required");
      if (!is_identifier(ev.name))
        fail(line_of(e.at("name")), "event '" + ev.name + "'", "an event name must be an identifier");
      if (!names.insert(ev.name).second)
        fail(line_of(e.at("name")), "event '" + ev.name + "'", "duplicate event name");
      const std::string item = "event '" + ev.name + "'";
      for (const auto& [key, value] : in_file_order(e)) {
        if (!accepts("event", key)) fail(line_of(*value), item, unknown_key(key, keys_of("event")));
      }
      if (!e.contains("when")) fail(ev.line, item, "'when' (the guard expression) is required");
      ev.guard = expression(e.at("when"), item + " when", true);
      {
        bool reads_state = ev.guard.has(m_.t);
        for (const auto& c : m_.coordinates) reads_state = reads_state || ev.guard.has(c.q) || ev.guard.has(c.q_dot);
        for (const auto& c : m_.controls) reads_state = reads_state || ev.guard.has(c.u) || ev.guard.has(c.u_dot);
        if (!reads_state)
          fail(line_of(e.at("when")), item, "the guard " + value_text(e.at("when")) +
                                                " is constant: it never crosses zero (a guard must read the state or t)");
      }
      ev.guard_text = value_text(e.at("when"));
      if (e.contains("direction")) {
        const std::string d = string_at(e, "direction", item + " direction", true);
        if (d == "rising") ev.direction = crossing::rising;
        else if (d == "falling") ev.direction = crossing::falling;
        else if (d == "both") ev.direction = crossing::both;
        else fail(line_of(e.at("direction")), item, "direction '" + d + "' must be rising, falling or both");
      }
      if (e.contains("if")) {
        const std::string c = string_at(e, "if", item + " if", true);
        ev.has_condition = true;
        ev.condition_text = c;
        ev.when = parse_condition(c, line_of(e.at("if")), item + " if");
      }
      auto assignments = [&](const std::string& key) {
        std::vector<std::pair<std::string, const toml_value*>> out;
        if (!e.contains(key)) return out;
        const toml_value& t = e.at(key);
        if (!t.is_table()) fail(line_of(t), item, "'" + key + "' must be a table such as { x = \"...\" }");
        return in_file_order(t);
      };
      for (const auto& [name, value] : assignments("reset")) {
        const long k = state_index(name);
        if (k < 0) {
          const bool is_control = control_index(name) >= 0;
          fail(line_of(*value), item,
               "'reset' names '" + name + "', which is not a coordinate or velocity" +
                   (is_control ? " (a control jumps with 'set')" : ""));
        }
        ev.reset.emplace_back(static_cast<std::size_t>(k), expression(*value, item + " reset " + name, true));
      }
      for (const auto& [name, value] : assignments("set")) {
        const long k = control_index(name);
        if (k < 0) fail(line_of(*value), item, "'set' names '" + name + "', which is not a control");
        ev.set.emplace_back(static_cast<std::size_t>(k), expression(*value, item + " set " + name, true));
      }
      if (e.contains("impact")) {
        const toml_value& imp = e.at("impact");
        if (!imp.is_table()) fail(line_of(imp), item, "'impact' must be a table { restitution = \"...\" }");
        for (const auto& [key, value] : in_file_order(imp))
          if (!accepts("impact", key)) fail(line_of(*value), item, unknown_key(key, keys_of("impact"), " in 'impact'"));
        if (!imp.contains("restitution"))
          fail(line_of(imp), item, "'impact' must be a table { restitution = \"...\" }");
        ev.has_impact = true;
        ev.restitution = expression(imp.at("restitution"), item + " impact restitution", false);
        if (const auto r = at_defaults(m_, ev.restitution); r && !(*r >= 0 && *r <= 1))
          fail(line_of(imp.at("restitution")), item,
               "the restitution is " + value_text(imp.at("restitution")) + " = " + std::to_string(*r) +
                   " at the parameters' defaults; it must lie in [0, 1] (above 1 every impact adds energy)");
        for (const auto& c : m_.coordinates)
          if (ev.guard.has(c.q_dot))
            fail(line_of(e.at("when")), item, "an impact needs a guard of the configuration only, not of '" + c.name + "_dot'");
        bool of_configuration = false;
        for (const auto& c : m_.coordinates) of_configuration = of_configuration || ev.guard.has(c.q);
        if (!of_configuration)
          fail(line_of(e.at("when")), item,
               "an impact needs a guard of the coordinates (its gradient is the direction of the impulse); "
               "this one depends on none");
        if (const auto [f, even] = repeated_factor(m_, ev.guard); !f.empty())
          fail(line_of(e.at("when")), item,
               "the guard has the repeated factor " + f + ": its gradient vanishes where it is zero, so an impact "
               "there has no direction; write the factor once");
      }
      if (e.contains("move")) {
        const toml_value& mv = e.at("move");
        if (!mv.is_table() || !mv.contains("duration"))
          fail(line_of(mv), item, "'move' must be a table { duration = \"...\" }");
        for (const auto& [key, value] : in_file_order(mv))
          if (!accepts("move", key)) fail(line_of(*value), item, unknown_key(key, keys_of("move"), " in 'move'"));
        if (ev.set.empty()) fail(line_of(mv), item, "'move' gives the duration of a 'set'; this event sets no control");
        ev.has_move = true;
        ev.move_duration = expression(mv.at("duration"), item + " move duration", false);
        if (const auto d = at_defaults(m_, ev.move_duration); d && !(*d > 0))
          fail(line_of(mv.at("duration")), item,
               "the move's duration is " + std::to_string(*d) + " at the parameters' defaults; it must be positive "
               "(a sudden move is a 'set' without 'move')");
      }
      if (e.contains("terminal")) {
        const toml_value& term = e.at("terminal");
        if (!term.is_boolean()) fail(line_of(term), item, "'terminal' must be true or false");
        ev.terminal = term.as_boolean();
      }
      m_.events.push_back(std::move(ev));
    }
  }

  void read_expectations(const toml_value& root) {
    if (!root.contains("expect")) return;
    const toml_value& list = root.at("expect");
    if (!list.is_array()) fail(line_of(list), "[[expect]]", "must be an array of tables ([[expect]])");
    int index = 0;
    for (const toml_value& e : list.as_array()) {
      ++index;
      const std::string item = "expect " + std::to_string(index);
      if (!e.is_table()) fail(line_of(e), item, "must be a table with what, value and source");
      expectation x;
      x.line = line_of(e);
      for (const auto& [key, value] : in_file_order(e))
        if (!accepts("expect", key)) fail(line_of(*value), item, unknown_key(key, keys_of("expect")));
      x.what = string_at(e, "what", item + " what", true);
      x.value = string_at(e, "value", item + " value", true);
      x.source = e.contains("source") ? string_at(e, "source", item + " source", false) : item;
      if (e.contains("expected")) {
        const std::string v = string_at(e, "expected", item + " expected", true);
        if (v != "differs" && v != "agrees")
          fail(line_of(e.at("expected")), item, "expected = \"" + v + "\" must be \"differs\" or \"agrees\"");
        x.expected_differs = v == "differs";
      }
      x.note = string_at(e, "note", item + " note", false);
      if (e.contains("where")) {
        const toml_value& w = e.at("where");
        if (!w.is_table()) fail(line_of(w), item, "'where' must be a table of names, e.g. where = { D = \"m1 + m2\" }");
        for (const auto& [name, value] : in_file_order(w)) {
          if (!is_identifier(name) || is_reserved_name(name) || name.back() == '_')
            fail(line_of(*value), item, "'where' name '" + name + "' must be an identifier that is not reserved");
          if (declared_.count(name))
            fail(line_of(*value), item,
                 "'where' name '" + name + "' is already the model's " + declared_.at(name).first +
                     " '" + name + "'; pick another local name");
          if (!value->is_string())
            fail(line_of(*value), item, "'where' value of '" + name + "' must be an expression in a string");
          x.where.emplace_back(name, value->as_string().str);
        }
      }
      if (e.contains("given")) {
        const toml_value& g = e.at("given");
        if (!g.is_table()) fail(line_of(g), item, "'given' must be a table, e.g. given = { length = \"l - h\" }");
        for (const auto& [name, value] : in_file_order(g)) {
          if (!is_state_variable(name))
            fail(line_of(*value), item, "'given' names '" + name + "', which is not a coordinate, velocity or control");
          if (!value->is_string())
            fail(line_of(*value), item, "'given' value of '" + name + "' must be an expression in a string");
          x.given.emplace_back(name, value->as_string().str);
        }
      }
      m_.expectations.push_back(std::move(x));
    }
  }

  // A coordinate, a velocity or a control: what an experiment or an assumption may set.
  bool is_state_variable(const std::string& c) const {
    for (const auto& q : m_.coordinates)
      if (c == q.name || c == q.name + "_dot") return true;
    for (const auto& u : m_.controls)
      if (c == u.name) return true;
    return false;
  }

  // Trajectory columns an experiment may plot.
  bool is_column(const std::string& c) const {
    if (c == "time" || c == "energy" || c == "contact_force" || is_state_variable(c)) return true;
    for (const auto& o : m_.outputs)
      if (c == o.name) return true;
    return false;
  }

  // `sweep = { NAME = [FROM, TO, COUNT] }`: one swept parameter or initial value.
  void read_sweep(const toml_value& value, const std::string& item, experiment& x) {
    const int line = line_of(value);
    if (!value.is_table() || value.as_table().size() != 1)
      fail(line, item,
           "sweep must name one value, e.g. sweep = { r = [0.5, 0.95, 48] } (elsim --sweep takes a product grid)");
    const auto entries = in_file_order(value);
    const auto& [name, range] = entries.front();
    experiment::sweep_range s;
    s.name = name;
    s.line = line_of(*range);
    const bool is_parameter = std::any_of(m_.parameters.begin(), m_.parameters.end(),
                                          [&](const parameter& p) { return p.name == s.name; });
    if (!is_parameter && !is_state_variable(s.name))
      fail(s.line, item, "sweep: '" + s.name + "' is not a parameter, a coordinate, a velocity or a control");
    if (!range->is_array() || range->as_array().size() != 3)
      fail(s.line, item, "sweep: '" + s.name + "' takes [FROM, TO, COUNT], e.g. [0.5, 0.95, 48]");
    const auto& a = range->as_array();
    s.from = number(a[0], item, "sweep FROM");
    s.to = number(a[1], item, "sweep TO");
    const double count = number(a[2], item, "sweep COUNT");
    if (!(count >= 2 && count <= 10000 && count == std::floor(count)))
      fail(s.line, item, "sweep: COUNT must be a whole number from 2 to 10000");
    if (s.from == s.to) fail(s.line, item, "sweep: FROM and TO must differ");
    s.count = static_cast<int>(count);
    x.sweep.push_back(s);
  }

  // The keys that only a sweep or a section takes, and the keys they do not take.
  void check_points_keys(const toml_value& e, const std::string& item, const experiment& x) {
    if (x.transient > 0 && x.poincare.empty())
      fail(line_of(e.at("transient")), item, "transient leaves out section points: it needs poincare = \"EVENT\"");
    if (x.transient >= x.t_end)
      fail(line_of(e.at("transient")), item, "transient must be less than t_end, or no section point is left");
    if (x.draws_points() && e.contains("sample_dt"))
      fail(line_of(e.at("sample_dt")), item,
           std::string("sample_dt does not apply: ") +
               (x.sweep.empty() ? "a Poincaré experiment" : "a sweep") + " draws points, not a sampled trajectory");
    if (!x.sweep.empty())
      for (const auto& other : x.parameters)
        if (other.first == x.sweep[0].name)
          fail(x.sweep[0].line, item, "'" + other.first + "' is both swept and set in parameters");
    if (!x.sweep.empty())
      for (const auto& other : x.initial)
        if (other.first == x.sweep[0].name)
          fail(x.sweep[0].line, item, "'" + other.first + "' is both swept and set in initial");
  }

  // A plot's columns: trajectory columns; for a sweep, x is the swept value (its default).
  void check_plot_columns(const std::string& item, const experiment& x, plot& pl) {
    if (!x.sweep.empty()) {
      if (pl.x.empty()) pl.x = x.sweep[0].name;
      if (pl.x != x.sweep[0].name)
        fail(pl.line, item, "a sweep's plot draws against the swept '" + x.sweep[0].name + "': x = \"" + pl.x +
                                "\" is not it (leave x out)");
    } else if (pl.x.empty()) {
      pl.x = "time";
    }
    std::vector<std::string> columns = pl.y;
    if (x.sweep.empty()) columns.push_back(pl.x);
    for (const auto& c : columns) {
      if (!is_column(c))
        fail(pl.line, item,
             "plot column '" + c + "' is not time, a coordinate, a velocity, a control, energy, "
             "an output or contact_force");
      if (c == "contact_force" && !x.poincare.empty())
        fail(pl.line, item, "contact_force is not defined at a section point (the state just after an event)");
    }
  }

  void read_experiments(const toml_value& root) {
    if (!root.contains("experiment")) return;
    const toml_value& list = root.at("experiment");
    if (!list.is_array()) fail(line_of(list), "[[experiment]]", "must be an array of tables ([[experiment]])");
    for (const toml_value& e : list.as_array()) {
      if (!e.is_table()) fail(line_of(e), "[[experiment]]", "must be a table");
      experiment x;
      x.line = line_of(e);
      x.name = string_at(e, "name", "[[experiment]] name", true);
      const std::string item = "experiment '" + x.name + "'";
      if (!is_identifier(x.name)) fail(line_of(e.at("name")), item, "a name must be an identifier");
      for (const auto& other : m_.experiments)
        if (other.name == x.name)
          fail(line_of(e.at("name")), item, "duplicate experiment name (first on line " + std::to_string(other.line) + ")");
      x.title = string_at(e, "title", item + " title", false);
      bool has_t_end = false;
      for (const auto& [key, value] : in_file_order(e)) {
        const int line = line_of(*value);
        if (key == "name" || key == "title") continue;
        if (key == "t_end") {
          x.t_end = number(*value, item, "t_end");
          if (!(x.t_end > 0)) fail(line, item, "t_end must be positive");
          has_t_end = true;
        } else if (key == "sample_dt" || key == "rtol" || key == "atol") {
          const double v = number(*value, item, key);
          if (!(v > 0)) fail(line, item, key + " must be positive");
          (key == "sample_dt" ? x.sample_dt : key == "rtol" ? x.rtol : x.atol) = v;
        } else if (key == "method") {
          x.method = string_at(e, "method", item + " method", true);
          if (x.method != "dopri5" && x.method != "dop853")
            fail(line, item, "method \"" + x.method + "\" must be dopri5 or dop853");
        } else if (key == "parameters") {
          if (!value->is_table()) fail(line, item, "'parameters' must be a table, e.g. { m1 = 60 }");
          for (const auto& [name, v] : in_file_order(*value)) {
            const std::string& named = name;  // a structured binding cannot be captured in C++17
            const bool known = std::any_of(m_.parameters.begin(), m_.parameters.end(),
                                           [&](const parameter& p) { return p.name == named; });
            if (!known) fail(line_of(*v), item, "'" + name + "' is not a parameter of the model");
            x.parameters.emplace_back(name, number(*v, item, "value of '" + name + "'"));
          }
        } else if (key == "initial") {
          if (!value->is_table()) fail(line, item, "'initial' must be a table, e.g. { theta = 0.3, theta_dot = 0 }");
          for (const auto& [name, v] : in_file_order(*value)) {
            if (!is_state_variable(name)) fail(line_of(*v), item, "'" + name + "' is not a coordinate, a velocity or a control");
            x.initial.emplace_back(name, number(*v, item, "initial value of '" + name + "'"));
          }
        } else if (key == "plots") {
          if (!value->is_array()) fail(line, item, "'plots' must be an array of tables { x = \"...\", y = [\"...\"] }");
          for (const toml_value& p : value->as_array()) {
            if (!p.is_table()) fail(line_of(p), item, "each plot must be a table { x = \"...\", y = [\"...\"] }");
            plot pl;
            pl.line = line_of(p);
            for (const auto& [pk, pv] : in_file_order(p)) {
              if (pk == "x") {
                pl.x = string_at(p, "x", item + " plot x", true);
              } else if (pk == "title") {
                pl.title = string_at(p, "title", item + " plot title", true);
              } else if (pk == "y") {
                if (pv->is_string()) {
                  pl.y.push_back(pv->as_string().str);
                } else if (pv->is_array()) {
                  for (const toml_value& c : pv->as_array()) {
                    if (!c.is_string()) fail(line_of(c), item, "plot y must list column names as strings");
                    pl.y.push_back(c.as_string().str);
                  }
                } else {
                  fail(line_of(*pv), item, "plot y must be a column name or a list of them");
                }
              } else {
                fail(line_of(*pv), item, unknown_key(pk, keys_of("plot"), " in a plot"));
              }
            }
            if (pl.y.empty()) fail(pl.line, item, "a plot needs y = [\"...\"]");
            if (!p.contains("x")) pl.x.clear();  // the default depends on sweep (checked below)
            x.plots.push_back(std::move(pl));
          }
        } else if (key == "sweep") {
          read_sweep(*value, item, x);
        } else if (key == "poincare") {
          x.poincare = string_at(e, "poincare", item + " poincare", true);
          std::vector<std::string> names;
          for (const auto& ev : m_.events) names.push_back(ev.name);
          if (std::find(names.begin(), names.end(), x.poincare) == names.end())
            fail(line, item, "poincare = \"" + x.poincare + "\" is not an event of the model" +
                                 key_suggestion(x.poincare, names) + (names.empty() ? " (it has none)" : ""));
        } else if (key == "transient") {
          x.transient = number(*value, item, "transient");
          if (!(x.transient >= 0)) fail(line, item, "transient must be zero or positive");
        } else {
          fail(line, item,
               unknown_key(key, keys_of("experiment")));
        }
      }
      if (!has_t_end) fail(x.line, item, "t_end is required");
      check_points_keys(e, item, x);
      for (plot& pl : x.plots) check_plot_columns(item, x, pl);
      if (x.sample_dt == 0) x.sample_dt = x.t_end / 2000;
      if (x.draws_points()) {
        // A sweep's default figures are chosen from its results (every state variable that
        // varies); a single run's section, each coordinate's phase plane.
        if (x.plots.empty() && x.sweep.empty())
          for (const auto& q : m_.coordinates) {
            plot phase;
            phase.x = q.name;
            phase.y = {q.name + "_dot"};
            x.plots.push_back(phase);
          }
      } else if (x.plots.empty()) {
        plot series;
        for (const auto& q : m_.coordinates) series.y.push_back(q.name);
        x.plots.push_back(series);
        for (const auto& q : m_.coordinates) {
          plot phase;
          phase.x = q.name;
          phase.y = {q.name + "_dot"};
          x.plots.push_back(phase);
        }
      }
      m_.experiments.push_back(std::move(x));
    }
  }

  std::string file_;
  model m_;
  polynomial_ring ring_;
  atom_rule velocity_rule_{[this](const GiNaC::ex& a) { return atom_velocity(a); }};
  std::map<std::string, std::pair<std::string, int>> declared_;  // name -> (kind, line)
};

}  // namespace

bool is_reserved_name(const std::string& name) { return !reserved_name_reason(name).empty(); }

bool is_identifier(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_';
  });
}

const std::vector<std::pair<std::string, std::vector<std::string>>>& model_file_keys() {
  static const std::vector<std::pair<std::string, std::vector<std::string>>> keys = {
      {"top level", {"name", "title", "description", "parameters", "coordinates", "controls", "lagrangian", "body",
                     "point", "forces", "outputs", "event", "expect", "experiment"}},
      {"parameter", {"value", "unit"}},
      {"coordinate", {"initial", "velocity", "unit"}},
      {"control", {"initial", "unit"}},
      {"lagrangian", {"L", "T", "V", "gravity"}},
      {"body", {"name", "mass", "position"}},
      {"point", {"name", "position", "from"}},
      {"forces", {"dissipation"}},  // and one key per coordinate
      {"event", {"name", "when", "direction", "if", "reset", "set", "impact", "terminal", "move"}},
      {"impact", {"restitution"}},
      {"move", {"duration"}},
      {"expect", {"what", "value", "source", "expected", "where", "given", "note"}},
      {"experiment", {"name", "title", "parameters", "initial", "t_end", "sample_dt", "rtol", "atol", "method", "plots",
                      "sweep", "poincare", "transient"}},
      {"plot", {"x", "y", "title"}},
  };
  return keys;
}

const std::vector<std::string>& keys_of(const std::string& section) {
  for (const auto& [name, keys] : model_file_keys())
    if (name == section) return keys;
  throw std::logic_error("no key section '" + section + "'");
}

model parse_model(const std::string& text, const std::string& file) {
  return reader(file).read(text);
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

}  // namespace elgen
