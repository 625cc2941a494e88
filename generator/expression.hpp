#pragma once
// Parsing of model expressions: GiNaC's parser with one strict symbol table per model, and
// decimal literals read exactly (0.5 -> 1/2), so that derivations stay exact.

#include <ginac/ginac.h>

#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "elgen/runtime/names.hpp"

namespace elgen {

// Raised when an expression does not parse or names an unknown symbol; the message is meant
// for users ("unknown symbol 'z'", "does not parse: unexpected token '*'").
class expression_error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Rewrites every decimal literal of `text` as an exact rational in parentheses:
// "0.659*x" -> "(659/1000)*x", "1e-3" -> "(1/1000)". Integers are left alone.
std::string exact_decimals(const std::string& text);

// Limits of what is read: a parser depth above max_nesting, and integer powers above max_power
// (x^n expands by repeated multiplication). The depth counts what GiNaC's recursive-descent parser
// recurses on: each open parenthesis, and each sign in front of an operand ("-x", "a*-b", "z+-z"),
// which it parses as the sign of all the rest of its parentheses (expression_depth).
inline constexpr int max_nesting = 200;
inline constexpr long max_power = 1000;

// Refuses, with a message, what the parsers must never see: empty calls (f(), on which GiNaC's
// parser crashes), nesting deeper than max_nesting, integer powers above max_power.
void check_expression_text(const std::string& text);

// The deepest the parser recurses on `text`, in the units max_nesting counts.
int expression_depth(const std::string& text);

// The functions a model may use (each has a C++ counterpart in generated code).
const std::vector<std::string>& supported_functions();

// Parses `text` with the symbols of `table` only (strict: an unknown name is an error).
GiNaC::ex parse_expression(const std::string& text, const GiNaC::symtab& table);

// The exact rational value of a decimal string such as "-0.5" or "2.5e-3".
GiNaC::numeric exact_decimal(const std::string& text);

// The numeric value of a constant expression (no symbols left after substitution), or throws.
double to_double(const GiNaC::ex& value);

// The value of `e` in double precision with the symbols' values given, computed directly on
// the expression tree (no substitution, no GiNaC objects built); nothing when `e` has a symbol
// without a value, a function this evaluator does not know or a value that is not real.
using symbol_values = std::map<GiNaC::ex, double, GiNaC::ex_is_less>;
std::optional<double> evaluate(const GiNaC::ex& e, const symbol_values& values);

// "Did you mean ...?" suggestions (shared with the command lines).
using runtime::edit_distance;
using runtime::nearest_name;

}  // namespace elgen
