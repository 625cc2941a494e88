add_library(elgen_core STATIC
  expression.cpp
  model.cpp
  model_reader.cpp
  model_mechanics.cpp
  model_events.cpp
  model_constraints.cpp
  model_expectations.cpp
  model_experiments.cpp
  euler_lagrange.cpp
  constraints.cpp
  linearization.cpp
  polynomial.cpp
  canonical.cpp
  cse.cpp
  derivative.cpp
  printer.cpp
  codegen.cpp
  report.cpp
  events.cpp
  check.cpp
  trig_forms.cpp
  equation_match.cpp
  antiderivative.cpp
  display.cpp
  figures.cpp
  html.cpp
  escape.cpp
  names.cpp
  files.cpp
  toml_document.cpp
  "${CMAKE_CURRENT_BINARY_DIR}/reserved_macros.inc"
  mechanism.cpp
  worksheet.cpp)
add_library(elgen::core ALIAS elgen_core)
target_include_directories(elgen_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(elgen_core PUBLIC PkgConfig::GINAC elgen::runtime PRIVATE Eigen3::Eigen toml11::toml11)
target_compile_features(elgen_core PUBLIC cxx_std_17)
target_compile_options(elgen_core PRIVATE ${ELGEN_WARNINGS})
target_compile_definitions(elgen_core PRIVATE ELGEN_VERSION="${PROJECT_VERSION}")
# GiNaC and the standard library's common headers, parsed once for all the generator's units.
target_precompile_headers(elgen_core PRIVATE <ginac/ginac.h> <algorithm> <map> <optional> <set> <sstream> <string>
  <vector>)

add_executable(elgen elgen_main.cpp)
add_executable(elgen::elgen ALIAS elgen)
target_link_libraries(elgen PRIVATE elgen_core CLI11::CLI11)
target_compile_options(elgen PRIVATE ${ELGEN_WARNINGS})

# The macros a model's names must not be (names.hpp): what this compiler and the headers the
# generated code, the runtime and elsim include define, in the GNU dialect with NDEBUG set.
set(macro_list "${CMAKE_CURRENT_BINARY_DIR}/reserved_macros.txt")
set(macro_includes "${PROJECT_SOURCE_DIR}/runtime/include;${PROJECT_SOURCE_DIR}/runtime/elsim;$<TARGET_PROPERTY:Eigen3::Eigen,INTERFACE_INCLUDE_DIRECTORIES>")
add_custom_command(
  OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/reserved_macros.inc"
  COMMAND "${CMAKE_CXX_COMPILER}" -std=gnu++17 -DNDEBUG -dM -E "-I$<JOIN:${macro_includes},;-I>"
          "${PROJECT_SOURCE_DIR}/cmake/macro_probe.cpp" -o "${macro_list}"
  COMMAND "${CMAKE_COMMAND}" "-DMACROS=${macro_list}" "-DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/reserved_macros.inc"
          -P "${PROJECT_SOURCE_DIR}/cmake/reserved_macros.cmake"
  DEPENDS "${PROJECT_SOURCE_DIR}/cmake/macro_probe.cpp" "${PROJECT_SOURCE_DIR}/cmake/reserved_macros.cmake"
  COMMENT "Listing the compiler's and libraries' macros (names a model file cannot use)"
  COMMAND_EXPAND_LISTS VERBATIM)
