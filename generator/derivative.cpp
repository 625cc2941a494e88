#include "derivative.hpp"

namespace elgen {

GiNaC::ex differentiator::operator()(const GiNaC::ex& e) {
  if (GiNaC::is_a<GiNaC::symbol>(e)) return e.is_equal(x_) ? 1 : 0;
  if (GiNaC::is_a<GiNaC::numeric>(e) || GiNaC::is_a<GiNaC::constant>(e) || !e.has(x_)) return 0;
  if (GiNaC::is_a<GiNaC::add>(e)) {
    GiNaC::exvector terms;
    terms.reserve(e.nops());
    for (const auto& term : e) {
      GiNaC::ex d = (*this)(term);
      if (!d.is_zero()) terms.push_back(std::move(d));
    }
    return GiNaC::add(terms);
  }
  if (GiNaC::is_a<GiNaC::mul>(e)) return product_rule(e);
  const auto found = memo_.find(e);
  if (found != memo_.end()) return found->second;
  GiNaC::ex d;
  if (GiNaC::is_a<GiNaC::power>(e) && !e.op(1).has(x_))
    d = e.op(1) * GiNaC::pow(e.op(0), e.op(1) - 1) * (*this)(e.op(0));
  else
    d = e.diff(GiNaC::ex_to<GiNaC::symbol>(x_));  // function calls and the rest: their arguments are small
  memo_.emplace(e, d);
  return d;
}

// D(a b c) = D(a) b c + a D(b) c + a b D(c), over the factors that depend on x.
GiNaC::ex differentiator::product_rule(const GiNaC::ex& product) {
  const std::size_t n = product.nops();
  GiNaC::exvector terms;
  for (std::size_t i = 0; i < n; ++i) {
    GiNaC::ex d = (*this)(product.op(i));
    if (d.is_zero()) continue;
    GiNaC::exvector factors;
    factors.reserve(n);
    for (std::size_t j = 0; j < n; ++j) factors.push_back(j == i ? d : product.op(j));
    terms.push_back(GiNaC::mul(factors));
  }
  return GiNaC::add(terms);
}

GiNaC::ex differentiate(const GiNaC::ex& e, const GiNaC::symbol& x) { return differentiator(x)(e); }

}  // namespace elgen
