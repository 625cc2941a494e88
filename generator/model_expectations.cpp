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

namespace elgen::reading {
namespace {

class expectations_reader : section_reader {
 public:
  using section_reader::section_reader;

  void read(const toml_node& root) { read_expectations(root); }

 private:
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
          if (const std::string kind = declared_kind(name); !kind.empty())
            fail(line_of(*value), item,
                 "'where' name '" + name + "' is already the model's " + kind + " '" + name +
                     "'; pick another local name");
          if (!value->is_string())
            fail(line_of(*value), item, "'where' value of '" + name + "' must be an expression in a string");
          x.where.emplace_back(name, value->as_string());
        }
      }
      read_order(e, item, x);
      if (e.contains("given")) {
        const toml_value& g = e.at("given");
        if (!g.is_table()) fail(line_of(g), item, "'given' must be a table, e.g. given = { length = \"l - h\" }");
        for (const auto& [name, value] : in_file_order(g)) {
          if (!is_state_variable(name) && !(x.order > 0 && declared_kind(name) == "parameter"))
            fail(line_of(*value), item,
                 "'given' names '" + name + "', which is not a coordinate, velocity or control" +
                     (declared_kind(name) == "parameter" ? " (a parameter only with order = { eps = N })" : ""));
          if (!value->is_string())
            fail(line_of(*value), item, "'given' value of '" + name + "' must be an expression in a string");
          x.given.emplace_back(name, value->as_string());
        }
      }
      read_about(e, item, x);
      m_.expectations.push_back(std::move(x));
    }
  }

  // `order = { eps = N }`: one name of the entry's own (an identifier that is not the model's) and a
  // positive integer N.
  void read_order(const toml_value& e, const std::string& item, expectation& x) {
    if (!e.contains("order")) return;
    const toml_value& o = e.at("order");
    if (!o.is_table() || o.as_table().size() != 1)
      fail(line_of(o), item, "'order' must be a table of one name, e.g. order = { eps = 2 } (agrees to O(eps^2))");
    for (const auto& [name, value] : in_file_order(o)) {
      if (!is_identifier(name) || is_reserved_name(name))
        fail(line_of(*value), item, "'order' name '" + name + "' must be an identifier that is not reserved");
      if (const std::string kind = declared_kind(name); !kind.empty())
        fail(line_of(*value), item, "'order' name '" + name + "' is already the model's " + kind);
      if (!value->is_integer() || value->as_integer() < 1 || value->as_integer() > 8)
        fail(line_of(*value), item, "'order' of '" + name + "' must be an integer from 1 to 8");
      x.order_name = name;
      x.order = static_cast<int>(value->as_integer());
    }
    if (x.what == "frequencies" || x.what == "statement")
      fail(line_of(o), item, "'order' is for a derived expression or equation, not for " + x.what);
  }

  // `about` of a frequencies entry: the equilibrium, each value a number or an expression of the
  // parameters in a string; required there and nowhere else.
  void read_about(const toml_value& e, const std::string& item, expectation& x) {
    const bool frequencies = x.what == "frequencies";
    if (!e.contains("about")) {
      if (frequencies)
        fail(line_of(e), item,
             "what = \"frequencies\" needs about = { q = value, ... }: the equilibrium the small oscillations are "
             "about");
      return;
    }
    const toml_value& a = e.at("about");
    if (!frequencies) fail(line_of(a), item, "'about' is for what = \"frequencies\" (the equilibrium)");
    if (!a.is_table()) fail(line_of(a), item, "'about' must be a table, e.g. about = { theta = 0 }");
    for (const auto& [name, value] : in_file_order(a)) {
      bool known = false;
      for (const auto& c : m_.coordinates) known = known || c.name == name;
      for (const auto& c : m_.controls) known = known || c.name == name;
      if (!known) fail(line_of(*value), item, "'about' names '" + name + "', which is not a coordinate or a control");
      if (!value->is_string() && !value->is_integer() && !value->is_floating())
        fail(line_of(*value), item, "'about' value of '" + name + "' must be a number or an expression in a string");
      x.about.emplace_back(name, value->is_string() ? value->as_string() : value_text(*value));
    }
  }
};

}  // namespace

void read_expectations(const std::string& file, model& m, const toml_node& root) {
  expectations_reader(file, m).read(root);
}

}  // namespace elgen::reading
