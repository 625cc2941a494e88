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

// How well lagrangian_system::held_force_rates gives the rates of the forces of the stops `s`
// holds at (t, y): against a fourth-order central difference of those forces along the motion
// (t + d, y + d dy/dt in contact, d well below the time the forces take to change), each
// difference over |that rate| + |the force| / (1 s). held_force_rates differences over 1e-7 s:
// a first-order error of about 1e-7 |lambda''| / |lambda'|.
struct force_rate_check {
  double error = 0;         // the largest of those
  double largest_rate = 0;  // the largest |rate| (a check of a rate that is zero proves little)
};
template <class Model>
force_rate_check check_held_force_rates(const elgen::runtime::lagrangian_system<Model>& s, double t,
                                        const typename elgen::runtime::lagrangian_system<Model>::vector& y) {
  using system_t = elgen::runtime::lagrangian_system<Model>;
  constexpr int n = system_t::n;
  typename system_t::held_solution now;
  typename system_t::coordinates q_ddot;
  s.contact_force(t, y, &q_ddot, nullptr, &now);
  typename system_t::vector dy;
  dy << y.template tail<n>(), q_ddot;
  typename system_t::contact_forces rate{};
  s.held_force_rates(t, y, dy, now, rate);
  auto forces = [&](double d) {
    typename system_t::contact_forces f{};
    s.contact_force(t + d, typename system_t::vector(y + d * dy), nullptr, &f);
    return f;
  };
  double fastest = 0;  // 1/s: the forces' relative rate, which sets the difference's step
  for (std::size_t i = 0; i < s.contact.count; ++i)
    fastest = std::max(fastest, std::abs(rate[i]) / std::max(std::abs(now.lambda[i]), 1e-300));
  const double d = 1e-3 / (1 + fastest);
  const auto p1 = forces(d), m1 = forces(-d), p2 = forces(2 * d), m2 = forces(-2 * d);
  force_rate_check out;
  for (std::size_t i = 0; i < s.contact.count; ++i) {
    const double reference = (8 * (p1[i] - m1[i]) - (p2[i] - m2[i])) / (12 * d);
    out.error = std::max(out.error, std::abs(rate[i] - reference) / (std::abs(reference) + std::abs(now.lambda[i])));
    out.largest_rate = std::max(out.largest_rate, std::abs(reference));
  }
  return out;
}

// check_held_force_rates at `trials` states: draw(rng) gives each (t, y); the largest error and
// the largest rate over them.
template <class Model, class Draw>
force_rate_check check_held_force_rates_at(const elgen::runtime::lagrangian_system<Model>& s, Draw draw,
                                           std::mt19937_64& rng, int trials = 20) {
  force_rate_check worst;
  for (int trial = 0; trial < trials; ++trial) {
    const auto [t, y] = draw(rng);
    const force_rate_check c = check_held_force_rates(s, t, y);
    worst.error = std::max(worst.error, c.error);
    worst.largest_rate = std::max(worst.largest_rate, c.largest_rate);
  }
  return worst;
}

}  // namespace elgen::testing
