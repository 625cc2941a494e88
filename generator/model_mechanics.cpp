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
#include "model_reader.hpp"
#include "names.hpp"
#include "polynomial.hpp"

namespace elgen::reading {
namespace {

class mechanics_reader : section_reader {
 public:
  using section_reader::section_reader;
  mechanics_reader(const mechanics_reader&) = delete;  // velocity_rule_ refers to this reader
  mechanics_reader& operator=(const mechanics_reader&) = delete;

  void read(const toml_node& root) {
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
  }

 private:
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
      fail(line, item,
           "a name must be an identifier (letters, digits, '_', not starting with a "
           "digit)");
    if (name.back() == '_') fail(line, item, "names ending in '_' are reserved for generated code");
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
          if (key == "value")
            p.value = number(*entry, "parameter '" + name + "'", "default"), has_value = true;
          else if (key == "unit")
            p.unit = unit_text(*entry, "parameter '" + name + "'");
          else
            fail(line_of(*entry), "parameter '" + name + "'", unknown_key(key, keys_of("parameter")));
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
    const std::string u = v.as_string();
    if (u.empty() || u.size() > 24) fail(line_of(v), item, "'unit' must have 1 to 24 characters");
    for (unsigned char c : u)
      if (c < 0x20 || c == 0x7F || std::string("\\\"'`$|<>&{}_@~#").find(static_cast<char>(c)) != std::string::npos)
        fail(line_of(v), item,
             "'unit' may not contain control characters or any of \\ \" ' ` $ | < > & { } _ @ ~ # (write powers as "
             "m/s^2)");
    return u;
  }

  // `x = 0.3` or `x = { initial = 0.3, velocity = 0, unit = "rad" }`
  void read_state_entry(const toml_value& v, const std::string& item, bool with_velocity, double& initial,
                        double& velocity, std::string& unit) {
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
        fail(line_of(*entry), item, unknown_key(key, keys_of(with_velocity ? "coordinate" : "control")));
    }
  }

  void read_coordinates(const toml_value& root) {
    const toml_value* coords = table_at(root, "coordinates");
    if (!coords || coords->as_table().empty())
      fail(coords ? line_of(*coords) : 1, "[coordinates]", "a model needs at least one generalized coordinate");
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
      c.u_dddot = GiNaC::realsymbol(name + "_dddot");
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
                   (suffix == std::string("_dot") ? "velocity" : "acceleration") + " of " + kind + " '" + base + "'");
      }
    };
    for (const auto& c : m_.coordinates) check(c.name, "coordinate");
    for (const auto& c : m_.controls) check(c.name, "control");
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
    const std::map<std::string, const toml_value*> given = lagrangian_keys(lag);
    check_lagrangian_form(given, lag, has_bodies);
    const bool has_V = given.count("V");
    if (given.count("L")) {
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
    if (given.count("T")) {
      m_.form = lagrangian_form::kinetic_potential;
      m_.kinetic = expression(*given.at("T"), "[lagrangian] T", true);
      m_.potential = V;
      m_.lagrangian = m_.kinetic - m_.potential;
      m_.lagrangian_text.push_back("T = " + value_text(*given.at("T")));
      m_.lagrangian_text.push_back("V = " + (has_V ? value_text(*given.at("V")) : std::string("0")));
      return;
    }
    read_bodies(root, given, V);
  }

  // [lagrangian]'s keys, each one checked.
  std::map<std::string, const toml_value*> lagrangian_keys(const toml_value* lag) {
    std::map<std::string, const toml_value*> given;
    if (!lag) return given;
    m_.lagrangian_line = line_of(*lag);
    for (const auto& [key, value] : in_file_order(*lag)) {
      if (!accepts("lagrangian", key))
        fail(line_of(*value), "[lagrangian] " + key,
             "unknown key" + key_suggestion(key, keys_of("lagrangian")) +
                 "; expected L, or T and V, or gravity (with [[body]])");
      given[key] = value;
    }
    return given;
  }

  // One form of the Lagrangian: L, or T and V, or [[body]] masses (with V added).
  void check_lagrangian_form(const std::map<std::string, const toml_value*>& given, const toml_value* lag,
                             bool has_bodies) const {
    auto line_at = [&](const std::string& key) { return line_of(*given.at(key)); };
    const bool has_L = given.count("L"), has_T = given.count("T"), has_V = given.count("V");
    if (!has_L && !has_T && !has_bodies)
      fail(lag ? m_.lagrangian_line : 1, "[lagrangian]",
           "missing Lagrangian: give L = \"...\", or T = \"...\" and V = \"...\", or [[body]] "
           "point masses");
    if (has_L && (has_T || has_V))
      fail(line_at(has_T ? "T" : "V"), "[lagrangian]", "conflicting Lagrangian: L is given, so T and V must not be");
    if (has_L && has_bodies)
      fail(line_at("L"), "[lagrangian]", "conflicting Lagrangian: L is given and [[body]] masses too; use one of them");
    if (has_T && has_bodies)
      fail(line_at("T"), "[lagrangian]",
           "conflicting Lagrangian: [[body]] masses give T, so T must not be given (V adds a "
           "potential)");
    if (given.count("gravity") && !has_bodies)
      fail(line_at("gravity"), "[lagrangian] gravity", "gravity applies to [[body]] masses only");
  }

  // Point masses: T and V from their positions, gravity along the last component.
  void read_bodies(const toml_value& root, const std::map<std::string, const toml_value*>& given, const GiNaC::ex& V) {
    m_.form = lagrangian_form::bodies;
    const toml_value& bodies = root.at("body");
    if (!bodies.is_array()) fail(line_of(bodies), "[[body]]", "must be an array of tables ([[body]])");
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
      GiNaC::ex speed2 = 0;
      body bd = read_body(b, ++index, dimension, speed2);
      T += bd.mass * speed2 / 2;
      Vb += bd.mass * m_.gravity * bd.position.back();
      m_.bodies.push_back(std::move(bd));
    }
    if (m_.bodies.empty()) fail(line_of(bodies), "[[body]]", "no point masses are given");
    m_.kinetic = T;
    m_.potential = Vb + V;
    m_.lagrangian = m_.kinetic - m_.potential;
    if (given.count("V")) m_.lagrangian_text.push_back("V = " + value_text(*given.at("V")) + " (added)");
  }

  // One [[body]]: mass and a position of 2 or 3 components (as many as the first body's), and
  // the square of its speed.
  body read_body(const toml_value& b, int index, std::size_t& dimension, GiNaC::ex& speed2) {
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
    if (!pos.is_array()) fail(line_of(pos), item, "'position' must be an array of 2 or 3 expressions");
    const auto& comps = pos.as_array();
    if (comps.size() != 2 && comps.size() != 3)
      fail(line_of(pos), item + " position",
           "has " + std::to_string(comps.size()) + " components; a position has 2 or 3 (the last one is up)");
    if (dimension != 0 && comps.size() != dimension)
      fail(line_of(pos), item + " position",
           "has " + std::to_string(comps.size()) + " components, but body 1 has " + std::to_string(dimension) +
               "; all bodies live in the same space");
    dimension = comps.size();
    for (std::size_t k = 0; k < comps.size(); ++k) {
      const GiNaC::ex r = expression(comps[k], item + " position[" + std::to_string(k) + "]", false);
      bd.position.push_back(r);
      bd.position_text.push_back(comps[k].is_string() ? comps[k].as_string() : value_text(comps[k]));
      const GiNaC::ex v = time_derivative_of_position(r);
      speed2 += v * v;
    }
    return bd;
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
        fail(line_of(v.at("name")), item,
             "the name '" + p.name + "' is already taken (by a body, a point or the pivot)");
      p.from = string_at(v, "from", item + " from", false);
      if (!p.from.empty() && !names.count(p.from))
        fail(line_of(v.at("from")), item,
             "'from' names '" + p.from + "', which is no earlier point or body" +
                 key_suggestion(p.from, std::vector<std::string>(names.begin(), names.end())));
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
        const bool is_control =
            std::any_of(m_.controls.begin(), m_.controls.end(), [&](const control& c) { return c.name == named; });
        fail(line_of(*value), "[forces] " + key,
             is_control ? "'" + key +
                              "' is a control: it is prescribed, so a force on it has "
                              "no effect"
                        : "'" + key +
                              "' is not a coordinate; [forces] holds 'dissipation' and "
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

  polynomial_ring ring_;
  atom_rule velocity_rule_{[this](const GiNaC::ex& a) { return atom_velocity(a); }};
  std::map<std::string, std::pair<std::string, int>> declared_;  // name -> (kind, line)
};

}  // namespace

void read_mechanics(const std::string& file, model& m, const toml_node& root) { mechanics_reader(file, m).read(root); }

}  // namespace elgen::reading
