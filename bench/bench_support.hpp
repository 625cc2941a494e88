#pragma once
// Shared by the benchmark programs: a reporter that keeps the median of repeated runs (time and
// counters) so that a program can print its own Markdown table with ratios measured in the
// same run, while the usual console report goes to standard error.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <string>
#include <vector>

namespace bench {

struct measurement {
  double time = 0;  // median real time, in the benchmark's time unit
  std::map<std::string, double> counters;
};

class median_reporter : public benchmark::ConsoleReporter {
 public:
  median_reporter() {
    SetOutputStream(&std::cerr);
    SetErrorStream(&std::cerr);
  }
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs) {
      if (r.run_type != Run::RT_Aggregate || r.aggregate_name != "median") continue;
      measurement m;
      m.time = r.GetAdjustedRealTime();
      for (const auto& [k, c] : r.counters) m.counters[k] = c.value;
      results[r.run_name.function_name + (r.run_name.args.empty() ? "" : "/" + r.run_name.args)] = m;
    }
    ConsoleReporter::ReportRuns(runs);
  }
  std::map<std::string, measurement> results;
};

// Runs every registered benchmark with `repetitions` repetitions; returns the medians by name.
inline std::map<std::string, measurement> run_all(int argc, char** argv, int repetitions) {
  std::vector<char*> args(argv, argv + argc);
  std::string reps = "--benchmark_repetitions=" + std::to_string(repetitions);
  std::string aggregates = "--benchmark_report_aggregates_only=true";
  args.push_back(reps.data());
  args.push_back(aggregates.data());
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  median_reporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return reporter.results;
}

// True when every name has a measurement (a --benchmark_filter may leave some out).
inline bool complete(const std::map<std::string, measurement>& r, const std::vector<std::string>& names) {
  for (const auto& n : names)
    if (!r.count(n)) {
      std::printf("(partial run: %s was not measured; no table)\n", n.c_str());
      return false;
    }
  return true;
}

inline std::string fmt(const char* format, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, x);
  return buf;
}

}  // namespace bench
