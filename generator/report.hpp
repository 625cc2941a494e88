#pragma once
// `elgen derive` output: the derivation as plain text, LaTeX or JSON (keys as in DESIGN.md).

#include <string>

#include "euler_lagrange.hpp"
#include "events.hpp"
#include "model.hpp"

namespace elgen {

enum class report_format { text, latex, json };

std::string derivation_report(const model& m, const derivation& d, const events_derivation& e,
                              report_format format);

// An expression in LaTeX, with coordinates as \theta_{1}, velocities as \dot{\theta}_{1}.
std::string to_latex(const GiNaC::ex& e);

// An expression in GiNaC's input syntax, terms in canonical order (reads back with the parser).
std::string to_text(const GiNaC::ex& e);

// A JSON string literal.
std::string json_string(const std::string& s);

}  // namespace elgen
