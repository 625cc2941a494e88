#pragma once
// Sparse expanded polynomials over "atoms" (symbols, function calls, powers of sums with negative
// or fractional exponents, ...) with exact GiNaC numbers as coefficients. Expanding a derivation
// through GiNaC::expand builds and re-sorts a GiNaC object for every partial product; here a
// product of sums is a loop over pairs of monomials into a hash table, and GiNaC builds the
// result once. The polynomial read back (to_ex) is the expression GiNaC::expand gives, for
// expressions whose atoms expand to themselves (all of a mechanical model's).

#include <ginac/ginac.h>

#include <cstdint>
#include <functional>
#include <optional>
#include <unordered_map>
#include <utility>
#include <vector>

namespace elgen {

// A monomial: (atom index, exponent) pairs sorted by index, exponents never zero.
using monomial = std::vector<std::pair<std::uint32_t, std::int32_t>>;

// The factors with positive exponents both monomials have, with their least exponents.
monomial common_factors(const monomial& a, const monomial& b);

struct monomial_hash {
  std::size_t operator()(const monomial& m) const noexcept;
};

using polynomial = std::unordered_map<monomial, GiNaC::numeric, monomial_hash>;

// A map of atoms to expressions (a derivative, a substitution), evaluated once per atom.
class atom_rule {
 public:
  explicit atom_rule(std::function<GiNaC::ex(const GiNaC::ex&)> of) : of_(std::move(of)) {}

 private:
  friend class polynomial_ring;
  struct value {
    bool done = false, identity = false;
    polynomial p;
  };
  std::function<GiNaC::ex(const GiNaC::ex&)> of_;
  std::vector<value> cache_;
};

// The atoms of a set of polynomials, and the conversions. Atoms are interned: equal atoms have
// one index. The bases of powers kept as atoms are themselves simplified with
// simplify_trigonometry, as GiNaC::expand expands them; function arguments are left as they
// are, as GiNaC::expand leaves them.
class polynomial_ring {
 public:
  polynomial from_ex(const GiNaC::ex& e);
  GiNaC::ex to_ex(const polynomial& p) const;

  polynomial multiply(const polynomial& a, const polynomial& b) const;
  void add_to(polynomial& sum, const polynomial& p, const GiNaC::numeric& factor = 1) const;

  // cos(x)^n -> cos(x)^(n mod 2) (1 - sin(x)^2)^(n div 2) in every monomial: the unique form
  // with cos of degree at most one. `changed` tells whether any monomial had such a power.
  polynomial reduce_cosine_powers(const polynomial& p, bool& changed);

  // expression_size of to_ex(p), without building it.
  std::size_t size(const polynomial& p) const;

  // The cosine powers reduced where that is no larger (see simplify_trigonometry).
  polynomial simplified(const polynomial& p);

  // p = 0 identically, modulo sin^2 + cos^2 = 1.
  bool vanishes(const polynomial& p);

  // The derivation extending d (the derivative of each atom) by the Leibniz rule: d/dx with
  // d(a) = a.diff(x), or a total time derivative.
  polynomial derivative(const polynomial& p, atom_rule& d);

  // Every atom a replaced by s(a).
  polynomial substitute(const polynomial& p, atom_rule& s);

  // The index of an atom, if it occurs in any polynomial of the ring.
  std::optional<std::uint32_t> find(const GiNaC::ex& atom) const;

  const GiNaC::ex& atom(std::uint32_t i) const { return atoms_[i]; }

 private:
  std::uint32_t intern(const GiNaC::ex& canonical);
  const atom_rule::value& apply(atom_rule& r, std::uint32_t atom);
  polynomial atom_power(const GiNaC::ex& e, std::int32_t exponent);
  polynomial power(const polynomial& p, long n) const;
  // (c m)^n for a one-term polynomial c m, any integer n.
  static polynomial monomial_power(const polynomial& single, long n);

  struct ex_hash {
    std::size_t operator()(const GiNaC::ex& e) const noexcept { return e.gethash(); }
  };
  struct ex_equal {
    bool operator()(const GiNaC::ex& a, const GiNaC::ex& b) const { return a.is_equal(b); }
  };
  std::vector<GiNaC::ex> atoms_;
  std::vector<std::size_t> atom_size_;
  std::unordered_map<GiNaC::ex, std::uint32_t, ex_hash, ex_equal> index_;
  // Atoms as they appear in input expressions -> their canonical (simplified) polynomial.
  std::unordered_map<GiNaC::ex, polynomial, ex_hash, ex_equal> seen_;
};

// Expands and rewrites cos(x)^2 as 1 - sin(x)^2 where that makes the expression smaller, so
// that sin^2 + cos^2 from point-mass kinetic energies collapses.
GiNaC::ex simplify_trigonometry(const GiNaC::ex& e);

// GiNaC::factor where it is known to finish. Its multivariate factorization picks evaluation
// points with std::rand, and for some draws runs for hours: a 10-mass chain's 55-term gravity
// coefficient in 31 symbols took 0.15 s for one seed and did not finish in minutes for four
// others. Here the common monomial (each symbol's lowest power) and the integer content come out
// first; the rest is factored only when it has at most max_factored_variables symbols and no
// symbol's degree is above max_factored_degree (else it is left expanded: a model's theta^1000 made
// `elgen derive` factor a degree-999 polynomial for minutes), with std::rand seeded the same way
// every time (same input, same work).
inline constexpr std::size_t max_factored_variables = 12;
inline constexpr int max_factored_degree = 40;
GiNaC::ex bounded_factor(const GiNaC::ex& polynomial, unsigned options = 0);

}  // namespace elgen
