#pragma once
// "Did you mean ...?": the nearest of a list of names to one that was misspelt, for the
// messages of the model reader, the checker and the command lines; and the names the generator
// gives the events it adds (a rope's slack event), which the runtime recognizes.

#include <algorithm>
#include <string>
#include <string_view>
#include <vector>

namespace elgen::runtime {

// The event a unilateral constraint's force reaching zero is logged as, "slack:<name>": the
// generator appends one per rope to the model's events; a run ends there with outcome slack.
// (A model file's event names are identifiers, so no event of the file has this form.)
inline constexpr std::string_view slack_event_prefix = "slack:";
inline bool is_slack_event(std::string_view event_name) {
  return event_name.substr(0, slack_event_prefix.size()) == slack_event_prefix;
}

// Levenshtein distance: insertions, deletions and substitutions.
inline std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// The name of `names` nearest to `given` within max_distance edits; empty when none is.
inline std::string nearest_name(const std::string& given, const std::vector<std::string>& names,
                                std::size_t max_distance = 3) {
  std::string nearest;
  std::size_t best = max_distance + 1;
  for (const auto& n : names)
    if (const std::size_t d = edit_distance(given, n); d < best) best = d, nearest = n;
  return nearest;
}

// The first command-line argument that looks like an option ("--t-ned", "--t-ned=3") and is
// not one of `options`, with the nearest suggested: "--t-ned: unknown option; did you mean
// '--t-end'?"; empty when every option is known.
inline std::string unknown_option(const std::vector<std::string>& options, int argc, const char* const* argv) {
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a.rfind("--", 0) != 0 || a == "--") continue;
    a = a.substr(0, a.find('='));
    if (std::find(options.begin(), options.end(), a) != options.end()) continue;
    const std::string nearest = nearest_name(a, options, a.size() <= 6 ? 1 : 2);
    return a + ": unknown option" + (nearest.empty() ? "" : "; did you mean '" + nearest + "'?");
  }
  return {};
}

}  // namespace elgen::runtime
