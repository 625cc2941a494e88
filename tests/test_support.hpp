#pragma once
// Shared helpers of the generator tests: random points at which expressions are compared; files
// and commands for the tests that run the programs.

#include <ginac/ginac.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "elgen/runtime/text.hpp"
#include "model.hpp"

namespace elgen::testing {

// The four models of the swing paper, whose worksheets are committed.
// The models whose worksheets are shipped in worksheets/: the swing paper's, and the vibrating
// table (a branch of periodic orbits beside its brute-force diagram).
inline const std::vector<std::string> founding_models = {"seated_swing", "standing_swing", "orthogonal_pendulum",
                                                         "furze_pivot", "vibrating_table"};

// A file's bytes (empty when it cannot be read).
inline std::string read_text(const std::filesystem::path& p) { return elgen::runtime::read_file(p.string()); }

// A shell command's exit status (-1 when it did not exit normally).
inline int run_status(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

inline std::string model_path(const std::string& name) { return std::string(ELGEN_MODELS_DIR) + "/" + name + ".toml"; }

// A random point: parameters in [0.5, 2], coordinates in [-3, 3], velocities and accelerations
// in [-2, 2], controls in [-1, 1], t in [0, 5]. Exact rationals, so evaluation is exact up to
// the functions, which GiNaC evaluates at Digits.
inline GiNaC::exmap random_point(const model& m, std::mt19937_64& rng) {
  auto uniform = [&](double lo, double hi) {
    std::uniform_int_distribution<long> d(0, 1000000);
    return GiNaC::numeric(lo) + GiNaC::numeric(d(rng), 1000000) * GiNaC::numeric(hi - lo);
  };
  GiNaC::exmap p;
  for (const auto& q : m.parameters) p[q.symbol] = uniform(0.5, 2);
  for (const auto& c : m.coordinates) {
    p[c.q] = uniform(-3, 3);
    p[c.q_dot] = uniform(-2, 2);
    p[c.q_ddot] = uniform(-2, 2);
  }
  for (const auto& c : m.controls) {
    p[c.u] = uniform(-1, 1);
    p[c.u_dot] = 0;
    p[c.u_ddot] = 0;
  }
  p[m.t] = uniform(0, 5);
  return p;
}

// The value of `e` at `point`, evaluated with GiNaC at 40 digits.
inline GiNaC::numeric value_at(const GiNaC::ex& e, const GiNaC::exmap& point) {
  const GiNaC::ex v = GiNaC::evalf(e.subs(point));
  if (!GiNaC::is_a<GiNaC::numeric>(v)) throw std::runtime_error("not numeric after substitution");
  return GiNaC::ex_to<GiNaC::numeric>(v);
}

inline double as_double(const GiNaC::numeric& x) { return x.to_double(); }

// |a − b| relative to the larger magnitude (or to `scale` when that is larger).
inline double relative_difference(double a, double b, double scale = 0) {
  const double m = std::max({std::abs(a), std::abs(b), scale});
  return m == 0 ? 0 : std::abs(a - b) / m;
}

struct precision_guard {
  long saved = GiNaC::Digits;
  explicit precision_guard(long digits) { GiNaC::Digits = digits; }
  ~precision_guard() { GiNaC::Digits = saved; }
};

}  // namespace elgen::testing
