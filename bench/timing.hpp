#pragma once
// Wall-clock timing for the benchmark programs that time a call themselves (without Google
// Benchmark): the median of repeated calls.
#include <algorithm>
#include <chrono>
#include <vector>

namespace bench {

// The median wall time of `repetitions` calls of f, in seconds.
template <class F>
double median_seconds(F&& f, int repetitions) {
  std::vector<double> times;
  for (int r = 0; r < repetitions; ++r) {
    const auto start = std::chrono::steady_clock::now();
    f();
    times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  std::sort(times.begin(), times.end());
  return times[times.size() / 2];
}

}  // namespace bench
