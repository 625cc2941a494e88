# What every simulator program shares, compiled once (elgen_add_simulator links it): the command
# line, runs, orbits, sweeps, and model files run by path (loader and cache).
add_library(elgen_simulator STATIC elsim_main.cpp orbit_commands.cpp model_loader.cpp model_cache.cpp erased_runs.cpp)
add_library(elgen::simulator ALIAS elgen_simulator)
target_include_directories(elgen_simulator PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_DATADIR}/elgen/elsim>)
find_package(Threads REQUIRED)  # --sweep's pool
target_link_libraries(elgen_simulator PUBLIC elgen::runtime PRIVATE CLI11::CLI11 ${CMAKE_DL_LIBS} Threads::Threads)
target_compile_options(elgen_simulator PRIVATE ${ELGEN_WARNINGS})
set_target_properties(elgen_simulator PROPERTIES EXPORT_NAME simulator POSITION_INDEPENDENT_CODE ON)

# elsim links every shipped model (elgen_add_simulator generates its registry).
set(model_targets "")
foreach(name IN LISTS ELGEN_SHIPPED_MODEL_NAMES)
  list(APPEND model_targets elgen_model_${name})
endforeach()
elgen_add_simulator(elsim MODELS ${model_targets})
target_compile_options(elsim PRIVATE ${ELGEN_WARNINGS})

# Sweeps over MPI ranks (mpirun -np K elsim ... --sweep ...): on by default when MPI is found.
find_package(MPI COMPONENTS CXX QUIET)
option(ELGEN_WITH_MPI "elsim spreads --sweep runs over MPI ranks" ${MPI_CXX_FOUND})
if(ELGEN_WITH_MPI)
  if(NOT MPI_CXX_FOUND)
    message(FATAL_ERROR "ELGEN_WITH_MPI is on but no MPI (C++) was found: install libopenmpi-dev or turn it off")
  endif()
  target_sources(elsim PRIVATE mpi_ranks.cpp)
  target_link_libraries(elsim PRIVATE MPI::MPI_CXX)
  target_compile_definitions(elsim PRIVATE ELSIM_WITH_MPI)
endif()
