#pragma once
// The derivation: Euler–Lagrange equations written with plain symbols (q, q_dot, q_ddot, t are
// independent; the total time derivative is the chain rule written out), split into
// M(q, t) q_ddot = f(q, q_dot, t), with momenta, the Jacobi energy integral, the cyclic
// coordinates and, for small systems, explicit accelerations.

#include <ginac/ginac.h>

#include <optional>
#include <vector>

#include "model.hpp"
#include "polynomial.hpp"

namespace elgen {

struct derivation {
  GiNaC::ex lagrangian;

  // Steps, per coordinate k (controls held constant: u_dot = u_ddot = 0 after differentiation).
  std::vector<GiNaC::ex> dL_dqdot;      // ∂L/∂q̇_k = p_k
  std::vector<GiNaC::ex> ddt_dL_dqdot;  // d/dt ∂L/∂q̇_k (contains q_ddot)
  std::vector<GiNaC::ex> dL_dq;         // ∂L/∂q_k
  std::vector<GiNaC::ex> dD_dqdot;      // ∂D/∂q̇_k (Rayleigh dissipation)
  std::vector<GiNaC::ex> residual;  // d/dt ∂L/∂q̇ − ∂L/∂q + ∂D/∂q̇ − Q  (= 0 on motions), with the steps

  GiNaC::matrix mass_matrix;              // M_jk = ∂²L/∂q̇_j∂q̇_k
  std::vector<GiNaC::ex> forcing;         // f = M q̈ − residual, with controls constant
  std::vector<GiNaC::ex> forcing_moving;  // the same with the controls' u_dot and u_ddot kept
  std::vector<GiNaC::ex> momenta;         // p_k = ∂L/∂q̇_k
  GiNaC::ex energy;                       // Σ q̇ ∂L/∂q̇ − L
  // The generated code computes q̈ = M⁻¹ f by Cramer's rule on M and f (n ≤ 3, M and f small,
  // det M not identically zero); otherwise the runtime solves M q̈ = f numerically.
  bool closed_form_accelerations = false;
  // The same quotient expanded and simplified, for display and checks: computed with the steps,
  // when compact.
  std::optional<std::vector<GiNaC::ex>> accelerations;
  std::vector<std::size_t> cyclic;  // indices of cyclic coordinates (p_k conserved)
};

struct derive_options {
  // Closed-form accelerations (Cramer's rule in the generated code) for at most this many
  // coordinates; the simplified quotient is kept for display when its size stays below
  // `acceleration_size_factor` times the size of M and f together.
  std::size_t max_closed_form_coordinates = 3;
  double acceleration_size_factor = 3.0;
  // ... and only tried when M and f together are at most this size (expression_size): Cramer's
  // rule on larger systems costs seconds in normal() and gives results too large to use.
  std::size_t max_closed_form_input_size = 250;
  // The intermediate steps (dL_dqdot, ddt_dL_dqdot, dL_dq, dD_dqdot) and L expanded, for
  // reports and worksheets; code generation does without them.
  bool steps = true;
};

derivation derive(const model& m, const derive_options& options = {});

// Whether dL/dt (the controls held, as between events) is not identically zero once simplified:
// decided on the derived L, not on whether the input reads t.
bool depends_on_time_explicitly(const model& m);

// True when t appears in the equations of motion or in an event (guard, condition, effects):
// the model is then non-autonomous (its periodic orbits are periodic in time as well, with a
// period that must be given).
bool has_explicit_time(const model& m, const derivation& d);

// Why the energy (the Jacobi integral) is not conserved between events: "L depends on t",
// "generalized forces", "dissipation" (empty: conserved between events; events may change it).
std::vector<std::string> energy_changes_because(const model& m);

// Whether some event changes the state (an impact, a reset, a set):
// a conserved quantity is then conserved between events.
bool events_change_the_state(const model& m);

// The total time derivative of `e` along a motion: ∂e/∂t + Σ ∂e/∂q q̇ + ∂e/∂q̇ q̈ (coordinates
// and controls).
GiNaC::ex total_time_derivative(const model& m, const GiNaC::ex& e);

// True when det M (n <= 3) vanishes identically (modulo sin^2 + cos^2 = 1).
bool singular_everywhere(const GiNaC::matrix& M);

// Solves M x = b by Cramer's rule for n <= 3, each component a simplified fraction; nothing
// for larger or everywhere-singular M.
std::optional<std::vector<GiNaC::ex>> solve_symbolic(const GiNaC::matrix& M, const std::vector<GiNaC::ex>& b);

// num / den with the monomial and integer content common to both (expanded) sides cancelled.
GiNaC::ex cancel_content(const GiNaC::ex& num, const GiNaC::ex& den);

// Throws model_error when M is not positive definite at the initial state with default
// parameters (a coordinate without kinetic energy, or a singular mass matrix).
void check_mass_matrix(const model& m, const derivation& d);

}  // namespace elgen
