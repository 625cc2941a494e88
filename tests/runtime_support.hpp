#pragma once
// Shared helpers of the runtime tests (and of any test: no generator headers).

#include <algorithm>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "elgen/runtime/system.hpp"

namespace elgen::testing {

// The stems of the model files (*.toml) in `dir`, sorted.
inline std::vector<std::string> model_files_in(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    if (entry.path().extension() == ".toml") names.push_back(entry.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

// The model file's initial state as the system's state vector.
template <class Model>
typename elgen::runtime::lagrangian_system<Model>::vector default_state() {
  typename elgen::runtime::lagrangian_system<Model>::vector y;
  for (std::size_t i = 0; i < Model::n_state; ++i) y[static_cast<Eigen::Index>(i)] = Model::default_state[i];
  return y;
}

// A state near the model's default one (angles and velocities moved by up to 0.3).
template <class Model>
typename elgen::runtime::lagrangian_system<Model>::vector state_near_default(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> shift(-0.3, 0.3);
  typename elgen::runtime::lagrangian_system<Model>::vector y;
  for (std::size_t i = 0; i < Model::n_state; ++i)
    y[static_cast<Eigen::Index>(i)] = Model::default_state[i] + shift(rng);
  return y;
}

// max |a - b| over max(1, max |b|).
template <class A, class B>
double scaled_difference(const A& a, const B& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1.0, b.cwiseAbs().maxCoeff());
}

}  // namespace elgen::testing
