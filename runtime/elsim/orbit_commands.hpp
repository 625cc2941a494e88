#pragma once
// elsim's periodic orbits: one orbit (--periodic-orbit EVENT) and its branch in a parameter
// (--continue NAME=FROM:TO), JSON on standard output, the branch as CSV.

#include <cstddef>
#include <string>

#include "elsim_model.hpp"

namespace elsim {

struct orbit_command {
  std::string event;       // --periodic-orbit
  std::size_t returns = 1; // --returns
  double period = 0;       // --period (models with explicit time)
  std::string continued;   // --continue NAME=FROM:TO; empty: one orbit
  double step = 0;         // --step (0: the default)
  std::string output;      // --output: the branch's CSV
};

// The exit status: 0 (the orbit found; the branch continued to the range's end), 2 (usage),
// 3 (no orbit; a branch that stopped early, its points so far written), 1 (writing failed).
int run_orbit_command(const orbit_command& c, const model_entry& model, const run_request& request);

}  // namespace elsim
