#pragma once
// Display forms: a derived expression as people write it, for `elgen derive` and worksheets.
//   - collected by the accelerations, then the velocities: one term per monomial in the
//     motion symbols, accelerations first, in the order of the coordinates;
//   - each coefficient simplified: products of sines and cosines combined into sines and
//     cosines of sums and differences (cos a cos b + sin a sin b -> cos(a - b)), then common
//     factors and parameter sums pulled out (m1 l1^2 + m2 l1^2 -> (m1 + m2) l1^2);
//   - factors in a conventional order: the number, sums, parameters (in the model's order),
//     other symbols, functions, then the motion symbols (m l^2 theta_ddot).
// A display form equals the expression it was made from (tested symbolically, angle identities
// and sin^2 + cos^2 = 1 allowed); the generated code and the JSON keep the derived forms.

#include <ginac/ginac.h>

#include <string>
#include <vector>

#include "model.hpp"
#include "printer.hpp"

namespace elgen {

struct display_term {
  GiNaC::numeric coefficient = 1;  // the number in front, with the term's sign
  std::vector<GiNaC::ex> factors;  // in display order
};

struct display_form {
  std::vector<display_term> terms;  // in display order
  // The expression the form shows (sum of coefficient times factors).
  GiNaC::ex value() const;
};

display_form make_display(const model& m, const GiNaC::ex& e);

// The form printed in GiNaC syntax (reads back with elgen's parser) or LaTeX.
std::string print_display(const display_form& f, dialect d);

// A quotient (an acceleration): numerator and denominator each in display form, the sign in
// front, the denominator's first term positive (so that the form does not depend on the
// orientation GiNaC's normal() happens to choose in a process).
std::string display_quotient(const model& m, const GiNaC::ex& e, dialect d);

// ---- long displays ----------------------------------------------------------------------
// The estimated width of a LaTeX math string in characters as typeset (accents, braces and
// spacing commands take none, \theta one, \sin three).
std::size_t latex_width(const std::string& latex);

// `lhs = e` (or `e = 0` when lhs is empty) as display math, broken at e's terms into the lines
// of an aligned environment when wider than `width` typeset characters (about 90 fit a
// 1000-pixel column).
constexpr std::size_t display_width = 80;
std::string display_equation(const model& m, const std::string& lhs, const GiNaC::ex& e,
                             std::size_t width = display_width);
// e alone, as a block of aligned lines when wider than `width` (to stand inside parentheses).
std::string display_block(const model& m, const GiNaC::ex& e, std::size_t width);

// `lhs = e` with e a quotient (display_quotient), broken as 1/denominator times the numerator's
// terms when too wide.
std::string display_quotient_equation(const model& m, const std::string& lhs, const GiNaC::ex& e,
                                      std::size_t width = display_width);

// make_display then print_display.
std::string display_text(const model& m, const GiNaC::ex& e);
std::string display_latex(const model& m, const GiNaC::ex& e);

}  // namespace elgen
