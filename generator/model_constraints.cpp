// [[constraint]]: the forces that hold a parameter or a control (a rope's length) at its value.
// The force is derived (constraints.hpp) from the model with it relaxed into a coordinate, which
// needs the relaxed kinetic energy: the model's [[body]] positions give it, or a model whose L is
// a string gives the relaxed form as the constraint's `lagrangian`.
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "model_error.hpp"
#include "model_reader.hpp"
#include "polynomial.hpp"

namespace elgen::reading {
namespace {

class constraints_reader : section_reader {
 public:
  using section_reader::section_reader;

  void read(const toml_value& root) {
    if (!root.contains("constraint")) return;
    const toml_value& all = root.at("constraint");
    if (!all.is_array()) fail(line_of(all), "[[constraint]]", "must be an array of tables ([[constraint]])");
    std::set<std::string> names;
    int index = 0;
    for (const toml_value& c : all.as_array()) {
      ++index;
      if (!c.is_table()) fail(line_of(c), "constraint " + std::to_string(index), "must be a table");
      m_.constraints.push_back(read_one(c, index, names));
    }
  }

 private:
  constraint read_one(const toml_value& c, int index, std::set<std::string>& names) {
    constraint k;
    k.line = line_of(c);
    const std::string numbered = "constraint " + std::to_string(index);
    k.name = string_at(c, "name", numbered + " name", false);
    if (k.name.empty()) fail(k.line, numbered, "'name' is required (the force's name)");
    const std::string item = "constraint '" + k.name + "'";
    for (const auto& [key, value] : in_file_order(c))
      if (!accepts("constraint", key)) fail(line_of(*value), item, unknown_key(key, keys_of("constraint")));
    read_name(c, item, k, names);
    read_relax(c, item, k);
    if (c.contains("unilateral")) {
      const toml_value& u = c.at("unilateral");
      if (!u.is_boolean()) fail(line_of(u), item, "'unilateral' must be true (a rope) or false (a rod)");
      k.unilateral = u.as_boolean();
    }
    if (c.contains("restitution")) read_restitution(c.at("restitution"), item, k);
    return k;
  }

  // An identifier of its own: a trajectory column beside the model's names.
  void read_name(const toml_value& c, const std::string& item, const constraint& k, std::set<std::string>& names) {
    const int line = line_of(c.at("name"));
    if (!is_identifier(k.name)) fail(line, item, "a constraint's name must be an identifier");
    if (is_reserved_name(k.name)) fail(line, item, "'" + k.name + "' is a reserved name");
    if (const std::string kind = declared_kind(k.name); !kind.empty())
      fail(line, item, "the name is already the " + kind + " '" + k.name + "' (the force is a column of its own)");
    if (is_builtin_column(k.name)) fail(line, item, "'" + k.name + "' is a trajectory column already");
    if (!names.insert(k.name).second) fail(line, item, "duplicate constraint name");
  }

  // `relax`: a parameter or a control that occurs in a [[body]] position (the positions say how
  // the kinetic energy depends on its rate once it moves).
  void read_relax(const toml_value& c, const std::string& item, constraint& k) {
    k.relax = string_at(c, "relax", item + " relax", false);
    if (!c.contains("relax"))
      fail(line_of(c), item, "'relax' is required: the parameter or control the constraint holds");
    const int line = line_of(c.at("relax"));
    const std::string kind = declared_kind(k.relax);
    if (kind != "parameter" && kind != "control") {
      std::vector<std::string> names;
      for (const auto& p : m_.parameters) names.push_back(p.name);
      for (const auto& u : m_.controls) names.push_back(u.name);
      fail(line, item,
           "'relax' must name a parameter or a control; '" + k.relax + "' is " +
               (kind.empty() ? "not declared" : "a " + kind) + key_suggestion(k.relax, names));
    }
    k.relaxed = m_.table.at(k.relax);
    if (m_.form != lagrangian_form::bodies) {
      read_relaxed_lagrangian(c, item, k);
      return;
    }
    if (c.contains("lagrangian"))
      fail(line_of(c.at("lagrangian")), item,
           "'lagrangian' is for a model whose Lagrangian is a string; the [[body]] positions give the relaxed form");
    bool occurs = false;
    for (const body& b : m_.bodies)
      for (const GiNaC::ex& x : b.position) occurs = occurs || x.has(k.relaxed);
    if (!occurs) fail(line, item, "'" + k.relax + "' occurs in no [[body]] position, so holding it takes no force");
  }

  // `lagrangian` of a model whose L is a string: L with `relax` free, in `relax` and `<relax>_dot`.
  // It must read the rate, and differ from the model's L (at the rate 0 for a parameter) only by
  // terms without the coordinates, so that it moves them as the model does.
  void read_relaxed_lagrangian(const toml_value& c, const std::string& item, constraint& k) {
    const std::string rate_name = k.relax + "_dot";
    if (!c.contains("lagrangian"))
      fail(line_of(c.at("relax")), item,
           "the Lagrangian is written as a string, which does not say how it depends on '" + rate_name + "' once '" +
               k.relax + "' is relaxed: give it as 'lagrangian' (L with " + k.relax +
               " free to move), or write the model with [[body]] masses whose positions contain it");
    const control* u = nullptr;
    for (const control& x : m_.controls)
      if (x.name == k.relax) u = &x;
    k.rate = u ? GiNaC::ex(u->u_dot) : GiNaC::ex(GiNaC::realsymbol(rate_name));
    const bool added = !m_.table.count(rate_name);
    if (added) m_.table[rate_name] = k.rate;
    const toml_value& v = c.at("lagrangian");
    k.lagrangian_text = v.is_string() ? v.as_string() : value_text(v);
    k.lagrangian = expression(v, item + " lagrangian", true);
    if (added) m_.table.erase(rate_name);
    const int line = line_of(v);
    if (!k.lagrangian.has(k.rate))
      fail(line, item, "'lagrangian' must contain '" + rate_name + "' (how L depends on the rate of " + k.relax + ")");
    GiNaC::ex difference = k.lagrangian - m_.lagrangian;
    if (!u) difference = difference.subs(k.rate == 0);
    for (const coordinate& q : m_.coordinates)
      for (const GiNaC::ex& x : {GiNaC::ex(q.q), GiNaC::ex(q.q_dot)})
        if (!simplify_trigonometry(GiNaC::normal(difference.diff(GiNaC::ex_to<GiNaC::symbol>(x)))).is_zero())
          fail(line, item,
               "'lagrangian' must be the model's L" + std::string(u ? "" : " at " + rate_name + " = 0") +
                   " up to terms without the coordinates; it differs by a term in '" +
                   GiNaC::ex_to<GiNaC::symbol>(x).get_name() + "'");
  }

  void read_restitution(const toml_value& v, const std::string& item, constraint& k) {
    k.restitution = expression(v, item + " restitution", false);
    const std::optional<double> r = at_defaults(m_, k.restitution);
    if (!r) fail(line_of(v), item, "the restitution must be an expression of the parameters, not of the state or t");
    if (!(*r >= 0 && *r <= 1))
      fail(line_of(v), item,
           "the restitution is " + value_text(v) + " = " + std::to_string(*r) +
               " at the parameters' defaults; it must lie in [0, 1]");
  }
};

}  // namespace

void read_constraints(const std::string& file, model& m, const toml_node& root) {
  constraints_reader(file, m).read(root);
}

}  // namespace elgen::reading
