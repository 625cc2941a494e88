cmake_minimum_required(VERSION 3.20)
project(elgen VERSION 0.1.0 LANGUAGES CXX)

# elgen: a symbolic-to-numeric Lagrangian code generator.
#   generator/  library elgen_core (GiNaC + CLN) and the program `elgen`
#   runtime/    library elgen_runtime (Eigen only) and the program `elsim`
#   models/     shipped model files, generated into the build tree by elgen_add_model
#   generated/  committed snapshots of the generated code (target update_generated)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ELGEN_BUILD_TESTS "Build the tests" ON)
option(ELGEN_BUILD_BENCH "Build the benchmarks (scripts/bench)" OFF)
option(ELGEN_BUILD_FUZZ "Build the libFuzzer target (scripts/fuzz, with clang)" OFF)

include(GNUInstallDirs)
find_package(PkgConfig REQUIRED)
pkg_check_modules(GINAC REQUIRED IMPORTED_TARGET ginac>=1.7)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(toml11 REQUIRED)
find_package(CLI11 REQUIRED)

# Warnings for our own code, errors by default (a clean build has none; a newer compiler with new
# warnings can build with -DELGEN_WERROR=OFF); generated code is always held to -Wall -Wextra -Werror.
option(ELGEN_WERROR "Treat warnings in elgen's own code as errors" ON)
set(ELGEN_WARNINGS -Wall -Wextra -Wpedantic)
if(ELGEN_WERROR)
  list(APPEND ELGEN_WARNINGS -Werror)
endif()
set(ELGEN_GENERATED_WARNINGS -Wall -Wextra -Werror)

add_subdirectory(generator)
add_subdirectory(runtime)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
set(ELGEN_ELSIM_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}/runtime/elsim" CACHE INTERNAL "elsim's sources")
include(elgenFunctions)

# The shipped models: each model file becomes a library target elgen_model_<name>.
file(GLOB ELGEN_SHIPPED_MODELS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/models/*.toml)
list(SORT ELGEN_SHIPPED_MODELS)
set(ELGEN_SHIPPED_MODEL_NAMES "")
set(ELGEN_SHIPPED_TWINS standing_swing)
set(ELGEN_SHIPPED_MODEL_HEADERS "")
foreach(model_file IN LISTS ELGEN_SHIPPED_MODELS)
  get_filename_component(model_name ${model_file} NAME_WE)
  elgen_add_model(elgen_model_${model_name} MODEL ${model_file} LINEARIZATION)
  # The shipped models whose ropes are followed built in (elsim <name> --slack follow): their
  # relaxed twins are built too. (The seated swing's twin is refused by elgen: a sudden lean with
  # the rope free would need an unbounded impulse along it.)
  if(model_name IN_LIST ELGEN_SHIPPED_TWINS)
    elgen_add_model(elgen_model_${model_name}_relaxed MODEL ${model_file} RELAXED)
    set_target_properties(elgen_model_${model_name} PROPERTIES ELGEN_MODEL_TWIN elgen_model_${model_name}_relaxed)
  endif()
  list(APPEND ELGEN_SHIPPED_MODEL_NAMES ${model_name})
  list(APPEND ELGEN_SHIPPED_MODEL_HEADERS ${CMAKE_CURRENT_BINARY_DIR}/generated/${model_name}.hpp)
endforeach()

add_subdirectory(runtime/elsim)
add_subdirectory(runtime/python)

# update_generated: refresh the committed snapshots in generated/ from the build tree.
add_custom_target(update_generated
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_SOURCE_DIR}/generated
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${ELGEN_SHIPPED_MODEL_HEADERS}
          ${CMAKE_CURRENT_SOURCE_DIR}/generated/
  DEPENDS ${ELGEN_SHIPPED_MODEL_HEADERS}
  COMMENT "Refreshing the committed snapshots in generated/"
  VERBATIM)

# worksheets: the founding models' worksheets (Markdown, SVG figures, CSV data) in worksheets/,
# committed; the runs use elsim and the figures gnuplot.
set(ELGEN_WORKSHEET_MODELS seated_swing standing_swing orthogonal_pendulum furze_pivot vibrating_table)
add_custom_target(worksheets
  COMMAND ${CMAKE_COMMAND} -DELGEN=$<TARGET_FILE:elgen> -DELSIM=$<TARGET_FILE:elsim>
          -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR} -DOUTPUT_DIR=${CMAKE_CURRENT_SOURCE_DIR}/worksheets
          "-DMODELS=${ELGEN_WORKSHEET_MODELS}" -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/worksheets.cmake
  DEPENDS elgen elsim
  COMMENT "Writing the worksheets in worksheets/"
  VERBATIM)

if(ELGEN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ELGEN_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(ELGEN_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# Installation and the CMake package: find_package(elgen) gives elgen::elgen, elgen::runtime,
# elgen::simulator, elgen_add_model() and elgen_add_simulator().
include(CMakePackageConfigHelpers)
install(TARGETS elgen elgen_runtime elgen_simulator EXPORT elgenTargets
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS elsim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The headers a simulator's generated program and the models it compiles at run time include.
install(FILES runtime/elsim/elsim_model.hpp runtime/elsim/elsim_follow.hpp runtime/elsim/simulator.hpp DESTINATION ${CMAKE_INSTALL_DATADIR}/elgen/elsim)
install(DIRECTORY runtime/include/elgen DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT elgenTargets NAMESPACE elgen:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/elgen)
configure_package_config_file(cmake/elgenConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/elgenConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/elgen)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/elgenConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/elgenConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/elgenConfigVersion.cmake
              cmake/elgenFunctions.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/elgen)
