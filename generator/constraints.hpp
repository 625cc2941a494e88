#pragma once
// The force of a constraint that holds a quantity at its value (a rope's length l): relaxed into
// a coordinate r, the force is the generalized force on r that holds r at its value on the
// constrained motion, signed so that a pull towards smaller r is positive:
//   force = −(d/dt ∂L_r/∂ṙ − ∂L_r/∂r)   at r = value, ṙ = r̈ = 0, q̈ of the constrained motion,
// with L_r the Lagrangian of the relaxed model. Simple pendulum: m (l θ̇² + g cos θ).
//
// The relaxed kinetic energy must know how it depends on ṙ: a model given by [[body]] masses
// says so through its positions; a Lagrangian written as a string does not (its L is that of the
// constrained motion only). Controls are held constant (between moves).
//
// Model files declare it with [[constraint]] (model_constraints.cpp); `elgen derive` prints it.
// Not yet: the checker's entries, the trajectory column and the runs that watch it.

#include <ginac/ginac.h>

#include <optional>

#include "euler_lagrange.hpp"
#include "model.hpp"

namespace elgen {

// The force holding `relaxed` (a parameter's symbol) at its value, for a model of [[body]]
// masses; nothing for a model whose Lagrangian is given as L or T and V.
std::optional<GiNaC::ex> constraint_force(const model& m, const derivation& d, const GiNaC::ex& relaxed);

}  // namespace elgen
