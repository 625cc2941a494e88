// Benchmark 4 of the performance issue (the C++ side): reading, deriving and generating C++ for
// planar chains of N = 2..12 point masses, in process (as SymPy is timed in process by
// bench/peers/sympy_chain.py). Prints "N seconds" lines (median of repeated runs) on standard
// output for scripts/bench, which joins them with SymPy's times and the compile times; with the
// linearization (elgen generate --linearization) beside.
#include <fstream>
#include <sstream>

#include "bench_support.hpp"
#include "codegen.hpp"
#include "euler_lagrange.hpp"
#include "events.hpp"
#include "model.hpp"

namespace {

std::string model_text(int n) {
  std::ifstream in(std::string(ELGEN_BENCH_MODELS) + "/chain" + std::to_string(n) + ".toml");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// `linearization`: as `elgen generate --linearization` (the Jacobians sensitivities need too).
void generate(benchmark::State& state, bool linearization) {
  const int n = static_cast<int>(state.range(0));
  const std::string text = model_text(n), file = "chain" + std::to_string(n) + ".toml";
  std::size_t bytes = 0;
  for (auto _ : state) {
    const elgen::model m = elgen::parse_model(text, file);
    elgen::derive_options options;
    options.steps = false;  // as `elgen generate`
    const elgen::derivation d = elgen::derive(m, options);
    elgen::check_mass_matrix(m, d);
    const elgen::events_derivation e = elgen::derive_events(m, d);
    elgen::header_options header;
    header.linearization = linearization;
    bytes = elgen::generate_header(m, d, e, text, header).size();
  }
  state.counters["bytes"] = static_cast<double>(bytes);
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::RegisterBenchmark("generate", generate, false)->DenseRange(2, 12)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("linearized", generate, true)->DenseRange(2, 12)->Unit(benchmark::kMillisecond);
  const auto r = bench::run_all(argc, argv, 3);
  // "N seconds seconds-with-the-linearization"
  for (int n = 2; n <= 12; ++n) {
    const auto plain = r.find("generate/" + std::to_string(n)), linearized = r.find("linearized/" + std::to_string(n));
    if (plain != r.end() && linearized != r.end())
      std::printf("%d %.6f %.6f\n", n, plain->second.time / 1e3, linearized->second.time / 1e3);
  }
  return 0;
}
