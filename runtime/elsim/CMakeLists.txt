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
  target_link_libraries(elsim PRIVATE MPI::MPI_CXX)
  target_compile_definitions(elsim PRIVATE ELSIM_WITH_MPI)
endif()
