#pragma once
// Deciding what a hand-written equation of motion is, exactly. A hand equation H = lhs - rhs
// that is linear in the accelerations, H = a . q_ddot + b, vanishes on every motion exactly when
// H = sum_j c_j R_j with R = M q_ddot - f the derived Euler-Lagrange residuals and c = M^-1 a
// (then H - c . R has no accelerations and vanishes on the dynamics, so everywhere). So:
//   c = (0, .., c_q, .., 0) with c_q free of the state: H is the q equation, rescaled;
//   c_q depending on the state: the q equation times a factor that is not a constant;
//   other components nonzero: another equation, or a combination of equations;
//   a = 0 and H = 0 identically: vacuous (0 = 0, theta_ddot = theta_ddot);
//   otherwise H is not an equation of motion: its difference from c R_q, with c chosen so that as
//   many terms as possible match (the ratio most terms of H and R_q share), is shown with
//   products of sines and cosines combined, so that one wrong term shows as that term.
// Identities: those of trig_forms.hpp (angle sums and differences, sin^2 + cos^2 = 1).

#include <ginac/ginac.h>

#include <optional>
#include <vector>

#include "euler_lagrange.hpp"
#include "model.hpp"

namespace elgen {

struct equation_match {
  enum class kind { proportional, combination, vacuous, no_acceleration, not_linear, differs, undecided };
  kind result = kind::undecided;
  std::vector<GiNaC::ex> factors;  // c: H = sum_j c_j R_j (proportional, combination)
  bool constant_factor = false;    // proportional: c_q free of the state
  GiNaC::ex factor = 1;            // differs: the c of the best term match with R_q
  GiNaC::ex difference = 0;        // differs: H - factor * R_q, trig-combined
};

// Whether e reads the state (coordinates, velocities, accelerations, controls and their rates, t).
bool depends_on_state(const model& m, const GiNaC::ex& e);

// hand: lhs - rhs with dt(...) expanded; q: the coordinate the entry names.
equation_match match_equation(const model& m, const derivation& d, std::size_t q, const GiNaC::ex& hand);

// The residual M q_ddot - f of coordinate j.
GiNaC::ex euler_lagrange_residual(const model& m, const derivation& d, std::size_t j);

}  // namespace elgen
