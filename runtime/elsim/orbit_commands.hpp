#pragma once
// elsim's periodic orbits: one orbit (--periodic-orbit EVENT), its branch in a parameter
// (--continue NAME=FROM:TO) and a sweep of orbits (--sweep NAME=FROM:TO:COUNT), JSON on standard
// output, the branch or sweep as CSV.

#include <cstddef>
#include <string>

#include "elsim_model.hpp"

namespace elsim {

struct orbit_command {
  std::string event;        // --periodic-orbit
  std::size_t returns = 1;  // --returns
  double period = 0;        // --period (models with explicit time)
  // --period-scales: the period changes with the continued or swept parameter as
  // (value / FROM)^period_exponent (-1 inverse: a forcing frequency; 1 proportional; 0 fixed).
  int period_exponent = 0;
  std::string continued;            // --continue NAME=FROM:TO; empty: one orbit
  double step = 0;                  // --step (0: the default)
  bool switch_at_doubling = false;  // --switch
  std::string sweep;                // --sweep NAME=FROM:TO:COUNT: one orbit per value, each from the last
  std::string output;               // --output: the branch's CSV
  std::string section_points;       // --section-points: each branch point's K returns, as CSV
  bool returns_given = false;       // --returns on the command line (else a seed chooses K)
  // No --initial: the start is a settled section point of a plain run from the defaults.
  bool seeded = false;
};

// A start for Newton's method from a plain run: its section points after a transient, and the
// best near-return among the next returns for K = 1..4 (only the given K with --returns).
struct orbit_seed {
  bool ok = false;
  std::string problem;                  // why there is none
  double t = 0;                         // the section point's time
  std::vector<double> state, controls;  // just after the section event
  std::size_t returns = 1;              // K
  double distance = 0;                  // max |y_{i+K} - y_i| / max(1, max |y_i|) (and |t_{i+K} - t_i - T| / T)
  std::size_t points = 0;               // section points the run had
};
orbit_seed seed_orbit(const orbit_command& c, const model_entry& model, const run_request& request);

// The exit status: 0 (the orbit found; the branch continued to the range's end), 2 (usage),
// 3 (no orbit; a branch that stopped early, its points so far written), 1 (writing failed).
int run_orbit_command(const orbit_command& c, const model_entry& model, const run_request& request);

}  // namespace elsim
