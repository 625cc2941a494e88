#pragma once
// Reading a model file, part by part (parse_model, in model_reader.cpp, puts them together in
// this order):
//   mechanics     name, title, description, [parameters], [coordinates], [controls], the
//                 Lagrangian ([lagrangian] or [[body]] and [[point]]), [forces], [outputs]
//   events        [[event]]: guards, directions, conditions, effects
//   constraints   [[constraint]]: the forces that hold a parameter (a rope's length) at its value
//   expectations  [[expect]]: the hand-derived results `elgen check` compares
//   experiments   [[experiment]]: runs, sweeps, sections and their plots
// Each part has its reader, which shares with the others only the context below: the file's
// name, the model read so far, and the vocabulary every part's messages and values are read with.
// The TOML itself is read by toml_document.hpp.

#include <ginac/ginac.h>

#include <optional>
#include <string>
#include <vector>

#include "model.hpp"
#include "toml_document.hpp"

namespace elgen::reading {

using toml_value = toml_node;

// The context of every section reader.
class section_reader {
 public:
  section_reader(const std::string& file, model& m) : file_(file), m_(m) {}

 protected:
  // A model_error at `line`, naming `item` and the `rule` it breaks.
  [[noreturn]] void fail(int line, const std::string& item, const std::string& rule) const;
  // The string at `key` of `table` (empty when absent and not `required`).
  std::string string_at(const toml_node& table, const std::string& key, const std::string& item, bool required);
  // A number, or a constant expression such as "Pi/4", as `what` of `item`.
  double number(const toml_node& v, const std::string& item, const std::string& what);
  // The value on one line, as written ("..." for a string).
  static std::string value_text(const toml_node& v);
  // An expression of the model's symbols (without velocities where `allow_velocities` is false).
  GiNaC::ex expression(const toml_node& v, const std::string& item, bool allow_velocities);
  // Whether `c` names a coordinate, a velocity or a control.
  bool is_state_variable(const std::string& c) const;
  // What the model declared `name` as: "parameter", "coordinate", "control", "output", or empty.
  std::string declared_kind(const std::string& name) const;

  const std::string& file_;
  model& m_;
};

// The value of a constant expression of the parameters at their defaults, if it has one (none
// where it reads the state or t).
std::optional<double> at_defaults(const model& m, const GiNaC::ex& e);

// The trajectory columns that are not the model's own names: time, energy, contact_force.
bool is_builtin_column(const std::string& name);

// Whether `section` (a key of model_file_keys) accepts `key`.
bool accepts(const std::string& section, const std::string& key);
// " (did you mean 'initial'?)" for a key near one of `expected`.
std::string key_suggestion(const std::string& key, const std::vector<std::string>& expected);
// The rule broken by an unknown key: the nearest expected key, then every expected key.
std::string unknown_key(const std::string& key, const std::vector<std::string>& expected,
                        const std::string& where = "");

// The parts, each read into `m` (in this order: each may use what the ones before read).
void read_mechanics(const std::string& file, model& m, const toml_node& root);
void read_events(const std::string& file, model& m, const toml_node& root);
void read_constraints(const std::string& file, model& m, const toml_node& root);
void read_expectations(const std::string& file, model& m, const toml_node& root);
void read_experiments(const std::string& file, model& m, const toml_node& root);

}  // namespace elgen::reading
