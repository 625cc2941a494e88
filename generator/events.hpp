#pragma once
// Derivations for [[event]]s: guard rates, impact data and the jump conditions of sudden
// control moves, from [dL/dq_dot] = 0 integrated over a vanishing interval:
//   p = dL/dq_dot = A q_dot + B u_dot + c  with A = M, B = d²L/dq_dot du_dot;
//   momenta are continuous:      q_dot+ = A(q+, u+)^-1 (p- − c(q+, u+));
//   where B != 0 the configuration jumps too: dq/du = −A^-1 B, integrated from u- to u+
//   (in closed form when it exists, else by quadrature in the runtime).
// The derivation holds only while dL/dq stays bounded during the move; events whose move
// makes it unbounded are refused with the offending term named.

#include <ginac/ginac.h>

#include <optional>
#include <string>
#include <vector>

#include "euler_lagrange.hpp"
#include "model.hpp"

namespace elgen {

struct event_derivation {
  GiNaC::ex guard_rate;                   // dg/dt along a motion, with q_ddot symbols
  std::vector<GiNaC::ex> guard_gradient;  // dg/dq (impacts, contact)
  // The size of the guard's terms, sum |term| + sum |x dg/dx| over its arguments x (state,
  // controls, t): eps times it bounds the rounding error of g evaluated in double precision.
  GiNaC::ex guard_scale;
  // Between events (u_dot = 0) and for a guard of the configuration and t: the relative normal
  // velocity dg/dt = G q_dot + dg/dt|explicit, on which Newton's impact law acts.
  GiNaC::ex normal_velocity;
  // A stop (impact, or reset with a direction, on a guard of q and t) can hold its guard at zero
  // after impacts accumulate: M q_ddot = f + G^T lambda with G q_ddot + curvature = 0.
  bool can_stick = false;
  GiNaC::ex curvature;  // d²g/dt² at q_ddot = 0
  // Of a stop: its guard reads t or a control, so it moves by itself (a vibrating table) and the
  // scan also follows its second derivative; a fixed stop's guard needs only its rate.
  bool guard_moves = false;
  // Sudden control moves:
  bool configuration_jumps = false;  // B != 0 for a moved control
  bool closed_form = true;           // q+ below is valid (else: runtime quadrature)
  std::vector<GiNaC::ex> q_after;    // q+ as expressions of the pre-event state
  // One moved control (index moved_control) and a rate free of q: dq/du per coordinate, whose
  // integral from u- to u+ is the jump of q (for checks where no closed form was found).
  std::vector<GiNaC::ex> dq_du;
  std::size_t moved_control = 0;
  // The jump map for display: variable name -> expression of the pre-event state (velocities
  // after a set in closed form for small systems only).
  std::vector<std::pair<std::string, GiNaC::ex>> jump;
  std::vector<std::string> notes;  // e.g. "q+ by quadrature of dq/du = ..."
};

struct events_derivation {
  GiNaC::matrix coupling;                // B = d²L/dq_dot du_dot, n x n_controls
  std::vector<event_derivation> events;  // one per model event
};

// sum |term| of the expanded guard plus sum |x dg/dx| over the symbols x it reads (see
// event_derivation::guard_scale).
GiNaC::ex guard_scale(const model& m, const GiNaC::ex& guard);

// Throws model_error when a set event breaks the boundedness condition.
events_derivation derive_events(const model& m, const derivation& d);

}  // namespace elgen
