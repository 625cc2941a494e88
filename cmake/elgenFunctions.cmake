# elgen_add_model(<target> MODEL <file.toml> [OUTPUT_DIR <dir>] [LINEARIZATION [NO_LINEARIZED_RUNS]]
#                 [PAIRS dopri5|dop853 ...] [RELAXED])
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
# PAIRS compiles the runs of the integration pairs named only (default both; each is about half
# of the plain runs' compile): a run with another pair throws std::logic_error saying so.
# RELAXED makes the model's relaxed twin instead (elgen generate --relaxed): <name>_relaxed.hpp,
# elgen::models::<name>_relaxed, whose ropes can go slack.
function(elgen_add_model target)
  cmake_parse_arguments(PARSE_ARGV 1 ARG "LINEARIZATION;NO_LINEARIZED_RUNS;RELAXED" "MODEL;OUTPUT_DIR" "PAIRS")
  if(NOT ARG_PAIRS)
    set(ARG_PAIRS dopri5 dop853)
  endif()
  set(pairs_declare "")
  set(pairs_define "")
  foreach(pair IN LISTS ARG_PAIRS)
    if(NOT pair MATCHES "^(dopri5|dop853)$")
      message(FATAL_ERROR "elgen_add_model(${target}): PAIRS names dopri5 or dop853, not '${pair}'")
    endif()
  endforeach()
  foreach(pair dopri5 dop853)
    if(pair IN_LIST ARG_PAIRS)
      string(APPEND pairs_declare "ELGEN_DECLARE_RUNS_OF_PAIR(<model>, ::elgen::runtime::${pair}_stages);\n")
      string(APPEND pairs_define "ELGEN_DEFINE_RUNS_OF_PAIR(<model>, ::elgen::runtime::${pair}_stages);\n")
    else()
      string(APPEND pairs_declare "ELGEN_DECLARE_MISSING_RUNS_OF_PAIR(<model>, ::elgen::runtime::${pair}_stages);\n")
      string(APPEND pairs_define "ELGEN_DEFINE_MISSING_RUNS_OF_PAIR(<model>, ::elgen::runtime::${pair}_stages, \"${pair}\")\n")
    endif()
  endforeach()
  if(NOT ARG_MODEL)
    message(FATAL_ERROR "elgen_add_model(${target}): MODEL <file.toml> is required")
  endif()
  get_filename_component(model_file "${ARG_MODEL}" ABSOLUTE)
  get_filename_component(model_name "${model_file}" NAME_WE)
  get_filename_component(model_file_name "${model_file}" NAME)
  set(relaxed "")
  if(ARG_RELAXED)
    set(model_name "${model_name}_relaxed")
    set(relaxed "--relaxed")
  endif()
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
    COMMAND elgen::elgen generate "${model_file}" --output-dir "${ARG_OUTPUT_DIR}" ${linearization} ${relaxed}
    DEPENDS "${model_file}" elgen::elgen
    COMMENT "elgen: generating ${model_name}.hpp from ${model_file_name}"
    VERBATIM)
  # The runs, declared (<name>_runs.hpp, beside the header) and compiled once (keyed by target:
  # one model may have several targets, elgen_add_model and elgen_add_worksheet).
  set(runs_header "${ARG_OUTPUT_DIR}/${model_name}_runs.hpp")
  set(runs_source "${CMAKE_CURRENT_BINARY_DIR}/elgen_model_runs/${target}_runs.cpp")
  set(linearized_include "")
  set(linearized_declare "")
  set(linearized_define "")
  if(ARG_LINEARIZATION AND NOT ARG_NO_LINEARIZED_RUNS)
    set(linearized_include "#include \"elgen/runtime/continuation.hpp\"\n")
    set(linearized_declare "ELGEN_DECLARE_LINEARIZED_RUNS(elgen::models::${model_name});\n")
    set(linearized_define "ELGEN_DEFINE_LINEARIZED_RUNS(elgen::models::${model_name});\n")
  endif()
  string(REPLACE "<model>" "elgen::models::${model_name}" pairs_declare "${pairs_declare}")
  string(REPLACE "<model>" "elgen::models::${model_name}" pairs_define "${pairs_define}")
  file(GENERATE OUTPUT "${runs_header}" CONTENT
"// The runs of the model ${model_name}, compiled once in its library (elgen_add_model): include
// this to run the model (elgen::runtime::simulate); none of the runtime's driver is compiled here.
#pragma once
#include \"${model_name}.hpp\"
#include \"elgen/runtime/simulation.hpp\"
${linearized_include}
${pairs_declare}${linearized_declare}")
  file(GENERATE OUTPUT "${runs_source}" CONTENT
"// Compiles the model ${model_name} and its runs once (elgen_add_model), under the warnings
// generated code must pass.
#include \"${model_name}_runs.hpp\"
#include \"elgen/runtime/detail/hybrid_run.hpp\"
${pairs_define}${linearized_define}")
  add_library(${target} STATIC "${runs_source}" "${header}")
  target_include_directories(${target} PUBLIC "$<BUILD_INTERFACE:${ARG_OUTPUT_DIR}>")
  target_link_libraries(${target} PUBLIC elgen::runtime)
  _elgen_runs_pch()
  target_precompile_headers(${target} REUSE_FROM _elgen_runs_pch)
  target_compile_features(${target} PUBLIC cxx_std_17)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Werror)
  set_target_properties(${target} PROPERTIES ELGEN_MODEL_HEADER "${header}" ELGEN_MODEL_NAME "${model_name}")
endfunction()

# The runtime's driver, linearization and Eigen, precompiled once per project for every model's
# runs (each would otherwise parse them again), with the flags the runs are compiled with.
function(_elgen_runs_pch)
  if(TARGET _elgen_runs_pch)
    return()
  endif()
  set(source "${CMAKE_BINARY_DIR}/elgen_runs_pch/runs_pch.cpp")
  file(GENERATE OUTPUT "${source}" CONTENT "// Makes the precompiled runtime of the models' runs (elgen_add_model).\n")
  add_library(_elgen_runs_pch OBJECT "${source}")
  target_link_libraries(_elgen_runs_pch PRIVATE elgen::runtime)
  target_compile_options(_elgen_runs_pch PRIVATE -Wall -Wextra -Werror)
  target_precompile_headers(_elgen_runs_pch PRIVATE "<elgen/runtime/detail/hybrid_run.hpp>"
    "<elgen/runtime/continuation.hpp>")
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
  set(includes "")
  set(entries "")
  set(twins "")
  foreach(model_target IN LISTS ARG_MODELS)
    get_target_property(name ${model_target} ELGEN_MODEL_NAME)
    get_target_property(twin ${model_target} ELGEN_MODEL_TWIN)
    string(APPEND includes "#include \"${name}_runs.hpp\"\n")
    if(twin)  # a model with a rope and its relaxed twin (ELGEN_MODEL_TWIN): --slack follow built in
      string(APPEND includes "#include \"${name}_relaxed_runs.hpp\"\n#include \"elsim_follow.hpp\"\n")
      string(APPEND entries "      make_following_entry<elgen::models::${name}, elgen::models::${name}_relaxed>(),\n")
      list(APPEND twins ${twin})
    else()
      string(APPEND entries "      make_entry<elgen::models::${name}>(),\n")
    endif()
  endforeach()
  _elgen_simulator_facts(facts "$<TARGET_FILE:${target}>" "")
  set(program "${CMAKE_CURRENT_BINARY_DIR}/${target}_program.cpp")
  file(GENERATE OUTPUT "${program}" CONTENT
"// Generated by elgen_add_simulator(${target}): the models this simulator knows, the facts of
// its build and its main; the rest is the library elgen::simulator.
#include \"elsim_model.hpp\"
#include \"simulator.hpp\"
${includes}#ifdef ELSIM_WITH_MPI
#include \"mpi_ranks.hpp\"
#endif

namespace elsim {

const std::vector<model_entry>& shipped_models() {
  static const std::vector<model_entry> models{
${entries}  };
  return models;
}

${facts}
const rank_transport* simulator_ranks() {
#ifdef ELSIM_WITH_MPI
  return &mpi_rank_transport();
#else
  return nullptr;
#endif
}

}  // namespace elsim

int main(int argc, char** argv) { return elsim::simulator_main(argc, argv); }
")
  add_executable(${target} "${program}")
  target_link_libraries(${target} PRIVATE elgen::simulator ${ARG_MODELS} ${twins})
  add_dependencies(${target} _elgen_models_pch)
  # A model compiled at run time finds the runtime's compiled parts (csv_writer, ...) in the program.
  set_target_properties(${target} PROPERTIES ENABLE_EXPORTS ON)
endfunction()

# Sets <out_var> to the C++ definition of elsim::simulator_build_facts() for a program whose file
# is <self> (a generator expression) and, for a program that is a library (the Python module),
# installed in <librarydir> relative to the prefix (empty: an executable). Every such program
# compiles model files with the same compiler, flags and headers, so one cache serves them all.
function(_elgen_simulator_facts out_var self librarydir)
  # `<program> PATH.toml` compiles a model file at run time with the same compiler, runtime
  # headers and C++ standard as the built-in models (see model_loader.hpp), against the
  # project's precompiled runtime (_elgen_models_pch).
  get_target_property(eigen_includes Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
  set(model_includes "$<TARGET_PROPERTY:elgen::runtime,INTERFACE_INCLUDE_DIRECTORIES>;${ELGEN_ELSIM_SOURCE_DIR}")
  # -fno-gnu-unique: a model's inline data (its names, defaults) stays its own library's, even
  # where a process loads two versions of one model (the Python module, a file edited between
  # loads): GCC's unique symbols would bind the second to the first's (-Bsymbolic binds the rest).
  set(base_flags "-std=c++17 -O2 -DNDEBUG -fPIC -fno-gnu-unique")
  set(flags "${base_flags} -I$<JOIN:${model_includes}, -I>")
  _elgen_models_pch("${base_flags}" "${model_includes}" pch)
  if(elgen_VERSION)  # an installed elgen (find_package); else the source tree's project
    set(version "${elgen_VERSION}")
  else()
    set(version "${PROJECT_VERSION}")
  endif()
  # Installed (cmake --install) and perhaps moved, the program finds elgen and the headers beside
  # itself in this layout rather than where it was built (model_loader.hpp).
  include(GNUInstallDirs)
  if(librarydir)
    set(library_line "    f.install_librarydir = R\"elsim(${librarydir})elsim\";\n")
  else()
    set(library_line "")
  endif()
  # Paths and flags go into raw string literals, which hold any character but the delimiter.
  set(${out_var} "const build_facts& simulator_build_facts() {
  static const build_facts facts = [] {
    build_facts f;
    f.self = R\"elsim(${self})elsim\";
    f.elgen = R\"elsim($<TARGET_FILE:elgen::elgen>)elsim\";
    f.compiler = R\"elsim(${CMAKE_CXX_COMPILER})elsim\";
    f.flags = R\"elsim(${flags})elsim\";
    f.base_flags = R\"elsim(${base_flags})elsim\";
    f.external_includes = R\"elsim($<JOIN:${eigen_includes}, >)elsim\";
    f.pch = R\"elsim(${pch})elsim\";
    f.version = R\"elsim(${version})elsim\";
    f.install_bindir = R\"elsim(${CMAKE_INSTALL_BINDIR})elsim\";
    f.install_includedir = R\"elsim(${CMAKE_INSTALL_INCLUDEDIR})elsim\";
    f.install_datadir = R\"elsim(${CMAKE_INSTALL_DATADIR})elsim\";
${library_line}    return f;
  }();
  return facts;
}
" PARENT_SCOPE)
endfunction()

# The precompiled elsim_model.hpp (the runtime, Eigen, the standard library) that models compiled
# at run time by the project's simulators use, made once per build tree with their flags: it
# saves each compile the parse of the headers. Rebuilt whenever a header it read changes
# (DEPFILE); a model's cache key holds its identity. Sets <out_var> to the header's path (the
# .gch beside it).
function(_elgen_models_pch base_flags includes out_var)
  set(pch_dir "${CMAKE_BINARY_DIR}/elgen_models_pch")
  set(pch "${pch_dir}/elsim_pch.hpp")
  set(${out_var} "${pch}" PARENT_SCOPE)
  if(TARGET _elgen_models_pch)
    return()
  endif()
  file(GENERATE OUTPUT "${pch}" CONTENT
"// The precompiled runtime for models compiled at run time by this project's simulators
#include \"elsim_model.hpp\"
#include \"elgen/runtime/detail/hybrid_run.hpp\"
")
  separate_arguments(flag_list UNIX_COMMAND "${base_flags}")
  add_custom_command(
    OUTPUT "${pch}.gch"
    COMMAND "${CMAKE_CXX_COMPILER}" ${flag_list} "-I$<JOIN:${includes},;-I>" -x c++-header "${pch}"
            -o "${pch}.gch" -MD -MF "${pch_dir}/elsim_pch.d" -MT "${pch}.gch"
    DEPENDS "${pch}"
    DEPFILE "${pch_dir}/elsim_pch.d"
    COMMENT "Precompiling the runtime for models compiled at run time"
    COMMAND_EXPAND_LISTS VERBATIM)
  add_custom_target(_elgen_models_pch DEPENDS "${pch}.gch")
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
