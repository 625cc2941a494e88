// elsim's runs of models given as data (elgen::runtime::erased_model): the driver itself is
// compiled once into the runtime library (runtime/src/erased_runs.cpp); every model file that
// fits its capacities runs through it, so compiling a new model file compiles only the model's
// own functions (model_loader.cpp).

#include "elsim_model.hpp"

namespace elsim {

run_summary run_erased(const elgen::runtime::erased_model& model, const run_request& request) {
  using elgen::runtime::erased_model;
  if (request.options.integration == elgen::runtime::method::dopri5)
    return run_with<erased_model, elgen::runtime::dopri5_stages, false>(model, request);
  return run_with<erased_model, elgen::runtime::dop853_stages, false>(model, request);
}

}  // namespace elsim
