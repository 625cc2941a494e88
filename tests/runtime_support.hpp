#pragma once
// Shared helpers of the runtime tests (and of any test: no generator headers).

#include <algorithm>
#include <array>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "elgen/runtime/run.hpp"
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

// Sets the parameter `name` of a generated model's system (a name it does not have fails the test
// program at once: a misspelt parameter must not leave a default in place).
template <class Model>
void set_parameter(elgen::runtime::lagrangian_system<Model>& s, const std::string& name, double value) {
  for (std::size_t i = 0; i < Model::n_parameters; ++i)
    if (name == Model::parameter_names[i]) {
      s.p[i] = value;
      return;
    }
  throw std::invalid_argument("no parameter " + name);
}

// state_near_default, drawn again until it is not beyond any impact's guard at t = 0 with the
// parameters p (a run refuses to start inside a stop).
template <class Model>
typename elgen::runtime::lagrangian_system<Model>::vector state_near_default_outside_stops(
    std::mt19937_64& rng, const typename elgen::runtime::lagrangian_system<Model>::parameters& p) {
  while (true) {
    const auto y = state_near_default<Model>(rng);
    bool inside = false;
    if constexpr (Model::n_events > 0) {
      std::array<double, Model::n_events> g{};
      const std::array<double, Model::n_controls> held{};
      Model::guards(0.0, y.data(), Model::default_controls.data(), p.data(), held.data(), held.data(), g.data());
      for (std::size_t k = 0; k < Model::n_events; ++k)
        inside =
            inside || (elgen::runtime::detail::forbids_a_side(Model{}, k) && Model::event_directions[k] * g[k] > 0);
    }
    if (!inside) return y;
  }
}

// max |a - b| over max(1, max |b|).
template <class A, class B>
double scaled_difference(const A& a, const B& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1.0, b.cwiseAbs().maxCoeff());
}

}  // namespace elgen::testing
