#pragma once
// Emission of a model's C++ header: a struct elgen::models::<name> with compile-time sizes and
// names and static functions of (t, y, u, p) as CSE'd straight-line code. Same model, same bytes.

#include <string>

#include "euler_lagrange.hpp"
#include "events.hpp"
#include "model.hpp"

namespace elgen {

// The banner's version strings, exposed for tests.
std::string generator_version();
std::string ginac_version();

// The complete header <name>.hpp. `model_text` is the model file's content (hashed into the
// banner so a snapshot names exactly what it came from).
// FNV-1a 64 of a model file's bytes as 16 hex digits: the generated model_hash.
std::string model_file_hash(const std::string& model_text);

struct header_options {
  // The linearization: residual_jacobian, residual_parameter_jacobian, residual_time_derivative
  // and guard_jacobian, what the runtime's state_transition (sensitivities, periodic orbits)
  // needs. Off by default: for a many-body model it costs several times the derivation.
  bool linearization = false;
};

std::string generate_header(const model& m, const derivation& d, const events_derivation& e,
                            const std::string& model_text, const header_options& options = {});

}  // namespace elgen
