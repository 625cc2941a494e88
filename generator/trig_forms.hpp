#pragma once
// Exact decisions on trigonometric polynomials and rational functions, and their display:
//   expand_angles:   sin and cos of sums and integer multiples as products of sin and cos of
//                    single terms (sin(a - b) = sin a cos b - cos a sin b, cos 2a = cos²a - sin²a)
//   trig_canonical:  expand_angles, expanded, cos^2 -> 1 - sin^2: the unique polynomial in the
//                    sines and cosines of the atoms with cos of degree at most one
//   vanishes_identically: e = 0 for all values, by the canonical numerator of normal(e)
//   combine_angles:  for display, the reverse: a (sin x cos y - cos x sin y) -> a sin(x - y), and
//                    the same for sin(x + y), cos(x - y), cos(x + y)
// The identities used are exactly these: angle sums and differences (so double and multiple
// angles), and sin^2 + cos^2 = 1. Anything else (tan, half angles) stays as an atom.

#include <ginac/ginac.h>

#include <vector>

namespace elgen {

GiNaC::ex expand_angles(const GiNaC::ex& e);

GiNaC::ex trig_canonical(const GiNaC::ex& e);

bool vanishes_identically(const GiNaC::ex& e);

GiNaC::ex combine_angles(const GiNaC::ex& e);

// For display, products of sines and cosines as sums of sines and cosines of sums of angles
// (sin^2 a = (1 - cos 2a)/2, sin a cos b = (sin(a + b) + sin(a - b))/2, ...): each term has at
// most one sine or cosine, its angle led by a positive term. Expanded; other factors kept.
GiNaC::ex linearize_angles(const GiNaC::ex& e);

// The factors of a product (the expression itself when it is not one).
std::vector<GiNaC::ex> product_factors(const GiNaC::ex& e);

// The number of terms of an expression once expanded as a sum (1 for a product or an atom).
std::size_t term_count(const GiNaC::ex& e);

}  // namespace elgen
