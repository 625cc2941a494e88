#pragma once
// `elgen check`: hand-derived results ([[expect]] entries) against the derivation.
// An expression agrees when it equals the derived one; an equation ("lhs = rhs", with dt(...)
// the total time derivative and q_ddot allowed) agrees when it holds identically on the derived
// dynamics (the accelerations substituted), so rearranged or rescaled forms agree. Agreement is
// decided symbolically where GiNaC can (normal forms after rewriting cos^2 as 1 - sin^2), else
// by evaluation at random points in CLN arbitrary precision; never in double precision.

#include <string>
#include <vector>

#include "euler_lagrange.hpp"
#include "events.hpp"
#include "model.hpp"

namespace elgen {

struct check_options {
  int points = 12;   // random points for the numerical decision
  long digits = 60;  // decimal digits of the evaluation
};

struct check_result {
  enum class verdict {
    agrees,                 // exactly, symbolically
    agrees_numerically,     // at random points in arbitrary precision (the symbolic path could not decide)
    agrees_up_to_factor,    // an equation times a factor that depends on the state: not the equation
    agrees_up_to_constant,  // an energy that differs by a constant (accepted)
    differs,
    vacuous,        // holds identically, with or without the dynamics (0 = 0)
    trivial,        // a conserved quantity that is constant, or conserved without the dynamics
    as_prescribed,  // restates what the model file prescribes (an explicit reset): nothing derived
    not_checked,
    error
  };
  std::string source, what, value, note;
  std::string location;  // "file:line" of the [[expect]] entry (empty for entries built in code)
  verdict outcome = verdict::error;
  bool expected_differs = false;
  std::string detail;  // the verdict as printed, e.g. "agrees numerically (12 points, 60 digits)"
  // For `differs`: a witness point, both values there and the simplest difference found.
  std::string point, hand_value, derived_value, difference;
  std::vector<std::pair<std::string, double>> witness;  // the point, name -> value
  std::string factor;                                   // the factor c of "hand - c * derived" or "up to the factor c"
  bool equation = false;  // an equation compared by its residual (left - right), the derived one's 0

  // Counted as a mistake (exit status 1) unless marked expected.
  bool unexpected() const {
    return (outcome == verdict::differs || outcome == verdict::error || outcome == verdict::vacuous ||
            outcome == verdict::trivial || outcome == verdict::agrees_up_to_factor) &&
           !expected_differs;
  }
  bool agreeing() const {
    return outcome == verdict::agrees || outcome == verdict::agrees_numerically ||
           outcome == verdict::agrees_up_to_constant;
  }
};

// The machine-readable name of a verdict: agrees, agrees_numerically, agrees_up_to_factor, ...
const char* status_name(check_result::verdict v);

// The kinds an [[expect]] `what` may name, with their number of dotted parts.
const std::vector<std::pair<std::string, std::size_t>>& expectation_kinds();

std::vector<check_result> check_expectations(const model& m, const derivation& d, const events_derivation& e,
                                             const check_options& options = {});

// The names a hand derivation may read: the model's, and each coordinate's and control's _ddot.
GiNaC::symtab check_table(const model& m);

// A hand list, "[a, b, ...]": its entries, split at the commas outside parentheses and brackets
// (expression_error where it is no list).
std::vector<std::string> list_entries(const std::string& value);

// One comparison, for tests and for entries built in code: `what`, `value`, `where` (local
// names, substituted in order) and `given` (state variables fixed by the hand derivation's
// assumptions, e.g. length = l - alpha*h before standing up) as in [[expect]].
check_result check_one(const model& m, const derivation& d, const events_derivation& e, const std::string& what,
                       const std::string& value, const check_options& options = {},
                       const std::vector<std::pair<std::string, std::string>>& where = {},
                       const std::vector<std::pair<std::string, std::string>>& given = {},
                       const std::vector<std::pair<std::string, std::string>>& about = {},
                       const std::string& order_name = "", int order = 0);

// The coordinate a part of `what` names, by name or 1-based index; -1 for none.
long coordinate_index(const model& m, const std::string& token);

// `what` split at '.': "jump.lean_back.theta" -> {"jump", "lean_back", "theta"}.
std::vector<std::string> split_what(const std::string& what);

// `<source>: <what>: <verdict>` lines (with the witness below a `differs`), or JSON.
std::string check_report(const std::vector<check_result>& results, bool json);

}  // namespace elgen
