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

// The kind of an expression's node, found by comparing its dynamic type's type_info address
// with GiNaC's classes (GiNaC::is_a is a dynamic_cast, whose failures compare type names with
// strcmp: a fifth of a code generation went there). Types it does not know (subclasses such as
// fderivative, or type_info not merged across libraries) are classified by is_a.
enum class node_kind : unsigned char { numeric, symbol, constant, add, mul, power, function, other };
node_kind kind_of(const GiNaC::ex& e);

template <class T>
constexpr node_kind kind_for();
template <>
constexpr node_kind kind_for<GiNaC::numeric>() {
  return node_kind::numeric;
}
template <>
constexpr node_kind kind_for<GiNaC::symbol>() {
  return node_kind::symbol;
}
template <>
constexpr node_kind kind_for<GiNaC::constant>() {
  return node_kind::constant;
}
template <>
constexpr node_kind kind_for<GiNaC::add>() {
  return node_kind::add;
}
template <>
constexpr node_kind kind_for<GiNaC::mul>() {
  return node_kind::mul;
}
template <>
constexpr node_kind kind_for<GiNaC::power>() {
  return node_kind::power;
}
template <>
constexpr node_kind kind_for<GiNaC::function>() {
  return node_kind::function;
}

// GiNaC::is_a<T>(e) for T among the kinds above (symbol includes realsymbol and possymbol).
template <class T>
bool is_kind(const GiNaC::ex& e) {
  return kind_of(e) == kind_for<T>();
}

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

  bool hashed() const { return hashed_; }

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
  std::unordered_map<GiNaC::ex, std::vector<std::size_t>, ex_hash, ex_equal> operand_orders_;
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

// Number of non-numeric nodes in the expression tree: a measure of printed size.
std::size_t expression_size(const GiNaC::ex& e);

}  // namespace elgen
