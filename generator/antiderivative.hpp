#pragma once
// Antiderivatives of the integrands of configuration jumps, dq/du = -M^-1 B as a function of the
// moved control u: sums and constant multiples of
//   u^n (n != -1), 1/(a + b u) -> log, 1/(a + b u^2) with a, b positive by form -> atan,
//   u/(a + b u^2) -> log, sin(k u + c), cos(k u + c), exp(k u + c)   (a, b, c, k free of u).
// Every result is checked by differentiating it back (modulo the trig identities of
// trig_forms.hpp): nothing that does not differentiate to the integrand is returned.

#include <ginac/ginac.h>

#include <optional>

namespace elgen {

std::optional<GiNaC::ex> antiderivative(const GiNaC::ex& f, const GiNaC::symbol& x);

// Positive for all real values of its symbols by its form: a positive number, an even power, a
// product or sum of such, a realsymbol-free positive constant.
bool positive_by_form(const GiNaC::ex& e);

}  // namespace elgen
