#pragma once
// Partial derivatives of large expressions (the Jacobians of a many-body residual): GiNaC's
// diff differentiates every occurrence of a shared subexpression again, and raises and catches
// an exception inside every function call it differentiates, even where the argument does not
// depend on the variable. This one skips what does not depend on the variable and differentiates
// each distinct function call and power once per variable.

#include <ginac/ginac.h>

#include <unordered_map>

namespace elgen {

class differentiator {
 public:
  explicit differentiator(const GiNaC::symbol& x) : x_(x) {}
  // d e / d x; the same value as e.diff(x) (up to GiNaC's automatic evaluation of the sum).
  GiNaC::ex operator()(const GiNaC::ex& e);

 private:
  GiNaC::ex product_rule(const GiNaC::ex& product);
  GiNaC::ex x_;  // an ex, not a symbol: a copied realsymbol sliced to a symbol compares unequal
  std::unordered_map<GiNaC::ex, GiNaC::ex, std::hash<GiNaC::ex>, GiNaC::ex_is_equal> memo_;
};

// d e / d x.
GiNaC::ex differentiate(const GiNaC::ex& e, const GiNaC::symbol& x);

}  // namespace elgen
