#pragma once
// Small oscillations about an equilibrium: `elgen derive --linearize q=V ...`. With the
// derivation's M(q) q_ddot = f(q, q_dot) (controls at their defaults unless named, velocities 0),
// the displacement dq from the point obeys
//   M0 dq_ddot + C0 dq_dot + K0 dq = 0,   M0 = M(q0), C0 = -df/dq_dot, K0 = -df/dq at (q0, 0),
// and its normal modes solve K0 v = omega^2 M0 v: in closed form where M0 and K0 are diagonal or
// n <= 2 (GiNaC), as numbers at the parameters' defaults always (Eigen's generalized symmetric
// eigensolver), with the shapes v scaled so that their largest component is 1.

#include <ginac/ginac.h>

#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "euler_lagrange.hpp"
#include "model.hpp"

namespace elgen {

struct normal_mode {
  std::optional<GiNaC::ex> omega;                     // in closed form, where one was found
  std::optional<GiNaC::ex> omega_squared_expression;  // its square, simplified
  double omega_squared = 0;                           // at the defaults (negative: an unstable direction)
  std::vector<double> shape;                          // by coordinate, largest |component| 1
};

struct small_oscillations {
  std::vector<std::pair<std::string, GiNaC::ex>> about;  // each coordinate (and a named control) -> its value
  GiNaC::matrix mass, damping, stiffness;                // M0, C0, K0, in the parameters
  bool damped = false;                                   // C0 != 0: the modes are those of M0 and K0
  std::vector<normal_mode> modes;                        // by increasing omega^2 at the defaults
};

// A --linearize value that does not name a coordinate or control, or a point that is not an
// equilibrium (the message says which force is left there).
struct linearization_error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// About q = V for each "q=V" (an expression of the parameters; a coordinate not named stays at its
// initial value, a control at its default unless named); refused where f(q0, 0) does not vanish.
small_oscillations linearize(const model& m, const derivation& d, const std::vector<std::string>& about);

}  // namespace elgen
