#pragma once
// Printing of expressions in three dialects, with sums and products in a canonical order (see
// canonical.hpp) so that the same model prints the same text in every process:
//  - cpp:   double arithmetic for generated code: x*x for small integer powers, std::sqrt, exact
//           round-trip literals, rationals as quotients of literals (folded by the compiler), Pi
//           as a literal; a function without a C++ counterpart is refused, never printed as is.
//  - ginac: GiNaC's input syntax (x^2, 1/2, sin, Pi), read back by elgen's parser.
//  - latex: \frac, x^{2}, \sin, \theta_{1}, \dot{\theta}_{1}.

#include <ginac/ginac.h>

#include <map>
#include <optional>
#include <stdexcept>
#include <string>

#include "canonical.hpp"

namespace elgen {

// A factor under the fraction bar: of f = d^-k (k > 0 a number), d^k; of any other factor, none.
std::optional<GiNaC::ex> denominator_of(const GiNaC::ex& f);

class print_error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class dialect { cpp, ginac, latex };

class expression_printer {
 public:
  using name_map = std::map<GiNaC::ex, std::string, GiNaC::ex_is_less>;

  // `names` gives the spelling of symbols; a symbol not in it is printed by its GiNaC name
  // (its LaTeX name in the latex dialect) except in the cpp dialect, where it is an error.
  explicit expression_printer(dialect d, name_map names = {}) : dialect_(d), names_(std::move(names)) {}

  std::string print(const GiNaC::ex& e) const { return print(e, 0); }
  // As a factor of a product: sums and negative numbers in parentheses.
  std::string print_factor(const GiNaC::ex& e) const { return print(e, 2); }

  // A double literal that reads back to the same value: 0.1 -> "0.1", 2 -> "2.0".
  static std::string literal(double value);

  // LaTeX for a model name: theta1 -> \theta_{1}, theta1_dot -> \dot{\theta}_{1},
  // theta_star -> \theta_{\mathrm{star}}.
  static std::string latex_name(const std::string& name);

 private:
  // Precedence of the surrounding context: 0 none, 1 sum, 2 product, 3 factor/argument.
  std::string print(const GiNaC::ex& e, int context) const;
  std::string print_numeric(const GiNaC::numeric& x, int context) const;
  std::string print_mul(const GiNaC::ex& e, int context) const;
  std::string print_power(const GiNaC::ex& base, const GiNaC::numeric& exponent, int context) const;
  std::string print_function(const GiNaC::ex& e) const;
  std::string integer(const GiNaC::numeric& n) const;
  std::string product(const std::vector<std::string>& factors) const;

  dialect dialect_;
  name_map names_;
  mutable canonical_order order_;
};

// An expression in LaTeX, with coordinates as \theta_{1}, velocities as \dot{\theta}_{1}.
std::string to_latex(const GiNaC::ex& e);

// A number as a C++ stream writes it ("-1.2e-05") in LaTeX: -1.2 \times 10^{-5}.
std::string latex_number(const std::string& stream_text);

// An expression in GiNaC's input syntax, terms in canonical order (reads back with the parser).
std::string to_text(const GiNaC::ex& e);

}  // namespace elgen
