// The driver of a run for models given as data (elgen::runtime::erased_model), with both pairs,
// compiled once into the runtime library: elsim runs every model file that fits the capacities
// through it, so compiling a new model file compiles only the model's own functions.

#include "elgen/runtime/detail/hybrid_run.hpp"
#include "elgen/runtime/erased_model.hpp"

ELGEN_DEFINE_RUNS(elgen::runtime::erased_model);
