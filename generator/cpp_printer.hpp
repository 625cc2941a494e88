#pragma once
// Prints GiNaC expressions as C++ double arithmetic: x*x for small integer powers, std::sqrt,
// exact round-trip literals, rationals as quotients of literals (folded by the compiler), Pi as
// a literal. Any function without a C++ counterpart is refused, never printed as is.

#include <ginac/ginac.h>

#include <map>
#include <stdexcept>
#include <string>

#include "canonical.hpp"

namespace elgen {

class print_error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class cpp_printer {
 public:
  // `names` gives the C++ spelling of every symbol that may occur.
  explicit cpp_printer(std::map<GiNaC::ex, std::string, GiNaC::ex_is_less> names)
      : names_(std::move(names)) {}

  std::string print(const GiNaC::ex& e) const { return print(e, 0); }

  // A double literal that reads back to the same value: 0.1 -> "0.10000000000000001",
  // 2 -> "2.0".
  static std::string literal(double value);

 private:
  // Precedence of the surrounding context: 0 none, 1 sum, 2 product, 3 factor/argument.
  std::string print(const GiNaC::ex& e, int context) const;
  std::string print_numeric(const GiNaC::numeric& x, int context) const;
  std::string print_mul(const GiNaC::ex& e, int context) const;
  std::string print_power(const GiNaC::ex& base, const GiNaC::numeric& exponent, int context) const;
  std::string print_function(const GiNaC::ex& e) const;

  std::map<GiNaC::ex, std::string, GiNaC::ex_is_less> names_;
  mutable canonical_order order_;
};

}  // namespace elgen
