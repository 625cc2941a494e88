#include "antiderivative.hpp"

#include "trig_forms.hpp"

namespace elgen {
namespace {

using GiNaC::cos_SERIAL;
using GiNaC::exp_SERIAL;
using GiNaC::sin_SERIAL;

// e = a + b x^degree with a, b free of x: (a, b).
bool linear_in_power(const GiNaC::ex& e, const GiNaC::symbol& x, int degree, GiNaC::ex& a, GiNaC::ex& b) {
  const GiNaC::ex p = GiNaC::expand(e);
  if (!p.is_polynomial(x) || p.degree(x) != degree) return false;
  for (int k = 1; k < degree; ++k)
    if (!p.coeff(x, k).is_zero()) return false;
  a = p.coeff(x, 0);
  b = p.coeff(x, degree);
  return !a.has(x) && !b.has(x);
}

std::optional<GiNaC::ex> term(const GiNaC::ex& t, const GiNaC::symbol& x);

// A square root by form: p for p^2 (p^(n/2) for an even n), products of those, rational squares;
// else sqrt(e). atan(r x / p) / (p r) differentiates to 1/(p^2 + r^2 x^2) whatever the signs.
GiNaC::ex root(const GiNaC::ex& e) {
  if (GiNaC::is_a<GiNaC::power>(e) && GiNaC::is_a<GiNaC::numeric>(e.op(1)) &&
      GiNaC::ex_to<GiNaC::numeric>(e.op(1)).is_even())
    return GiNaC::pow(e.op(0), e.op(1) / 2);
  if (GiNaC::is_a<GiNaC::mul>(e)) {
    GiNaC::ex r = 1;
    for (std::size_t i = 0; i < e.nops(); ++i) r *= root(e.op(i));
    return r;
  }
  return GiNaC::sqrt(e);
}

// c * rest with c free of x.
std::optional<GiNaC::ex> product(const GiNaC::ex& t, const GiNaC::symbol& x) {
  GiNaC::ex constant = 1, rest = 1;
  for (std::size_t i = 0; i < t.nops(); ++i) (t.op(i).has(x) ? rest : constant) *= t.op(i);
  if (constant.is_equal(1)) {
    // x / (a + b x^2) -> log(a + b x^2) / (2 b)
    GiNaC::ex num = 1, den = 1;
    for (std::size_t i = 0; i < t.nops(); ++i) {
      const GiNaC::ex f = t.op(i);
      if (GiNaC::is_a<GiNaC::power>(f) && f.op(1).is_equal(-1))
        den *= f.op(0);
      else
        num *= f;
    }
    GiNaC::ex a, b;
    if (num.is_equal(x) && linear_in_power(den, x, 2, a, b)) return GiNaC::log(den) / (2 * b);
    return std::nullopt;
  }
  const auto r = term(rest, x);
  if (!r) return std::nullopt;
  return constant * *r;
}

std::optional<GiNaC::ex> term(const GiNaC::ex& t, const GiNaC::symbol& x) {
  if (!t.has(x)) return t * x;
  if (t.is_equal(x)) return GiNaC::pow(x, 2) / 2;
  if (GiNaC::is_a<GiNaC::mul>(t)) return product(t, x);
  if (GiNaC::is_a<GiNaC::power>(t)) {
    const GiNaC::ex base = t.op(0), exponent = t.op(1);
    if (base.is_equal(x) && !exponent.has(x) && !exponent.is_equal(-1))
      return GiNaC::pow(x, exponent + 1) / (exponent + 1);
    GiNaC::ex a, b;
    if (exponent.is_equal(-1) && linear_in_power(base, x, 1, a, b)) return GiNaC::log(base) / b;
    if (exponent.is_equal(-1) && linear_in_power(base, x, 2, a, b) && positive_by_form(a) && positive_by_form(b))
      return GiNaC::atan(root(b) * x / root(a)) / (root(a) * root(b));
    return std::nullopt;
  }
  if (GiNaC::is_a<GiNaC::function>(t) && t.nops() == 1) {
    GiNaC::ex c, k;
    if (!linear_in_power(t.op(0), x, 1, c, k)) return std::nullopt;
    if (is_ex_the_function(t, sin)) return -GiNaC::cos(t.op(0)) / k;
    if (is_ex_the_function(t, cos)) return GiNaC::sin(t.op(0)) / k;
    if (is_ex_the_function(t, exp)) return GiNaC::exp(t.op(0)) / k;
  }
  return std::nullopt;
}

}  // namespace

bool positive_by_form(const GiNaC::ex& e) {
  if (GiNaC::is_a<GiNaC::numeric>(e)) return GiNaC::ex_to<GiNaC::numeric>(e).is_positive();
  if (GiNaC::is_a<GiNaC::power>(e)) {
    const GiNaC::ex n = e.op(1);
    if (GiNaC::is_a<GiNaC::numeric>(n) && GiNaC::ex_to<GiNaC::numeric>(n).is_even()) return true;
    return positive_by_form(e.op(0)) && GiNaC::is_a<GiNaC::numeric>(n);
  }
  if (GiNaC::is_a<GiNaC::mul>(e) || GiNaC::is_a<GiNaC::add>(e)) {
    for (std::size_t i = 0; i < e.nops(); ++i)
      if (!positive_by_form(e.op(i))) return false;
    return true;
  }
  return false;
}

std::optional<GiNaC::ex> antiderivative(const GiNaC::ex& f, const GiNaC::symbol& x) {
  const GiNaC::ex e = GiNaC::expand(f);
  GiNaC::ex sum = 0;
  if (GiNaC::is_a<GiNaC::add>(e)) {
    for (std::size_t i = 0; i < e.nops(); ++i) {
      const auto t = term(e.op(i), x);
      if (!t) return std::nullopt;
      sum += *t;
    }
  } else {
    const auto t = term(e, x);
    if (!t) {
      // A single fraction: try it with its numerator expanded over the denominator.
      const GiNaC::ex nd = GiNaC::numer_denom(GiNaC::normal(f));
      if (GiNaC::is_a<GiNaC::add>(GiNaC::expand(nd.op(0))))
        return antiderivative(GiNaC::expand(nd.op(0)) / nd.op(1), x);
      return std::nullopt;
    }
    sum = *t;
  }
  if (!vanishes_identically(sum.diff(x) - f)) return std::nullopt;  // never a wrong antiderivative
  return sum;
}

}  // namespace elgen
