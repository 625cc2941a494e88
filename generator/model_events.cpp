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
#include "polynomial.hpp"

namespace elgen::reading {
namespace {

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

class events_reader : section_reader {
 public:
  using section_reader::section_reader;

  void read(const toml_node& root) { read_events(root); }

 private:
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
          if (trim(side).empty()) fail(line, item, "\"" + text + "\": the " + name + " side of '" + op + "' is empty");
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
      m_.events.push_back(read_event(e, index, names));
    }
  }

  // One [[event]], key by key in the order of its rules.
  event read_event(const toml_value& e, int index, std::set<std::string>& names) {
    event ev;
    ev.line = line_of(e);
    ev.name = e.contains("name") ? string_at(e, "name", "event " + std::to_string(index) + " name", true) : "";
    if (ev.name.empty()) fail(ev.line, "event " + std::to_string(index), "'name' is required");
    if (!is_identifier(ev.name))
      fail(line_of(e.at("name")), "event '" + ev.name + "'", "an event name must be an identifier");
    if (!names.insert(ev.name).second) fail(line_of(e.at("name")), "event '" + ev.name + "'", "duplicate event name");
    const std::string item = "event '" + ev.name + "'";
    for (const auto& [key, value] : in_file_order(e)) {
      if (!accepts("event", key)) fail(line_of(*value), item, unknown_key(key, keys_of("event")));
    }
    read_guard(e, item, ev);
    read_direction(e, item, ev);
    if (e.contains("if")) {
      const std::string c = string_at(e, "if", item + " if", true);
      ev.has_condition = true;
      ev.condition_text = c;
      ev.when = parse_condition(c, line_of(e.at("if")), item + " if");
    }
    read_resets_and_sets(e, item, ev);
    if (e.contains("impact")) read_impact(e, item, ev);
    if (e.contains("move")) read_move(e.at("move"), item, ev);
    if (e.contains("terminal")) {
      const toml_value& term = e.at("terminal");
      if (!term.is_boolean()) fail(line_of(term), item, "'terminal' must be true or false");
      ev.terminal = term.as_boolean();
    }
    return ev;
  }

  // `when`: required, and reading the state or t (a constant never crosses zero).
  void read_guard(const toml_value& e, const std::string& item, event& ev) {
    if (!e.contains("when")) fail(ev.line, item, "'when' (the guard expression) is required");
    ev.guard = expression(e.at("when"), item + " when", true);
    bool reads_state = ev.guard.has(m_.t);
    for (const auto& c : m_.coordinates) reads_state = reads_state || ev.guard.has(c.q) || ev.guard.has(c.q_dot);
    for (const auto& c : m_.controls) reads_state = reads_state || ev.guard.has(c.u) || ev.guard.has(c.u_dot);
    if (!reads_state)
      fail(line_of(e.at("when")), item,
           "the guard " + value_text(e.at("when")) +
               " is constant: it never crosses zero (a guard must read the state or t)");
    ev.guard_text = value_text(e.at("when"));
  }

  void read_direction(const toml_value& e, const std::string& item, event& ev) {
    if (!e.contains("direction")) return;
    const std::string d = string_at(e, "direction", item + " direction", true);
    if (d == "rising")
      ev.direction = crossing::rising;
    else if (d == "falling")
      ev.direction = crossing::falling;
    else if (d == "both")
      ev.direction = crossing::both;
    else
      fail(line_of(e.at("direction")), item, "direction '" + d + "' must be rising, falling or both");
  }

  // The entries of the table `key` ({ x = "..." }) in file order; none when it is absent.
  std::vector<std::pair<std::string, const toml_value*>> assignments(const toml_value& e, const std::string& key,
                                                                     const std::string& item) {
    std::vector<std::pair<std::string, const toml_value*>> out;
    if (!e.contains(key)) return out;
    const toml_value& t = e.at(key);
    if (!t.is_table()) fail(line_of(t), item, "'" + key + "' must be a table such as { x = \"...\" }");
    return in_file_order(t);
  }

  // `reset` names coordinates and velocities; `set` names controls.
  void read_resets_and_sets(const toml_value& e, const std::string& item, event& ev) {
    for (const auto& [name, value] : assignments(e, "reset", item)) {
      const long k = state_index(name);
      if (k < 0) {
        const bool is_control = control_index(name) >= 0;
        fail(line_of(*value), item,
             "'reset' names '" + name + "', which is not a coordinate or velocity" +
                 (is_control ? " (a control jumps with 'set')" : ""));
      }
      ev.reset.emplace_back(static_cast<std::size_t>(k), expression(*value, item + " reset " + name, true));
    }
    for (const auto& [name, value] : assignments(e, "set", item)) {
      const long k = control_index(name);
      if (k < 0) fail(line_of(*value), item, "'set' names '" + name + "', which is not a control");
      ev.set.emplace_back(static_cast<std::size_t>(k), expression(*value, item + " set " + name, true));
    }
  }

  // `impact`: a restitution in [0, 1] at the defaults, and a guard that gives the impulse a
  // direction (of the configuration, with no repeated factor).
  void read_impact(const toml_value& e, const std::string& item, event& ev) {
    const toml_value& imp = e.at("impact");
    if (!imp.is_table()) fail(line_of(imp), item, "'impact' must be a table { restitution = \"...\" }");
    for (const auto& [key, value] : in_file_order(imp))
      if (!accepts("impact", key)) fail(line_of(*value), item, unknown_key(key, keys_of("impact"), " in 'impact'"));
    if (!imp.contains("restitution")) fail(line_of(imp), item, "'impact' must be a table { restitution = \"...\" }");
    ev.has_impact = true;
    ev.restitution = expression(imp.at("restitution"), item + " impact restitution", false);
    if (const auto r = at_defaults(m_, ev.restitution); r && !(*r >= 0 && *r <= 1))
      fail(line_of(imp.at("restitution")), item,
           "the restitution is " + value_text(imp.at("restitution")) + " = " + std::to_string(*r) +
               " at the parameters' defaults; it must lie in [0, 1] (above 1 every impact adds energy)");
    const int when = line_of(e.at("when"));
    for (const auto& c : m_.coordinates)
      if (ev.guard.has(c.q_dot))
        fail(when, item, "an impact needs a guard of the configuration only, not of '" + c.name + "_dot'");
    bool of_configuration = false;
    for (const auto& c : m_.coordinates) of_configuration = of_configuration || ev.guard.has(c.q);
    if (!of_configuration)
      fail(when, item,
           "an impact needs a guard of the coordinates (its gradient is the direction of the impulse); "
           "this one depends on none");
    if (const auto [f, even] = repeated_factor(m_, ev.guard); !f.empty())
      fail(when, item,
           "the guard has the repeated factor " + f +
               ": its gradient vanishes where it is zero, so an impact "
               "there has no direction; write the factor once");
    if (!e.contains("direction"))
      ev.direction = side_kept(e, item, ev);
    else if (ev.direction == crossing::both)
      fail(line_of(e.at("direction")), item,
           "an impact forbids one side of its guard: direction \"both\" would let the body through it; write "
           "\"falling\" (the guard stays >= 0) or \"rising\" (it stays <= 0), or leave it out (the side the initial "
           "state is on)");
  }

  // An impact forbids one side of its guard: without a direction, the side the initial state is
  // not on (the model file's defaults, t = 0). Falling keeps g >= 0, rising keeps g <= 0.
  crossing side_kept(const toml_value& e, const std::string& item, const event& ev) const {
    const GiNaC::ex g = GiNaC::evalf(ev.guard.subs(initial_point(m_)));
    if (GiNaC::is_a<GiNaC::numeric>(g) && GiNaC::ex_to<GiNaC::numeric>(g).is_real()) {
      if (GiNaC::ex_to<GiNaC::numeric>(g).is_positive()) return crossing::falling;
      if (GiNaC::ex_to<GiNaC::numeric>(g).is_negative()) return crossing::rising;
    }
    fail(line_of(e.at("when")), item,
         "an impact without 'direction' keeps the side of its guard the initial state is on, but the guard " +
             value_text(e.at("when")) +
             " is zero there, or not a real number (at the defaults, t = 0): give direction = \"falling\" (the guard "
             "stays >= 0) or "
             "\"rising\" (it stays <= 0)");
  }

  // `move`: the positive duration of the event's set.
  void read_move(const toml_value& mv, const std::string& item, event& ev) {
    if (!mv.is_table() || !mv.contains("duration"))
      fail(line_of(mv), item, "'move' must be a table { duration = \"...\" }");
    for (const auto& [key, value] : in_file_order(mv))
      if (!accepts("move", key)) fail(line_of(*value), item, unknown_key(key, keys_of("move"), " in 'move'"));
    if (ev.set.empty()) fail(line_of(mv), item, "'move' gives the duration of a 'set'; this event sets no control");
    ev.has_move = true;
    ev.move_duration = expression(mv.at("duration"), item + " move duration", false);
    if (const auto d = at_defaults(m_, ev.move_duration); d && !(*d > 0))
      fail(line_of(mv.at("duration")), item,
           "the move's duration is " + std::to_string(*d) +
               " at the parameters' defaults; it must be positive "
               "(a sudden move is a 'set' without 'move')");
  }
};

}  // namespace

void read_events(const std::string& file, model& m, const toml_node& root) { events_reader(file, m).read(root); }

}  // namespace elgen::reading
