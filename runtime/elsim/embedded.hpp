#pragma once
// elsim inside another program (the Python module `elgen`): the same options, checks, runs and
// messages as the command line, with what elsim would print kept in strings and a plain run's
// output kept in memory (kept_output) instead of written to CSV files.

#include <functional>
#include <string>
#include <vector>

#include "elsim_model.hpp"
#include "model_loader.hpp"

namespace elsim {

// Everything elsim's command line says (its options parsed; an embedding program sets the fields).
struct command_line {
  std::string model_name, method = "dop853", output = "-", events, poincare, orbit_event, zeno = "follow";
  std::string slack = "stop";
  std::string continued;       // --continue NAME=FROM:TO
  std::string section_points;  // --section-points FILE
  std::string period_scales;   // --period-scales inverse|proportional
  double step = 0;
  bool returns_given = false, switch_at_doubling = false;
  std::string describe_format = "text";
  std::vector<std::string> params, initials, sweeps;  // "name=value", "name=value", "NAME=FROM:TO:COUNT"
  std::vector<std::string> sensitivity_to;            // --sensitivity-to NAME: parameters
  bool list = false, describe = false, sensitivity = false, specialize = false, cache_info = false, cache_clear = false;
  elgen::runtime::run_options options;
  long long max_events = 1'000'000, returns = 1;
  double period = 0;
  unsigned threads = 0;
  command_line() { options.integrator.rtol = options.integrator.atol = 1e-10; }
  // --sensitivity or --sensitivity-to: a run with derivatives beside it.
  bool derivatives() const { return sensitivity || !sensitivity_to.empty(); }
  elgen::runtime::method integration() const {
    return method == "dopri5" ? elgen::runtime::method::dopri5 : elgen::runtime::method::dop853;
  }
};

// How a model file is loaded for these options (the cache entry they need).
loader_settings settings_for(const command_line& c);

// A plain run kept in memory.
struct kept_run {
  kept_output output;
  run_summary summary;
  // elsim's exit status for the same options: 0 (completed, or ended as modelled), 1 (the run
  // could not start), 2 (a usage error: nothing ran), 3 (a numerical failure: the output up to
  // there is kept).
  int status = 0;
  // What elsim would print on standard error, its summary line apart (empty after a completed run).
  std::string message;
};

// The checks of `c` that need no model (before a model file is compiled for it): 0, or elsim's
// exit status with its message.
int check_without_model(command_line c, std::string& message);

// `elsim MODEL <c's options>` as a plain run (no --sweep, --periodic-orbit, --describe), its
// output and event log kept: every check and message of elsim's. `c.output` and `c.events` are
// not used. `progress` is called with t at every output row; an exception it throws ends the run
// (status 1, its message; the rows so far kept).
kept_run run_kept(const model_entry& model, command_line c, std::function<void(double)> progress = {});

// elsim's whole command line run in this process, `arguments` without the program's name (a
// model file by path, never a built-in model of a program's own): what it would print on standard
// output and error into `out` and `err`; returns its exit status.
int run_command(const std::vector<std::string>& arguments, std::string& out, std::string& err);

}  // namespace elsim
