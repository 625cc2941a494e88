#include "polynomial.hpp"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

#include "canonical.hpp"

namespace elgen {

std::size_t monomial_hash::operator()(const monomial& m) const noexcept {
  std::size_t h = 0x9e3779b97f4a7c15ULL;
  for (const auto& [atom, exponent] : m) {
    h ^= (static_cast<std::size_t>(atom) << 8) + static_cast<std::size_t>(static_cast<std::uint32_t>(exponent)) +
         0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
  }
  return h;
}

monomial common_factors(const monomial& a, const monomial& b) {
  monomial both;
  auto i = a.begin();
  auto j = b.begin();
  while (i != a.end() && j != b.end()) {
    if (i->first < j->first) {
      ++i;
    } else if (j->first < i->first) {
      ++j;
    } else {
      if (i->second > 0 && j->second > 0) both.emplace_back(i->first, std::min(i->second, j->second));
      ++i, ++j;
    }
  }
  return both;
}

namespace {

monomial times(const monomial& a, const monomial& b) {
  monomial out;
  out.reserve(a.size() + b.size());
  auto i = a.begin();
  auto j = b.begin();
  while (i != a.end() && j != b.end()) {
    if (i->first < j->first) {
      out.push_back(*i++);
    } else if (j->first < i->first) {
      out.push_back(*j++);
    } else {
      const std::int32_t e = i->second + j->second;
      if (e != 0) out.emplace_back(i->first, e);
      ++i, ++j;
    }
  }
  out.insert(out.end(), i, a.end());
  out.insert(out.end(), j, b.end());
  return out;
}

void accumulate(polynomial& p, monomial m, const GiNaC::numeric& c) {
  const auto [it, added] = p.try_emplace(std::move(m), c);
  if (!added) it->second += c;
}

void drop_zeros(polynomial& p) {
  for (auto it = p.begin(); it != p.end();) it = it->second.is_zero() ? p.erase(it) : std::next(it);
}

polynomial constant(const GiNaC::numeric& c) {
  polynomial p;
  if (!c.is_zero()) p.emplace(monomial{}, c);
  return p;
}

bool is_cosine(const GiNaC::ex& e) {
  return is_kind<GiNaC::function>(e) && e.nops() == 1 && GiNaC::ex_to<GiNaC::function>(e).get_name() == "cos";
}

}  // namespace

std::uint32_t polynomial_ring::intern(const GiNaC::ex& canonical) {
  const auto [it, added] = index_.emplace(canonical, static_cast<std::uint32_t>(atoms_.size()));
  if (added) {
    atoms_.push_back(canonical);
    atom_size_.push_back(expression_size(canonical));
  }
  return it->second;
}

polynomial polynomial_ring::atom_power(const GiNaC::ex& e, std::int32_t exponent) {
  polynomial p;
  p.emplace(monomial{{intern(e), exponent}}, GiNaC::numeric(1));
  return p;
}

polynomial polynomial_ring::power(const polynomial& p, long n) const {
  polynomial out = constant(1);
  for (long i = 0; i < n; ++i) out = multiply(out, p);
  return out;
}

polynomial polynomial_ring::monomial_power(const polynomial& single, long n) {
  monomial m = single.begin()->first;
  for (auto& f : m) f.second = static_cast<std::int32_t>(f.second * n);
  polynomial out;
  out.emplace(std::move(m), GiNaC::pow(single.begin()->second, GiNaC::numeric(n)));
  return out;
}

polynomial polynomial_ring::from_ex(const GiNaC::ex& e) {
  if (is_kind<GiNaC::numeric>(e)) return constant(GiNaC::ex_to<GiNaC::numeric>(e));
  if (is_kind<GiNaC::symbol>(e) || is_kind<GiNaC::constant>(e)) return atom_power(e, 1);
  if (is_kind<GiNaC::add>(e)) {
    polynomial sum;
    for (std::size_t i = 0; i < e.nops(); ++i) add_to(sum, from_ex(e.op(i)));
    return sum;
  }
  if (is_kind<GiNaC::mul>(e)) {
    polynomial product = constant(1);
    for (std::size_t i = 0; i < e.nops(); ++i) product = multiply(product, from_ex(e.op(i)));
    return product;
  }
  const auto known = seen_.find(e);
  if (known != seen_.end()) return known->second;
  polynomial out;
  const auto integer_exponent = [](const GiNaC::ex& x) {
    return is_kind<GiNaC::numeric>(x) && GiNaC::ex_to<GiNaC::numeric>(x).is_integer();
  };
  if (is_kind<GiNaC::power>(e) && integer_exponent(e.op(1))) {
    const GiNaC::ex& base = e.op(0);
    const long n = GiNaC::ex_to<GiNaC::numeric>(e.op(1)).to_long();
    if (n > 0) {
      out = power(from_ex(base), n);
    } else if (is_kind<GiNaC::add>(base)) {
      // 1/(a + b): the base simplified, kept as an atom with a negative exponent.
      const GiNaC::ex simplified = simplify_trigonometry(base);
      if (is_kind<GiNaC::add>(simplified))
        out.emplace(monomial{{intern(simplified), static_cast<std::int32_t>(n)}}, GiNaC::numeric(1));
      else
        out = from_ex(GiNaC::pow(simplified, n));
    } else {
      const polynomial b = from_ex(base);
      if (b.size() == 1) {  // a monomial: its inverse power
        out = monomial_power(b, n);
      } else {
        out = atom_power(GiNaC::pow(to_ex(b), n), 1);
      }
    }
  } else if (is_kind<GiNaC::power>(e)) {
    // sqrt(x + y): the base simplified, as GiNaC::expand expands it.
    const GiNaC::ex canonical = GiNaC::pow(simplify_trigonometry(e.op(0)), e.op(1));
    if (canonical.is_equal(e) || (is_kind<GiNaC::power>(canonical) && !integer_exponent(canonical.op(1))))
      out = atom_power(canonical, 1);
    else
      out = from_ex(canonical);  // e.g. sqrt(x^2 + 2 x + 1 - x^2 - 2 x) = 1
  } else {
    out = atom_power(e, 1);
  }
  seen_.emplace(e, out);
  return out;
}

GiNaC::ex polynomial_ring::to_ex(const polynomial& p) const {
  GiNaC::exvector terms;
  terms.reserve(p.size());
  for (const auto& [m, c] : p) {
    GiNaC::exvector factors;
    factors.reserve(m.size() + 1);
    for (const auto& [atom, exponent] : m)
      factors.push_back(exponent == 1 ? atoms_[atom] : GiNaC::pow(atoms_[atom], exponent));
    factors.push_back(c);
    terms.push_back(GiNaC::mul(factors));
  }
  return GiNaC::add(terms);
}

polynomial polynomial_ring::multiply(const polynomial& a, const polynomial& b) const {
  polynomial out;
  if (a.empty() || b.empty()) return out;
  if (a.size() == 1 && a.begin()->first.empty() && a.begin()->second == 1) return b;
  if (b.size() == 1 && b.begin()->first.empty() && b.begin()->second == 1) return a;
  out.reserve(a.size() * b.size());
  for (const auto& [ma, ca] : a)
    for (const auto& [mb, cb] : b) accumulate(out, times(ma, mb), ca * cb);
  drop_zeros(out);
  return out;
}

void polynomial_ring::add_to(polynomial& sum, const polynomial& p, const GiNaC::numeric& factor) const {
  if (sum.empty() && factor == 1) {
    sum = p;
    return;
  }
  for (const auto& [m, c] : p) accumulate(sum, m, factor == 1 ? c : c * factor);
  drop_zeros(sum);
}

polynomial polynomial_ring::reduce_cosine_powers(const polynomial& p, bool& changed) {
  polynomial out;
  for (const auto& [m, c] : p) {
    bool high = false;
    for (const auto& [atom, exponent] : m) high = high || (exponent >= 2 && is_cosine(atoms_[atom]));
    if (!high) {
      accumulate(out, m, c);
      continue;
    }
    changed = true;
    monomial rest;
    polynomial factor = constant(c);
    for (const auto& [atom, exponent] : m) {
      if (exponent < 2 || !is_cosine(atoms_[atom])) {
        rest.emplace_back(atom, exponent);
        continue;
      }
      if (exponent % 2) rest.emplace_back(atom, 1);
      // cos(x)^2 = 1 - sin(x)^2, with sin(x) as GiNaC writes it.
      polynomial one_minus = constant(1);
      add_to(one_minus, power(from_ex(GiNaC::sin(atoms_[atom].op(0))), 2), -1);
      factor = multiply(factor, power(one_minus, exponent / 2));
    }
    polynomial term;
    term.emplace(std::move(rest), GiNaC::numeric(1));
    for (const auto& [fm, fc] : multiply(term, factor)) accumulate(out, fm, fc);
  }
  drop_zeros(out);
  return out;
}

std::size_t polynomial_ring::size(const polynomial& p) const {
  const auto term_size = [&](const monomial& m, const GiNaC::numeric& c) -> std::size_t {
    if (m.empty()) return 0;
    std::size_t s = 0;
    for (const auto& [atom, exponent] : m) s += atom_size_[atom] + (exponent == 1 ? 0 : 1);
    return m.size() == 1 && c == 1 ? s : s + 1;  // a product node, unless a lone factor
  };
  if (p.empty()) return 0;
  if (p.size() == 1) return term_size(p.begin()->first, p.begin()->second);
  std::size_t s = 1;
  for (const auto& [m, c] : p) s += term_size(m, c);
  return s;
}

polynomial polynomial_ring::simplified(const polynomial& p) {
  bool changed = false;
  polynomial reduced = reduce_cosine_powers(p, changed);
  if (!changed) return p;  // no power of a cosine: nothing to rewrite
  return size(reduced) <= size(p) ? reduced : p;
}

bool polynomial_ring::vanishes(const polynomial& p) {
  bool changed = false;
  return reduce_cosine_powers(p, changed).empty();
}

std::optional<std::uint32_t> polynomial_ring::find(const GiNaC::ex& atom) const {
  const auto it = index_.find(atom);
  if (it == index_.end()) return std::nullopt;
  return it->second;
}

const atom_rule::value& polynomial_ring::apply(atom_rule& r, std::uint32_t atom) {
  if (r.cache_.size() <= atom) r.cache_.resize(atoms_.size());
  if (!r.cache_[atom].done) {
    const GiNaC::ex a = atoms_[atom];  // a copy: from_ex may add atoms
    const GiNaC::ex x = r.of_(a);
    atom_rule::value v;
    v.done = true;
    v.identity = x.is_equal(a);
    v.p = v.identity ? atom_power(a, 1) : from_ex(x);
    if (r.cache_.size() <= atom) r.cache_.resize(atoms_.size());
    r.cache_[atom] = std::move(v);
  }
  return r.cache_[atom];
}

polynomial polynomial_ring::derivative(const polynomial& p, atom_rule& d) {
  polynomial out;
  for (const auto& [m, c] : p) {
    for (std::size_t i = 0; i < m.size(); ++i) {
      const auto [atom, exponent] = m[i];
      const atom_rule::value& da = apply(d, atom);
      if (da.p.empty()) continue;
      monomial rest = m;
      if (exponent == 1)
        rest.erase(rest.begin() + static_cast<std::ptrdiff_t>(i));
      else
        rest[i].second = exponent - 1;
      const GiNaC::numeric factor = c * exponent;
      for (const auto& [dm, dc] : da.p) accumulate(out, times(rest, dm), factor * dc);
    }
  }
  drop_zeros(out);
  return out;
}

polynomial polynomial_ring::substitute(const polynomial& p, atom_rule& s) {
  polynomial out;
  for (const auto& [m, c] : p) {
    monomial kept;
    polynomial replaced = constant(c);
    for (const auto& [atom, exponent] : m) {
      const atom_rule::value& v = apply(s, atom);
      if (v.identity) {
        kept.emplace_back(atom, exponent);
      } else if (exponent > 0) {
        replaced = multiply(replaced, power(v.p, exponent));
      } else if (v.p.size() == 1) {  // a monomial: its inverse power
        replaced = multiply(replaced, monomial_power(v.p, exponent));
      } else if (v.p.empty()) {
        throw std::domain_error("division by zero in a substitution");
      } else {
        replaced = multiply(replaced, from_ex(GiNaC::pow(to_ex(v.p), exponent)));
      }
      if (replaced.empty()) break;
    }
    for (const auto& [rm, rc] : replaced) accumulate(out, times(kept, rm), rc);
  }
  drop_zeros(out);
  return out;
}

GiNaC::ex simplify_trigonometry(const GiNaC::ex& e) {
  if (is_kind<GiNaC::symbol>(e) || is_kind<GiNaC::numeric>(e)) return e;
  // Expanded as a polynomial in its atoms; cos(x)^n -> cos(x)^(n mod 2) (1 − sin(x)^2)^(n div 2)
  // everywhere gives the unique polynomial in sin and cos with cos of degree at most one, kept
  // when it is no larger.
  polynomial_ring ring;
  return ring.to_ex(ring.simplified(ring.from_ex(e)));
}

namespace {

// The symbols of `e`, in GiNaC's order.
GiNaC::exset symbols_of(const GiNaC::ex& e) {
  GiNaC::exset symbols;
  for (auto it = e.preorder_begin(); it != e.preorder_end(); ++it)
    if (GiNaC::is_a<GiNaC::symbol>(*it)) symbols.insert(*it);
  return symbols;
}

// GiNaC's factor with the same random draws on every call.
GiNaC::ex seeded_factor(const GiNaC::ex& e, unsigned options) {
  std::srand(1);
  return GiNaC::factor(e, options);
}

}  // namespace

GiNaC::ex bounded_factor(const GiNaC::ex& polynomial, unsigned options) {
  const GiNaC::ex p = GiNaC::expand(polynomial);
  const GiNaC::exset symbols = symbols_of(p);
  GiNaC::lst variables;
  for (const GiNaC::ex& s : symbols) variables.append(s);
  const auto too_high = [&](const GiNaC::ex& e) {
    for (const GiNaC::ex& s : symbols)
      if (e.degree(s) > max_factored_degree) return true;
    return false;
  };
  if (!GiNaC::is_a<GiNaC::add>(p) || !p.is_polynomial(variables)) return too_high(p) ? p : seeded_factor(p, options);
  GiNaC::ex content = p.integer_content();
  for (const GiNaC::ex& s : symbols)
    if (const int d = p.ldegree(s); d > 0) content *= GiNaC::pow(s, d);
  const GiNaC::ex rest = GiNaC::expand(p / content);
  std::size_t count = 0;
  for (const GiNaC::ex& s : symbols) count += rest.has(s);
  const bool factored = count <= max_factored_variables && !too_high(rest);
  return content * (factored ? seeded_factor(rest, options) : rest);
}

}  // namespace elgen
