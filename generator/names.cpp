#include "names.hpp"

#include <algorithm>
#include <set>

namespace elgen {
namespace {

// Time, constants and functions of expressions; columns of elsim's files; namespaces of the
// generated code.
const std::set<std::string>& model_file_names() {
  static const std::set<std::string> names = {"t",
                                              "Pi",
                                              "Euler",
                                              "Catalan",
                                              "I",
                                              "dt",
                                              "sin",
                                              "cos",
                                              "tan",
                                              "exp",
                                              "log",
                                              "sqrt",
                                              "abs",
                                              "asin",
                                              "acos",
                                              "atan",
                                              "atan2",
                                              "sinh",
                                              "cosh",
                                              "tanh",
                                              "asinh",
                                              "acosh",
                                              "atanh",
                                              "pow",
                                              "time",
                                              "energy",
                                              "contact_force",
                                              "event",
                                              "index",
                                              "energy_before",
                                              "energy_after",
                                              "zeno_impacts",
                                              "zeno_remainder",
                                              "outcome",
                                              "events",
                                              "std",
                                              "elgen",
                                              "elsim",
                                              "Eigen"};
  return names;
}

// C++ keywords up to C++20, alternative tokens, and GCC's keywords in the GNU dialect.
const std::set<std::string>& keywords() {
  static const std::set<std::string> names = {
      "alignas", "alignof", "and", "and_eq", "asm", "auto", "bitand", "bitor", "bool", "break", "case", "catch", "char",
      "char8_t", "char16_t", "char32_t", "class", "compl", "concept", "const", "consteval", "constexpr", "constinit",
      "const_cast", "continue", "co_await", "co_return", "co_yield", "decltype", "default", "delete", "do", "double",
      "dynamic_cast", "else", "enum", "explicit", "export", "extern", "false", "float", "for", "friend", "goto", "if",
      "inline", "int", "long", "mutable", "namespace", "new", "noexcept", "not", "not_eq", "nullptr", "operator", "or",
      "or_eq", "private", "protected", "public", "register", "reinterpret_cast", "requires", "return", "short",
      "signed", "sizeof", "static", "static_assert", "static_cast", "struct", "switch", "template", "this",
      "thread_local", "throw", "true", "try", "typedef", "typeid", "typename", "union", "unsigned", "using", "virtual",
      "void", "volatile", "wchar_t", "while", "xor", "xor_eq",
      // GNU dialect, and identifiers with a special meaning
      "typeof", "restrict", "final", "override", "import", "module"};
  return names;
}

// Macros of the C and C++ libraries that any platform may define, beside those the compiler gave
// (compiler_macro_names): the generated code must also compile elsewhere.
const std::set<std::string>& portable_macros() {
  static const std::set<std::string> names = {"NULL",
                                              "NDEBUG",
                                              "errno",
                                              "assert",
                                              "EOF",
                                              "INFINITY",
                                              "NAN",
                                              "HUGE_VAL",
                                              "stdin",
                                              "stdout",
                                              "stderr",
                                              "EXIT_SUCCESS",
                                              "EXIT_FAILURE",
                                              "RAND_MAX",
                                              "FP_NAN",
                                              "FP_INFINITE",
                                              "FP_ZERO",
                                              "FP_SUBNORMAL",
                                              "FP_NORMAL",
                                              "M_E",
                                              "M_LOG2E",
                                              "M_LOG10E",
                                              "M_LN2",
                                              "M_LN10",
                                              "M_PI",
                                              "M_PI_2",
                                              "M_PI_4",
                                              "M_1_PI",
                                              "M_2_PI",
                                              "M_2_SQRTPI",
                                              "M_SQRT2",
                                              "M_SQRT1_2",
                                              "offsetof",
                                              "setjmp",
                                              "va_arg",
                                              "va_start",
                                              "va_end",
                                              "va_copy",
                                              "linux",
                                              "unix",
                                              "i386",
                                              "major",
                                              "minor",
                                              "min",
                                              "max",
                                              "DEBUG",
                                              "EIGEN_DEFAULT_DENSE_INDEX_TYPE"};
  return names;
}

const std::vector<std::string> built_macros = [] {
  std::vector<std::string> names = {
#include "reserved_macros.inc"
  };
  std::sort(names.begin(), names.end());
  return names;
}();

bool reserved_for_implementation(const std::string& name) {
  return name.front() == '_' || name.find("__") != std::string::npos;
}

}  // namespace

const std::vector<std::string>& generated_member_names() {
  static const std::vector<std::string> names = {"accelerations",
                                                 "control_coupling",
                                                 "control_names",
                                                 "coordinate_names",
                                                 "cyclic_coordinates",
                                                 "default_controls",
                                                 "default_parameters",
                                                 "default_state",
                                                 "energy",
                                                 "event_can_stick",
                                                 "event_condition",
                                                 "event_configuration",
                                                 "event_configuration_closed_form",
                                                 "event_configuration_jumps",
                                                 "event_controls",
                                                 "event_directions",
                                                 "event_guard_moves",
                                                 "event_has_condition",
                                                 "event_has_impact",
                                                 "event_has_move",
                                                 "event_has_reset",
                                                 "event_has_set",
                                                 "event_is_observer",
                                                 "event_move_duration",
                                                 "event_names",
                                                 "event_reset",
                                                 "event_restitution",
                                                 "event_terminal",
                                                 "forcing",
                                                 "forcing_moving",
                                                 "guard_curvature",
                                                 "guard_gradient",
                                                 "guard_jacobian",
                                                 "guard_rates",
                                                 "guard_rates_read_accelerations",
                                                 "guard_scales",
                                                 "guards",
                                                 "has_accelerations",
                                                 "has_linearization",
                                                 "is_autonomous",
                                                 "mass_matrix",
                                                 "mass_matrix_and_forcing",
                                                 "model_file",
                                                 "model_hash",
                                                 "momenta",
                                                 "n_constraints",
                                                 "n_controls",
                                                 "n_coordinates",
                                                 "n_cyclic",
                                                 "n_events",
                                                 "n_outputs",
                                                 "n_parameters",
                                                 "n_state",
                                                 "name",
                                                 "output_names",
                                                 "outputs",
                                                 "parameter_names",
                                                 "residual",
                                                 "residual_jacobian",
                                                 "residual_parameter_jacobian",
                                                 "residual_time_derivative",
                                                 "title",
                                                 "velocity_names",
                                                 "models",
                                                 "generated"};
  return names;
}

const std::vector<std::string>& compiler_macro_names() { return built_macros; }

std::string reserved_name_reason(const std::string& name) {
  const std::string quoted = "'" + name + "' is reserved (";
  if (name.empty()) return "";
  if (reserved_for_implementation(name))
    return quoted + "names starting with '_' or containing '__' belong to the C++ compiler and its library)";
  if (keywords().count(name)) return quoted + "a C++ keyword)";
  if (model_file_names().count(name)) return quoted + "a function, constant or column name)";
  const auto& members = generated_member_names();
  if (std::find(members.begin(), members.end(), name) != members.end()) return quoted + "a name of the generated code)";
  if (portable_macros().count(name) || std::binary_search(built_macros.begin(), built_macros.end(), name))
    return quoted + "a macro of the C++ compiler or library: the generated code would not compile)";
  return "";
}

}  // namespace elgen
