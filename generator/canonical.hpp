#pragma once
// A canonical order of expressions that does not depend on GiNaC's internal term order.
// GiNaC orders the operands of sums and products by hash values that vary from process to
// process (they mix in the addresses of type information), so anything we print or number by
// traversal must be ordered by this key instead: same model, same bytes.

#include <ginac/ginac.h>

#include <cstdint>
#include <map>
#include <string>
#include <unordered_map>
#include <vector>

namespace elgen {

class canonical_order {
 public:
  // By keys (readable: sums lead with their alphabetically first term, for printing), or, with
  // `hashed`, by a 64-bit hash of the same information with the keys deciding only between
  // different expressions of equal hash (for code generation, where only determinism matters:
  // a hash costs a fraction of a key for large expressions).
  explicit canonical_order(bool hashed = false) : hashed_(hashed) {}

  // A string determined by the expression's mathematics and symbol names alone.
  const std::string& key(const GiNaC::ex& e);

  // A hash determined by the same (the same in every process).
  std::uint64_t hash(const GiNaC::ex& e);

  // The canonical strict order: a before b.
  bool less(const GiNaC::ex& a, const GiNaC::ex& b);

  // The operands of `e` (indices into e.op) in canonical order.
  std::vector<std::size_t> operand_order(const GiNaC::ex& e);

 private:
  struct ex_hash {
    std::size_t operator()(const GiNaC::ex& e) const noexcept { return e.gethash(); }
  };
  struct ex_equal {
    bool operator()(const GiNaC::ex& a, const GiNaC::ex& b) const { return a.is_equal(b); }
  };
  bool hashed_;
  std::map<GiNaC::ex, std::string, GiNaC::ex_is_less> memo_;
  std::unordered_map<GiNaC::ex, std::uint64_t, ex_hash, ex_equal> hashes_;
};

// GiNaC chooses the sign of a sum inside a product or power by its internal (per-process)
// order: −(a − b)·c or (b − a)·c. Printing and CSE use this to choose it canonically instead.
// True when the sum's canonically first term, ignoring signs, has a negative coefficient.
bool leads_negative(const GiNaC::ex& sum, canonical_order& order);

// The factors of a product with positive integer exponents, numbers left out: base -> exponent
// (x^2*sin(y)*3 -> {x: 2, sin(y): 1}); a non-product is its own single factor.
using factor_powers = std::map<GiNaC::ex, long, GiNaC::ex_is_less>;
factor_powers factors_of(const GiNaC::ex& term);

// The factors every one of `terms` has, with their least exponents.
factor_powers common_factors(const std::vector<GiNaC::ex>& terms);

// Rank of an expression's kind in printed products: symbols, powers, functions, products,
// sums; numbers last in sums.
int kind_rank(const GiNaC::ex& e);

}  // namespace elgen
