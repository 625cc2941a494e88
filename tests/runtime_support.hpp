#pragma once
// Shared helpers of the runtime tests.

#include "elgen/runtime/system.hpp"

namespace elgen::testing {

// The model file's initial state as the system's state vector.
template <class Model>
typename elgen::runtime::lagrangian_system<Model>::vector default_state() {
  typename elgen::runtime::lagrangian_system<Model>::vector y;
  for (std::size_t i = 0; i < Model::n_state; ++i) y[static_cast<Eigen::Index>(i)] = Model::default_state[i];
  return y;
}

}  // namespace elgen::testing
