# elgen_add_model(<target> MODEL <file.toml> [OUTPUT_DIR <dir>] [LINEARIZATION [NO_LINEARIZED_RUNS]])
#
# Generates <name>.hpp from the model file into OUTPUT_DIR (default
# ${CMAKE_CURRENT_BINARY_DIR}/generated) at build time, whenever the model file or elgen
# changes, and makes <target> a library that compiles the generated code under
# -Wall -Wextra -Werror and carries its include directory and elgen::runtime to its users.
# The generated header is included as "<name>.hpp"; the model is elgen::models::<name>.
# LINEARIZATION also generates the Jacobians that sensitivities and periodic orbits need
# (elgen::runtime::state_transition; a simulator's --sensitivity and --periodic-orbit).
#
# The model's runs are compiled once, in the library: <name>_runs.cpp instantiates the runtime's
# driver for the model and both integration pairs (with LINEARIZATION also its state transition
# and periodic orbits), and <name>_runs.hpp, which users include to run the model, declares them
# (extern templates): a unit that runs the model compiles none of the driver. NO_LINEARIZED_RUNS
# keeps the linearization in the header (compiled under -Werror like the rest) but compiles no
# state transition or periodic orbits for the model (they are a large part of its compile).
function(elgen_add_model target)
  cmake_parse_arguments(PARSE_ARGV 1 ARG "LINEARIZATION;NO_LINEARIZED_RUNS" "MODEL;OUTPUT_DIR" "")
  if(NOT ARG_MODEL)
    message(FATAL_ERROR "elgen_add_model(${target}): MODEL <file.toml> is required")
  endif()
  get_filename_component(model_file "${ARG_MODEL}" ABSOLUTE)
  get_filename_component(model_name "${model_file}" NAME_WE)
  if(NOT ARG_OUTPUT_DIR)
    set(ARG_OUTPUT_DIR "${CMAKE_CURRENT_BINARY_DIR}/generated")
  endif()
  set(header "${ARG_OUTPUT_DIR}/${model_name}.hpp")
  set(linearization "")
  if(ARG_LINEARIZATION)
    set(linearization "--linearization")
  endif()
  add_custom_command(
    OUTPUT "${header}"
    COMMAND elgen::elgen generate "${model_file}" --output-dir "${ARG_OUTPUT_DIR}" ${linearization}
    DEPENDS "${model_file}" elgen::elgen
    COMMENT "elgen: generating ${model_name}.hpp from ${model_name}.toml"
    VERBATIM)
  # The runs, declared (<name>_runs.hpp, beside the header) and compiled once (keyed by target:
  # one model may have several targets, elgen_add_model and elgen_add_worksheet).
  set(runs_header "${ARG_OUTPUT_DIR}/${model_name}_runs.hpp")
  set(runs_source "${CMAKE_CURRENT_BINARY_DIR}/elgen_model_runs/${target}_runs.cpp")
  set(linearized_include "")
  set(linearized_declare "")
  set(linearized_define "")
  if(ARG_LINEARIZATION AND NOT ARG_NO_LINEARIZED_RUNS)
    set(linearized_include "#include \"elgen/runtime/periodic_orbit.hpp\"\n")
    set(linearized_declare "ELGEN_DECLARE_LINEARIZED_RUNS(elgen::models::${model_name});\n")
    set(linearized_define "ELGEN_DEFINE_LINEARIZED_RUNS(elgen::models::${model_name});\n")
  endif()
  file(GENERATE OUTPUT "${runs_header}" CONTENT
"// The runs of the model ${model_name}, compiled once in its library (elgen_add_model): include
// this to run the model (elgen::runtime::simulate); none of the runtime's driver is compiled here.
#pragma once
#include \"${model_name}.hpp\"
#include \"elgen/runtime/simulation.hpp\"
${linearized_include}
ELGEN_DECLARE_RUNS(elgen::models::${model_name});
${linearized_declare}")
  file(GENERATE OUTPUT "${runs_source}" CONTENT
"// Compiles the model ${model_name} and its runs once (elgen_add_model), under the warnings
// generated code must pass.
#include \"${model_name}_runs.hpp\"
#include \"elgen/runtime/detail/hybrid_run.hpp\"
ELGEN_DEFINE_RUNS(elgen::models::${model_name});
${linearized_define}")
  add_library(${target} STATIC "${runs_source}" "${header}")
  target_include_directories(${target} PUBLIC "$<BUILD_INTERFACE:${ARG_OUTPUT_DIR}>")
  target_link_libraries(${target} PUBLIC elgen::runtime)
  target_compile_features(${target} PUBLIC cxx_std_17)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Werror)
  set_target_properties(${target} PROPERTIES ELGEN_MODEL_HEADER "${header}" ELGEN_MODEL_NAME "${model_name}")
endfunction()

# Where elsim's sources are: the source tree sets this; an installed elgen has them in
# share/elgen/elsim.
if(NOT ELGEN_ELSIM_SOURCE_DIR)
  get_filename_component(_elgen_prefix "${CMAKE_CURRENT_LIST_DIR}/../../.." ABSOLUTE)
  set(ELGEN_ELSIM_SOURCE_DIR "${_elgen_prefix}/share/elgen/elsim" CACHE INTERNAL "elsim's sources")
endif()

# elgen_add_simulator(<target> MODELS <model targets>...)
#
# A program with elsim's command line (`<target> --list`, `<target> <model> --t-end ...`) for the
# models of the given elgen_add_model targets: what `elgen worksheet --simulator` runs.
function(elgen_add_simulator target)
  cmake_parse_arguments(PARSE_ARGV 1 ARG "" "" "MODELS")
  if(NOT TARGET CLI11::CLI11)
    find_package(CLI11 REQUIRED)
  endif()
  set(includes "")
  set(entries "")
  foreach(model_target IN LISTS ARG_MODELS)
    get_target_property(name ${model_target} ELGEN_MODEL_NAME)
    string(APPEND includes "#include \"${name}_runs.hpp\"\n")
    string(APPEND entries "      make_entry<elgen::models::${name}>(),\n")
  endforeach()
  set(registry "${CMAKE_CURRENT_BINARY_DIR}/${target}_registry.cpp")
  file(GENERATE OUTPUT "${registry}" CONTENT
"// Generated by elgen_add_simulator(${target}): the models this simulator knows.
#include \"elsim_model.hpp\"
${includes}
namespace elsim {
const std::vector<model_entry>& shipped_models() {
  static const std::vector<model_entry> models{
${entries}  };
  return models;
}
}  // namespace elsim
")
  add_executable(${target} "${ELGEN_ELSIM_SOURCE_DIR}/elsim_main.cpp" "${ELGEN_ELSIM_SOURCE_DIR}/model_loader.cpp"
                 "${ELGEN_ELSIM_SOURCE_DIR}/model_cache.cpp" "${ELGEN_ELSIM_SOURCE_DIR}/erased_runs.cpp" "${registry}")
  target_include_directories(${target} PRIVATE "${ELGEN_ELSIM_SOURCE_DIR}")
  find_package(Threads REQUIRED)  # --sweep's pool
  target_link_libraries(${target} PRIVATE elgen::runtime CLI11::CLI11 ${ARG_MODELS} ${CMAKE_DL_LIBS} Threads::Threads)
  # A model compiled at run time finds the runtime's compiled parts (csv_writer, ...) in the program.
  set_target_properties(${target} PROPERTIES ENABLE_EXPORTS ON)
  # `<target> PATH.toml` compiles a model file at run time with the same compiler, runtime
  # headers and C++ standard as the built-in models (see model_loader.hpp).
  # (The runtime's interface directories include Eigen's, which an installed elsim adds itself.)
  get_target_property(eigen_includes Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
  set(includes "$<TARGET_PROPERTY:elgen::runtime,INTERFACE_INCLUDE_DIRECTORIES>;${ELGEN_ELSIM_SOURCE_DIR}")
  set(base_flags "-std=c++17 -O2 -DNDEBUG -fPIC")
  set(flags "${base_flags} -I$<JOIN:${includes}, -I>")
  # A precompiled elsim_model.hpp (the runtime, Eigen, the standard library) for those models,
  # made with their flags: it saves each compile the parse of the headers. Rebuilt whenever a
  # header it read changes (DEPFILE); a model's cache key holds its identity.
  set(pch_dir "${CMAKE_CURRENT_BINARY_DIR}/${target}_pch")
  set(pch "${pch_dir}/elsim_pch.hpp")
  file(GENERATE OUTPUT "${pch}" CONTENT
"// ${target}'s precompiled header for models compiled at run time (elgen_add_simulator)
#include \"elsim_model.hpp\"
#include \"elgen/runtime/detail/hybrid_run.hpp\"
")
  add_custom_command(
    OUTPUT "${pch}.gch"
    COMMAND "${CMAKE_CXX_COMPILER}" -std=c++17 -O2 -DNDEBUG -fPIC "-I$<JOIN:${includes},;-I>" -x c++-header "${pch}"
            -o "${pch}.gch" -MD -MF "${pch_dir}/elsim_pch.d" -MT "${pch}.gch"
    DEPENDS "${pch}"
    DEPFILE "${pch_dir}/elsim_pch.d"
    COMMENT "Precompiling the runtime for ${target}'s models compiled at run time"
    COMMAND_EXPAND_LISTS VERBATIM)
  add_custom_target(${target}_pch DEPENDS "${pch}.gch")
  add_dependencies(${target} ${target}_pch)
  if(elgen_VERSION)  # an installed elgen (find_package); else the source tree's project
    set(_elgen_version "${elgen_VERSION}")
  else()
    set(_elgen_version "${PROJECT_VERSION}")
  endif()
  # Installed (cmake --install) and perhaps moved, the program finds elgen and the headers beside
  # itself in this layout rather than where it was built (model_loader.hpp).
  include(GNUInstallDirs)
  target_compile_definitions(${target} PRIVATE
    "ELSIM_SELF=\"$<TARGET_FILE:${target}>\""
    "ELSIM_BASE_FLAGS=\"${base_flags}\""
    "ELSIM_EXTERNAL_INCLUDES=\"$<JOIN:${eigen_includes}, >\""
    "ELSIM_INSTALL_BINDIR=\"${CMAKE_INSTALL_BINDIR}\""
    "ELSIM_INSTALL_INCLUDEDIR=\"${CMAKE_INSTALL_INCLUDEDIR}\""
    "ELSIM_INSTALL_DATADIR=\"${CMAKE_INSTALL_DATADIR}\""
    "ELSIM_ELGEN=\"$<TARGET_FILE:elgen::elgen>\""
    "ELSIM_CXX=\"${CMAKE_CXX_COMPILER}\""
    "ELSIM_FLAGS=\"${flags}\""
    "ELSIM_PCH=\"${pch}\""
    "ELSIM_VERSION=\"${_elgen_version}\"")
endfunction()

# elgen_add_worksheet(<target> MODEL <file.toml> [OUTPUT_DIR <dir>])
#
# Building <target> writes <dir>/<name>.md (default dir ${CMAKE_CURRENT_BINARY_DIR}/worksheets)
# with its figures: the model is generated and compiled (elgen_add_model), a one-model simulator
# is built (elgen_add_simulator, target <target>_simulator), and `elgen worksheet` runs the
# model file's [[experiment]] entries with it. Any model file works, inside models/ or not.
function(elgen_add_worksheet target)
  cmake_parse_arguments(PARSE_ARGV 1 ARG "" "MODEL;OUTPUT_DIR" "")
  if(NOT ARG_MODEL)
    message(FATAL_ERROR "elgen_add_worksheet(${target}): MODEL <file.toml> is required")
  endif()
  get_filename_component(model_file "${ARG_MODEL}" ABSOLUTE)
  if(NOT ARG_OUTPUT_DIR)
    set(ARG_OUTPUT_DIR "${CMAKE_CURRENT_BINARY_DIR}/worksheets")
  endif()
  elgen_add_model(${target}_model MODEL "${model_file}" OUTPUT_DIR "${CMAKE_CURRENT_BINARY_DIR}/${target}_generated")
  elgen_add_simulator(${target}_simulator MODELS ${target}_model)
  add_custom_target(${target}
    COMMAND elgen::elgen worksheet "${model_file}" --output-dir "${ARG_OUTPUT_DIR}"
            --simulator "$<TARGET_FILE:${target}_simulator>"
    DEPENDS ${target}_simulator "${model_file}"
    COMMENT "elgen: writing the worksheet of ${model_file}"
    VERBATIM)
endfunction()
