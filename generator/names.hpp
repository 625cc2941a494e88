#pragma once
// The names a model file may give (to itself, its coordinates, controls, parameters, outputs):
// every one becomes a C++ identifier in the generated code, and a column of elsim's files. A name
// is refused when that code would not compile, or would mean something else:
//   - not an identifier (letters, digits, '_', not starting with a digit);
//   - reserved by the C++ standard for the compiler and its library: starting with '_', or
//     containing "__" (__linux, _GNU_SOURCE, __int128);
//   - a keyword of C++ (up to C++20) or of GCC's dialect (typeof, asm);
//   - a macro the compiler or the libraries the generated code and elsim include define, in the
//     GNU dialect with NDEBUG set (NDEBUG, M_SQRT2, FP_NAN, EXIT_SUCCESS, linux): the list is taken
//     from the compiler when elgen is built (generator/CMakeLists.txt);
//   - a member of the generated struct (n_state, guards, mass_matrix): as the model's name it
//     would be a member named like its class, elsewhere a local that hides the member;
//   - a function, constant or column of the model files and elsim's output (t, sin, Pi, energy).
// Names ending in '_' are the generated code's own; the reader refuses them too (model.cpp).

#include <string>
#include <vector>

namespace elgen {

// Why `name` cannot be declared by a model file, as "'X' is reserved (...)", or empty when it can.
// An identifier is assumed (is_identifier checks that first).
std::string reserved_name_reason(const std::string& name);

// The members of the generated struct (codegen.hpp); a test checks the generated headers
// declare no other.
const std::vector<std::string>& generated_member_names();

// The macros taken from the compiler when elgen was built (those not starting with '_').
const std::vector<std::string>& compiler_macro_names();

}  // namespace elgen
