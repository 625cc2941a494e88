#pragma once
// `elgen worksheet`: a Markdown worksheet (math in $...$ and $$...$$) with SVG figures beside it:
// the model, the derivation step by step, the [[expect]] entries with their verdicts, and the
// [[experiment]] runs (simulated by a simulator program such as elsim, drawn with gnuplot).
// Every derived expression also appears in a "plain text" block in GiNaC syntax, one
// `key = expression` per line, so that scripts and tests can read the worksheet back.

#include <cstdint>
#include <string>
#include <vector>

#include "check.hpp"
#include "euler_lagrange.hpp"
#include "events.hpp"
#include "model.hpp"

namespace elgen {

struct worksheet_options {
  std::string output_dir;
  std::string simulator;  // program with elsim's command line
  // What the simulator is asked to run: the model's name where its built-in model was generated
  // from this very file (same hash), else the model file's path (compiled and cached by elsim).
  std::string simulated_model;
  std::string gnuplot = "gnuplot";
  bool run_experiments = true;
  std::string model_file;  // as shown in the banner (e.g. models/seated_swing.toml)
  bool html = false;       // DIR/<name>.html (KaTeX copied beside it) instead of DIR/<name>.md
  // A sweep's or a section's data file larger than this is not drawn (the experiment says why).
  std::uintmax_t max_points_file_bytes = std::uintmax_t{256} << 20;
};

struct worksheet_result {
  std::string markdown_path;          // the page written: <name>.md, or <name>.html
  std::vector<std::string> figures;   // paths of the SVG files written
  std::vector<std::string> problems;  // what could not be done (the worksheet says so too)
};

worksheet_result write_worksheet(const model& m, const derivation& d, const events_derivation& e,
                                 const std::vector<check_result>& checks, const worksheet_options& options);

// Words quoted for /bin/sh and joined by spaces.
std::string shell_words(const std::vector<std::string>& words);

// Reads `key = expression` lines of the worksheet's plain-text blocks.
std::vector<std::pair<std::string, std::string>> worksheet_plain_text(const std::string& markdown);

}  // namespace elgen
