#pragma once
// `elgen derive` output: the derivation as plain text, LaTeX or JSON (keys in docs/file-formats.md).

#include <string>

#include "euler_lagrange.hpp"
#include "events.hpp"
#include "linearization.hpp"
#include "model.hpp"

namespace elgen {

// latex: a fragment (align* blocks, for a document of one's own); latex_document: the same as a
// document pdflatex compiles (--standalone).
enum class report_format { text, latex, latex_document, json };

// A symbolic matrix as a LaTeX pmatrix of display forms.
std::string matrix_latex(const model& m, const GiNaC::matrix& a);

std::string derivation_report(const model& m, const derivation& d, const events_derivation& e, report_format format,
                              const small_oscillations* linearization = nullptr);

}  // namespace elgen
