// elgen worksheet: the founding worksheets build with valid figures, their derived equations
// read back equal the derivation, the committed copies are current, and a missing simulator or
// plotter is reported without losing the rest of the worksheet.
#include "worksheet.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "constraints.hpp"
#include "escape.hpp"
#include "expression.hpp"
#include "figures.hpp"
#include "linearization.hpp"
#include "printer.hpp"
#include "rope_model.hpp"
#include "test_support.hpp"

using namespace elgen;
using ::testing::HasSubstr;
using ::testing::Not;
namespace fs = std::filesystem;

namespace {

const std::vector<std::string>& founding = elgen::testing::founding_models;

std::string read(const fs::path& p) { return elgen::testing::read_text(p); }
int run(const std::string& command) { return elgen::testing::run_status(command); }

fs::path scratch(const std::string& name) {
  const fs::path p = fs::path(ELGEN_TEST_WORK_DIR) / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

// Builds the founding worksheets into `dir` the way the `worksheets` target does.
void build_founding(const fs::path& dir) {
  std::string models;
  for (const auto& m : founding) models += (models.empty() ? "" : ";") + m;
  const std::string cmd = std::string("cmake -DELGEN=") + ELGEN_EXE + " -DELSIM=" + ELSIM_EXE +
                          " -DSOURCE_DIR=" + ELGEN_SOURCE_DIR + " -DOUTPUT_DIR=" + dir.string() +
                          " '-DMODELS=" + models + "' -P " + ELGEN_SOURCE_DIR + "/cmake/worksheets.cmake > " +
                          (dir / "build.log").string() + " 2>&1";
  ASSERT_EQ(run(cmd), 0) << read(dir / "build.log");
}

// Well-formed XML, in the small subset an SVG file uses: balanced tags, quoted attributes.
std::string xml_problem(const std::string& s) {
  std::vector<std::string> open;
  std::size_t i = 0;
  while ((i = s.find('<', i)) != std::string::npos) {
    if (s.compare(i, 4, "<!--") == 0) {
      const auto end = s.find("-->", i);
      if (end == std::string::npos) return "unterminated comment";
      i = end + 3;
      continue;
    }
    if (s.compare(i, 9, "<![CDATA[") == 0) {
      const auto end = s.find("]]>", i);
      if (end == std::string::npos) return "unterminated CDATA";
      i = end + 3;
      continue;
    }
    std::size_t end = i + 1;
    char quote = 0;
    for (; end < s.size(); ++end) {
      if (quote) {
        if (s[end] == quote) quote = 0;
      } else if (s[end] == '"' || s[end] == '\'') {
        quote = s[end];
      } else if (s[end] == '>') {
        break;
      }
    }
    if (end >= s.size()) return "unterminated tag at " + std::to_string(i);
    const std::string tag = s.substr(i + 1, end - i - 1);
    i = end + 1;
    if (tag.empty()) return "empty tag";
    if (tag[0] == '?' || tag[0] == '!') continue;
    if (tag[0] == '/') {
      const std::string name = tag.substr(1, tag.find_first_of(" \t\n") - 1);
      if (open.empty() || open.back() != name)
        return "</" + name + "> closes <" + (open.empty() ? std::string("nothing") : open.back()) + ">";
      open.pop_back();
      continue;
    }
    if (tag.back() == '/') continue;
    open.push_back(tag.substr(0, tag.find_first_of(" \t\n")));
  }
  if (!open.empty()) return "<" + open.back() + "> is never closed";
  return "";
}

// The number of coordinate pairs gnuplot drew for the figure's first curve (its paths inside
// the group gnuplot_plot_1): a plotted curve has many, an empty one none.
std::size_t first_curve_points(const std::string& svg) {
  const auto begin = svg.find("<g id=\"gnuplot_plot_1\"");
  if (begin == std::string::npos) return 0;
  const auto end = svg.find("<g id=\"gnuplot_plot_2\"", begin);
  const std::string group = svg.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
  std::size_t points = 0;
  for (std::size_t i = 0; (i = group.find(" d='", i)) != std::string::npos;) {
    const auto close = group.find('\'', i + 4);
    for (std::size_t k = i + 4; k < close; ++k) points += group[k] == ',' ? 1 : 0;
    i = close;
  }
  // Points (a sweep's or a section's figure): one marker each.
  for (std::size_t i = 0; (i = group.find("<use xlink:href='#gpPt", i)) != std::string::npos; ++i) ++points;
  return points;
}

std::vector<std::string> links(const std::string& markdown, const std::string& extension) {
  std::vector<std::string> out;
  const std::regex link("\\]\\(([^)]+\\." + extension + ")\\)");
  for (auto it = std::sregex_iterator(markdown.begin(), markdown.end(), link); it != std::sregex_iterator(); ++it)
    out.push_back((*it)[1]);
  return out;
}

// Every plain-text line of the worksheet, parsed, against the derivation.
void expect_plain_text_equals_derivation(const model& m, const derivation& d, const events_derivation& e,
                                         const std::string& markdown) {
  std::map<std::string, GiNaC::ex> derived;
  derived["L"] = d.lagrangian;
  derived["E"] = d.energy;
  for (std::size_t k = 0; k < m.n(); ++k) {
    const std::string q = m.coordinates[k].name;
    derived["dL/d" + q + "_dot"] = d.dL_dqdot[k];
    derived["d/dt dL/d" + q + "_dot"] = d.ddt_dL_dqdot[k];
    derived["dL/d" + q] = d.dL_dq[k];
    if (!d.dD_dqdot[k].is_zero()) derived["dD/d" + q + "_dot"] = d.dD_dqdot[k];
    if (!m.generalized_forces[k].is_zero()) derived["Q_" + q] = m.generalized_forces[k];
    derived["EL_" + q] = d.residual[k];
    derived["f[" + q + "]"] = d.forcing[k];
    derived["p_" + q] = d.momenta[k];
    if (d.accelerations) derived[q + "_ddot"] = (*d.accelerations)[k];
    for (std::size_t j = k; j < m.n(); ++j) derived["M[" + q + "," + m.coordinates[j].name + "]"] = d.mass_matrix(k, j);
  }
  for (std::size_t i = 0; i < m.events.size(); ++i)
    for (const auto& [var, value] : e.events[i].jump) derived["jump " + m.events[i].name + " " + var] = value;
  for (const constraint& k : m.constraints)
    if (const auto force = constraint_force(m, d, k.relaxed)) derived[k.name] = *force;
  for (const expectation& x : m.expectations) {  // the small oscillations a frequencies entry asks for
    if (x.what != "frequencies") continue;
    std::vector<std::string> about;
    for (const auto& [name, value] : x.about) about.push_back(name + "=" + value);
    const small_oscillations s = linearize(m, d, about);
    for (std::size_t k = 0; k < s.modes.size(); ++k)
      if (s.modes[k].omega) derived["omega_" + std::to_string(k + 1)] = *s.modes[k].omega;
  }

  GiNaC::symtab table = m.table;
  for (const auto& c : m.coordinates) table[c.name + "_ddot"] = c.q_ddot;
  for (const auto& c : m.controls) table[c.name + "_ddot"] = c.u_ddot;
  const auto lines = worksheet_plain_text(markdown);
  std::set<std::string> seen;
  for (const auto& [key, text] : lines) {
    const auto it = derived.find(key);
    ASSERT_NE(it, derived.end()) << m.name << ": unexpected key '" << key << "'";
    const GiNaC::ex parsed = parse_expression(text, table);
    EXPECT_TRUE(GiNaC::normal(parsed - it->second).is_zero()) << m.name << ": " << key << " = " << text;
    seen.insert(key);
  }
  for (const auto& [key, value] : derived) EXPECT_TRUE(seen.count(key)) << m.name << ": the worksheet lacks " << key;
}

}  // namespace

TEST(worksheet, the_founding_worksheets_build_with_valid_svg_figures) {
  const fs::path dir = scratch("founding");
  build_founding(dir);
  for (const auto& name : founding) {
    const std::string md = read(dir / (name + ".md"));
    ASSERT_FALSE(md.empty()) << name;
    EXPECT_THAT(md, HasSubstr("## 3. Hand-derived against generated"));
    EXPECT_THAT(md, HasSubstr("## 4. Experiments"));
    EXPECT_THAT(md, ::testing::Not(HasSubstr("Not run")));
    const auto figures = links(md, "svg");
    EXPECT_GE(figures.size(), 3u) << name;
    for (const auto& f : figures) {
      const std::string svg = read(dir / f);
      ASSERT_FALSE(svg.empty()) << f << " is missing";
      EXPECT_EQ(svg.rfind("<?xml", 0), 0u) << f;
      EXPECT_THAT(svg, HasSubstr("<svg"));
      EXPECT_EQ(xml_problem(svg), "") << f;
      if (f.find("_mechanism.svg") != std::string::npos) {
        // The strip of snapshots: a picture per time, each with the mechanism's segments.
        EXPECT_THAT(svg, HasSubstr("<line "));
        EXPECT_THAT(svg, HasSubstr("t = 0"));
        continue;
      }
      EXPECT_GE(first_curve_points(svg), 20u) << f << " has no plotted curve";
    }
    for (const auto& c : links(md, "csv")) {
      const std::string csv = read(dir / c);
      EXPECT_GE(std::count(csv.begin(), csv.end(), '\n'), 2) << c;
    }
  }
  // Figures: one legend entry per event (not per curve), symbols and units on the axes, the
  // energy as E - E0.
  const std::string fig = read(dir / "seated_swing_pumping_1.svg");
  for (const std::string event : {"lean_back", "sit_up"}) {
    std::size_t count = 0;
    const std::string title = "<title>" + event + "</title>";
    for (std::size_t at = fig.find(title); at != std::string::npos; at = fig.find(title, at + 1)) ++count;
    EXPECT_EQ(count, 1u) << event;
  }
  EXPECT_THAT(fig, HasSubstr("(rad)"));
  EXPECT_THAT(fig, HasSubstr("θ"));
  bool energy_figure = false;
  for (const auto& name : founding)
    for (const auto& f : links(read(dir / (name + ".md")), "svg"))
      energy_figure = energy_figure || read(dir / f).find("E − E") != std::string::npos;
  EXPECT_TRUE(energy_figure);
  // Hybrid models list their events; every one of them fired in the experiment.
  const std::string fp = read(dir / "furze_pivot.md");
  EXPECT_THAT(fp, HasSubstr("| # | time | event | energy before | energy after | ΔE | changes |"));
  EXPECT_THAT(fp, HasSubstr("`lower_buffer`"));
  const std::string ss = read(dir / "seated_swing.md");
  EXPECT_THAT(ss, HasSubstr("`lean_back`"));
  EXPECT_THAT(ss, HasSubstr("`sit_up`"));
  // Pumping raises the swing's energy at its moves, and the table says so (ΔE > 0).
  EXPECT_THAT(ss, HasSubstr("events raise the energy: their jump law does work on the system"));
  EXPECT_THAT(ss, ::testing::ContainsRegex(R"(\| `lean_back` \| -?[0-9.]+ \| -?[0-9.]+ \| [1-9][0-9.]* \|)"));
  // The event tables list what an event changed, not rounding residues: the swings' moves at the
  // turning points (theta_dot = 0 up to ~1e-15) change the body, not the swing's velocity.
  const std::regex residue(R"(-?\d(\.\d+)?e-(1[2-9]|[2-9]\d|\d{3}))");
  for (const auto& name : founding) {
    std::istringstream lines(read(dir / (name + ".md")));
    for (std::string line; std::getline(lines, line);) {
      if (line.find(" → ") != std::string::npos) {
        EXPECT_FALSE(std::regex_search(line, residue)) << name << ": " << line;
      }
    }
  }
  const std::string st = read(dir / "standing_swing.md");
  EXPECT_THAT(st, HasSubstr("`length` 2 → 2.25 |"));
  EXPECT_THAT(st, ::testing::Not(HasSubstr("`theta_dot` 0 → 0")));
  // The verdicts of the printed equations are the worksheet's content.
  const std::string op = read(dir / "orthogonal_pendulum.md");
  EXPECT_THAT(op, HasSubstr("| paper (5.5) | `acceleration.theta1` |"));
  // (5.5)'s difference, as math: g sin^2(theta2) sin(theta1) (m1 - m2) / (l1 (m1 + m2 - m2 sin^2 sin^2)).
  EXPECT_THAT(op, HasSubstr("$$\\frac{g \\sin^{2}\\left(\\theta_{2}\\right) \\sin\\left(\\theta_{1}\\right) "
                            "\\left(m_{1} - m_{2}\\right)}{l_{1} \\left(m_{1} + m_{2} - m_{2}"));
  EXPECT_THAT(op, HasSubstr("| paper (5.3) | `equation.theta1` |"));
}

TEST(worksheet, the_committed_worksheets_are_current) {
  const fs::path dir = scratch("current");
  build_founding(dir);
  const fs::path committed = fs::path(ELGEN_SOURCE_DIR) / "worksheets";
  for (const auto& name : founding) {
    const std::string fresh = read(dir / (name + ".md"));
    EXPECT_EQ(read(committed / (name + ".md")), fresh)
        << "worksheets/" << name << ".md is stale: run cmake --build build --target worksheets";
    for (const auto& f : links(fresh, "svg")) EXPECT_TRUE(fs::exists(committed / f)) << "worksheets/" << f;
    for (const auto& f : links(fresh, "csv")) EXPECT_TRUE(fs::exists(committed / f)) << "worksheets/" << f;
  }
}

TEST(worksheet, derived_equations_read_back_from_the_markdown_equal_the_derivation) {
  // Every shipped model, experiments aside.
  for (const auto& entry : fs::directory_iterator(ELGEN_MODELS_DIR)) {
    if (entry.path().extension() != ".toml") continue;
    const model m = read_model(entry.path().string());
    const derivation d = derive(m);
    const events_derivation e = derive_events(m, d);
    worksheet_options options;
    options.output_dir = scratch("readback").string();
    options.run_experiments = false;
    const worksheet_result r = write_worksheet(m, d, e, check_expectations(m, d, e), options);
    EXPECT_TRUE(r.problems.empty());
    expect_plain_text_equals_derivation(m, d, e, read(r.markdown_path));
  }
}

TEST(worksheet, the_command_line_runs_experiments_and_reports_what_it_cannot_do) {
  const fs::path dir = scratch("cli");
  // A shipped model with an experiment of its own.
  std::string text = read(elgen::testing::model_path("simple_pendulum"));
  text +=
      "\n[[experiment]]\nname = \"swing\"\nt_end = 5\ninitial = { theta = 1.0 }\n"
      "plots = [ { y = [\"theta\", \"theta_dot\"] } ]\n";
  fs::create_directories(dir / "in");
  std::ofstream(dir / "in" / "simple_pendulum.toml") << text;
  const std::string base = std::string(ELGEN_EXE) + " worksheet " + (dir / "in" / "simple_pendulum.toml").string();
  ASSERT_EQ(run(base + " --output-dir " + (dir / "ok").string() + " --simulator " + ELSIM_EXE + " > /dev/null"), 0);
  const std::string md = read(dir / "ok" / "simple_pendulum.md");
  EXPECT_THAT(md, HasSubstr("![theta, theta\\_dot against time](simple_pendulum_swing_1.svg)"));
  EXPECT_THAT(md, HasSubstr("simple_pendulum: completed at t = 5"));
  EXPECT_EQ(xml_problem(read(dir / "ok" / "simple_pendulum_swing_1.svg")), "");
  // A simulator that does not exist: the worksheet is written, the experiment says why not.
  const std::string err = (dir / "err.txt").string();
  EXPECT_EQ(
      run(base + " --output-dir " + (dir / "bad").string() + " --simulator /nonexistent/elsim > /dev/null 2> " + err),
      1);
  EXPECT_THAT(read(err), HasSubstr("the simulator '/nonexistent/elsim' failed"));
  EXPECT_THAT(read(dir / "bad" / "simple_pendulum.md"), HasSubstr("**Not run:**"));
  EXPECT_THAT(read(dir / "bad" / "simple_pendulum.md"), HasSubstr("## 2. The derivation"));
  // Without experiments nothing is missing.
  EXPECT_EQ(run(base + " --output-dir " + (dir / "none").string() + " --no-experiments > /dev/null"), 0);
  // A model elsim was not built with.
  std::string other = text;
  other.replace(other.find("name = \"simple_pendulum\""), 24, "name = \"my_pendulum\"");
  std::ofstream(dir / "in" / "my_pendulum.toml") << other;
  // elsim runs it by path (compiled and cached on the first run).
  const std::string cache = "XDG_CACHE_HOME=" + (dir / "cache").string() + " ";
  EXPECT_EQ(run(cache + ELGEN_EXE + " worksheet " + (dir / "in" / "my_pendulum.toml").string() + " --output-dir " +
                (dir / "mine").string() + " --simulator " + ELSIM_EXE + " > /dev/null 2> " + err),
            0)
      << read(err);
  EXPECT_THAT(read(dir / "mine" / "my_pendulum.md"), HasSubstr("my_pendulum: completed at t = 5"));
}

namespace {

std::vector<std::vector<double>> csv_numbers(const fs::path& path, std::vector<std::string>& header) {
  const csv_table t = read_csv(path.string());
  header = t.header;
  std::vector<std::vector<double>> rows;
  for (const auto& r : t.rows) {
    std::vector<double> v;
    for (const auto& c : r) v.push_back(cell_number(c));
    rows.push_back(v);
  }
  return rows;
}

}  // namespace

// A worksheet's branch in a control's value (tests/models/vibrating_table_height.toml, its model
// built into a simulator): the table's height h shifts the period-1 orbit, so along the branch
// every orbit leaves the table at the closed-form speed g T / 2 and phase, at the height h above
// the table's motion, and the brute-force runs in h settle on the same speed.
TEST(worksheet, a_branch_in_a_controls_value_shifts_the_orbit_with_it) {
  const fs::path dir = scratch("control_branch");
  const std::string err = (dir / "err.txt").string();
  ASSERT_EQ(run(std::string(ELGEN_EXE) + " worksheet " + TABLE_HEIGHT_MODEL + " --output-dir " + dir.string() +
                " --simulator " + TABLE_HEIGHT_SIMULATOR + " > /dev/null 2> " + err),
            0)
      << read(err);
  const double g = 9.8, w = 10, e = 0.5, A = 0.12, T = 2 * M_PI / w, V = g * T * (1 - e) / (2 * (1 + e));
  const std::string md = read(dir / "vibrating_table_height.md");
  EXPECT_THAT(md, HasSubstr("$h$ continued"));
  EXPECT_THAT(md, HasSubstr("; it reached 0.1."));
  std::vector<std::string> h;
  const auto sections = csv_numbers(dir / "vibrating_table_height_height_sections.csv", h);
  ASSERT_EQ(h, (std::vector<std::string>{"h", "point", "return", "time", "y", "y_dot", "stable"}));
  ASSERT_GE(sections.size(), 5u);
  EXPECT_EQ(sections.front()[0], 0.0);
  EXPECT_NEAR(sections.back()[0], 0.1, 1e-12);
  for (const auto& r : sections) {
    EXPECT_NEAR(r[5], g * T / 2, 1e-7) << "h = " << r[0];
    EXPECT_NEAR(std::remainder(w * r[3] - std::acos(V / (A * w)), 2 * M_PI), 0.0, 1e-7) << "h = " << r[0];
    EXPECT_NEAR(r[4] - r[0], A * std::sin(w * r[3]), 1e-9) << "h = " << r[0];  // on the table, h up
    EXPECT_EQ(r[6], 1.0);
  }
  const auto brute = csv_numbers(dir / "vibrating_table_height_height_brute_force.csv", h);
  ASSERT_EQ(h.front(), "h");
  std::set<double> settled;
  for (const auto& r : brute)
    if (r[1] > 15) {
      EXPECT_NEAR(r[3], g * T / 2, 1e-7) << "h = " << r[0];
      settled.insert(r[0]);
    }
  EXPECT_EQ(settled.size(), 11u);
}

// The shipped branch experiment (models/vibrating_table.toml) against the closed form and
// against its own brute-force runs: the period-1 points leave the table at g T / 2 at the phase
// A w cos(w t*) = g T (1 - e) / (2 (1 + e)), the period doubling is at its closed-form amplitude,
// the doubled orbits' two returns are where the brute-force runs settle, and the figures draw
// the stable and unstable parts, the bifurcations and the brute-force points.
TEST(worksheet, a_branch_experiment_agrees_with_the_closed_form_and_with_its_brute_force_runs) {
  const fs::path dir = scratch("branch");
  const std::string err = (dir / "err.txt").string();
  ASSERT_EQ(run(std::string(ELGEN_EXE) + " worksheet " + elgen::testing::model_path("vibrating_table") +
                " --output-dir " + dir.string() + " --simulator " + ELSIM_EXE + " > /dev/null 2> " + err),
            0)
      << read(err);
  const double g = 9.8, w = 10, e = 0.5, T = 2 * M_PI / w, V = g * T * (1 - e) / (2 * (1 + e));
  const double A_pd = std::hypot(2 * g * (1 + e * e) / ((1 + e) * (1 + e)), M_PI * g * (1 - e) / (1 + e)) / (w * w);
  const std::string md = read(dir / "vibrating_table.md");
  EXPECT_THAT(md, HasSubstr("$A$ continued"));
  EXPECT_THAT(md, HasSubstr("Brute force: 48 runs from the initial state"));
  EXPECT_THAT(md, HasSubstr("; it reached 0.2."));
  std::smatch first;
  ASSERT_TRUE(std::regex_search(md, first,
                                std::regex(R"(\| period doubling \| ([0-9.]+) \| 0\.62831853 \| 1 \| -0\.25, -1 \|)")))
      << md;
  EXPECT_NEAR(std::stod(first[1]), A_pd, 2e-8);
  EXPECT_THAT(md, ::testing::ContainsRegex(R"(\| period doubling \| 0\.163[0-9]+ \| 1\.2566371 \| 2 \|)"));
  // The branch in the frequency (its period follows w): the doubling where A w^2 takes the value
  // of A_pd w0^2, w = 11.166.
  EXPECT_THAT(md, HasSubstr("period 0.6283185307 at the start, in inverse proportion to $w$"));
  std::smatch in_w;
  ASSERT_TRUE(std::regex_search(md, in_w, std::regex(R"(\| period doubling \| (11\.[0-9]+) \| ([0-9.]+) \| 1 \|)")))
      << md;
  const double w_pd = w * std::sqrt(A_pd / 0.12);
  EXPECT_NEAR(std::stod(in_w[1]), w_pd, 1e-7 * w_pd);
  EXPECT_NEAR(std::stod(in_w[2]), 2 * M_PI / w_pd, 1e-7);
  // Every orbit's returns (the section points file), on the closed form while period 1.
  std::vector<std::string> h;
  const auto sections = csv_numbers(dir / "vibrating_table_branch_sections.csv", h);
  ASSERT_EQ(h, (std::vector<std::string>{"A", "point", "return", "time", "y", "y_dot", "stable"}));
  std::map<double, std::vector<std::array<double, 2>>> doubled;  // A -> (y, y_dot) of each return
  std::size_t period_1 = 0;
  for (std::size_t i = 0; i < sections.size(); ++i) {
    const auto& r = sections[i];
    const bool alone =
        (i == 0 || sections[i - 1][1] != r[1]) && (i + 1 == sections.size() || sections[i + 1][1] != r[1]);
    if (alone) {
      ++period_1;
      EXPECT_LE(r[0], A_pd * (1 + 1e-7));
      EXPECT_NEAR(r[5], g * T / 2, 1e-7) << "A = " << r[0];
      EXPECT_NEAR(std::remainder(w * r[3] - std::acos(V / (r[0] * w)), 2 * M_PI), 0.0, 1e-7) << "A = " << r[0];
      EXPECT_NEAR(r[4], r[0] * std::sin(w * r[3]), 1e-9);
    } else {
      doubled[r[0]].push_back({r[4], r[5]});
    }
  }
  EXPECT_GE(period_1, 5u);
  EXPECT_GE(doubled.size(), 10u);
  // The brute-force runs: one point per A after the transient below A_pd, the doubled branch's
  // two returns where that branch is stable (up to its own doubling at 0.1634).
  const auto brute = csv_numbers(dir / "vibrating_table_branch_brute_force.csv", h);
  ASSERT_EQ(h.front(), "A");
  std::size_t compared_1 = 0, compared_2 = 0;
  for (const auto& r : brute) {
    if (r[1] < 20) continue;  // the transient
    const double A = r[0];
    if (A < 0.92 * A_pd) {  // nearer A_pd a multiplier near -1 makes the runs settle slowly
      EXPECT_NEAR(r[3], g * T / 2, 1e-7) << "A = " << A;
      ++compared_1;
    } else if (A > 1.02 * A_pd && A < 0.1620) {
      // The nearest branch point's returns (steps of the branch are ~1e-3 in A here).
      const auto near = std::min_element(doubled.begin(), doubled.end(), [&](const auto& a, const auto& b) {
        return std::abs(a.first - A) < std::abs(b.first - A);
      });
      ASSERT_NE(near, doubled.end());
      double best = INFINITY;
      for (const auto& ret : near->second) best = std::min(best, std::abs(ret[1] - r[3]));
      EXPECT_LT(best, 0.05) << "A = " << A << ": the run settles on neither return of the doubled orbit";
      ++compared_2;
    }
  }
  EXPECT_GE(compared_1, 80u);
  EXPECT_GE(compared_2, 20u);
  // The figures: solid and dashed parts, the bifurcations, the brute-force points, |mu|.
  const std::string fig = read(dir / "vibrating_table_branch_1.svg");
  EXPECT_EQ(xml_problem(fig), "");
  for (const std::string title : {"brute force", "stable", "unstable", "period doubling"})
    EXPECT_THAT(fig, HasSubstr("<title>" + title + "</title>"));
  EXPECT_THAT(fig, HasSubstr("stroke-dasharray"));
  const std::string moduli = read(dir / "vibrating_table_branch_3.svg");
  EXPECT_THAT(moduli, HasSubstr("<title>|μ| = 1</title>"));
}

// A branch in a model with explicit time needs the orbits' period; a model without it takes none.
// Both are said in the worksheet, before anything runs.
TEST(worksheet, a_branch_says_when_its_period_is_missing_or_not_wanted) {
  const fs::path dir = scratch("branch_period");
  fs::create_directories(dir / "in");
  std::string table = read(elgen::testing::model_path("vibrating_table"));
  table = table.substr(0, table.find("[[experiment]]")) +
          "[[experiment]]\nname = \"branch\"\nt_end = 40\nperiodic_orbit = \"table\"\ncontinue = { A = [0.12, 0.2] }\n";
  std::ofstream(dir / "in" / "vibrating_table.toml") << table;
  std::string ball = read(elgen::testing::model_path("bouncing_ball"));
  ball +=
      "\n[[experiment]]\nname = \"branch\"\nt_end = 40\nperiodic_orbit = \"floor\"\ncontinue = { e = [0.5, 0.9] }\n"
      "period = 1\n";
  std::ofstream(dir / "in" / "bouncing_ball.toml") << ball;
  const std::string err = (dir / "err.txt").string();
  for (const auto& [name, message] :
       {std::pair<std::string, std::string>{"vibrating_table",
                                            "the model depends on time explicitly: a branch needs "
                                            "the orbits' period, period = T"},
        {"bouncing_ball", "the model does not depend on time: its orbits' periods are found"}}) {
    EXPECT_EQ(run(std::string(ELGEN_EXE) + " worksheet " + (dir / "in" / (name + ".toml")).string() + " --output-dir " +
                  (dir / name).string() + " --simulator /nonexistent/elsim > /dev/null 2> " + err),
              1);
    EXPECT_THAT(read(err), HasSubstr(message)) << name;
    EXPECT_THAT(read(dir / name / (name + ".md")), HasSubstr("**Not run:** " + markdown_text(message))) << name;
  }
}

// A bifurcation diagram whose content is known: the ball on a vibrating table (y_table = A sin w t,
// restitution e). On its period-1 orbit the ball flies one table period T = 2 pi / w between
// impacts, so it leaves each impact at g T / 2 whatever A; the orbit is stable up to the
// period-doubling amplitude A_pd (closed form) and doubles beyond it: two values.
TEST(worksheet, a_sweep_draws_every_runs_section_points_and_they_are_the_bifurcation_diagram) {
  const fs::path dir = scratch("sweep");
  fs::create_directories(dir / "in");
  std::string text = read(fs::path(ELGEN_TEST_DIR) / "models" / "table_ball.toml");
  text +=
      "\n[[experiment]]\nname = \"amplitude\"\ninitial = { y = 0.05, y_dot = 1.5 }\nt_end = 60\n"
      "sweep = { A = [0.027, 0.039, 13] }\npoincare = \"table\"\ntransient = 45\nplots = [ { y = \"y_dot\" } ]\n";
  const fs::path model = dir / "in" / "table_ball.toml";
  std::ofstream(model) << text;
  const std::string cache = "XDG_CACHE_HOME=" + (dir / "cache").string() + " ";
  const std::string err = (dir / "err.txt").string();
  ASSERT_EQ(run(cache + ELGEN_EXE + " worksheet " + model.string() + " --output-dir " + (dir / "out").string() +
                " --simulator " + ELSIM_EXE + " > /dev/null 2> " + err),
            0)
      << read(err);
  const std::string md = read(dir / "out" / "table_ball.md");
  EXPECT_THAT(md, HasSubstr("Sweep: 13 runs, $A$ from 0.027 to 0.039 in equal steps."));
  EXPECT_THAT(md, HasSubstr("Section: the state just after each `table`, from $t = 45$ on"));
  EXPECT_THAT(md, HasSubstr("$A$ swept"));
  EXPECT_THAT(md, HasSubstr("![y\\_dot at each table against A](table_ball_amplitude_1.svg)"));
  EXPECT_THAT(md, ::testing::Not(HasSubstr("table_ball_amplitude_mechanism")));
  EXPECT_THAT(md, ::testing::Not(HasSubstr("sweep of 13 runs on")));  // no thread count in the page
  const std::string svg = read(dir / "out" / "table_ball_amplitude_1.svg");
  EXPECT_EQ(xml_problem(svg), "");
  EXPECT_GE(first_curve_points(svg), 13u);
  // The data: the rows of each A after the transient.
  const double g = 9.8, w = 20, e = 0.5;
  const double A_pd = std::hypot(2 * g * (1 + e * e) / ((1 + e) * (1 + e)), M_PI * g * (1 - e) / (1 + e)) / (w * w);
  std::map<std::string, std::vector<double>> leaving;  // A's text -> y_dot after each impact
  std::map<std::string, std::vector<std::string>> lines;
  {
    std::ifstream csv(dir / "out" / "table_ball_amplitude.csv");
    std::string line;
    std::getline(csv, line);
    EXPECT_EQ(line, "A,time,y,y_dot,energy,contact_force");
    while (std::getline(csv, line)) {
      std::vector<std::string> cells;
      std::stringstream cs(line);
      for (std::string c; std::getline(cs, c, ',');) cells.push_back(c);
      ASSERT_EQ(cells.size(), 6u) << line;
      lines[cells[0]].push_back(line.substr(cells[0].size() + 1));
      if (std::stod(cells[1]) >= 45) leaving[cells[0]].push_back(std::stod(cells[3]));
    }
  }
  ASSERT_EQ(leaving.size(), 13u);
  std::size_t below = 0, above = 0;
  for (const auto& [a_text, v] : leaving) {
    const double A = std::stod(a_text);
    SCOPED_TRACE("A = " + a_text);
    ASSERT_GE(v.size(), 20u);
    // Near A_pd a multiplier is near -1 and the approach slow: those values are left out.
    const double within = A < A_pd ? 1e-6 : 1e-3;
    std::vector<double> distinct;
    for (double x : v)
      if (std::none_of(distinct.begin(), distinct.end(), [&](double d) { return std::abs(d - x) < within; }))
        distinct.push_back(x);
    if (A < 0.95 * A_pd) {
      ++below;
      ASSERT_EQ(distinct.size(), 1u);
      EXPECT_NEAR(distinct[0], g * M_PI / w, 1e-7);
    } else if (A > 1.01 * A_pd) {
      ++above;
      ASSERT_EQ(distinct.size(), 2u);
      EXPECT_GT(std::abs(distinct[0] - distinct[1]), 0.1);
    }
  }
  EXPECT_EQ(below, 9u);
  EXPECT_EQ(above, 2u);
  // Each run's rows are those of a single run with that value (as the sweep's text gives it).
  const std::string a_text = lines.rbegin()->first;
  ASSERT_EQ(run(cache + ELSIM_EXE + " " + model.string() + " --param A=" + a_text +
                " --initial y=0.05 --initial y_dot=1.5 --t-end 60 --rtol 1e-10 --atol 1e-10 --method dop853"
                " --poincare table --output " +
                (dir / "single.csv").string() + " 2> /dev/null"),
            0);
  std::ifstream single(dir / "single.csv");
  std::string line;
  std::getline(single, line);
  std::vector<std::string> rows;
  while (std::getline(single, line)) rows.push_back(line);
  EXPECT_EQ(rows, lines.rbegin()->second);
}

// A single run's Poincaré section and a sweep of an initial value without a section: the
// stroboscopic pendulum's section points are its firings at t = k T (T = 2 pi / w), and the
// sweep's rows are one per start, with their outcomes counted.
TEST(worksheet, a_section_of_one_run_and_a_sweep_of_a_start_are_drawn_as_points) {
  const fs::path dir = scratch("section");
  fs::create_directories(dir / "in");
  std::string text = read(fs::path(ELGEN_TEST_DIR) / "models" / "strobed_pendulum.toml");
  text +=
      "\n[[experiment]]\nname = \"section\"\nt_end = 200\npoincare = \"strobe\"\ntransient = 50\n"
      "\n[[experiment]]\nname = \"start\"\nt_end = 5\nsweep = { theta = [-3, 3, 31] }\n";
  const fs::path model = dir / "in" / "strobed_pendulum.toml";
  std::ofstream(model) << text;
  const std::string err = (dir / "err.txt").string();
  ASSERT_EQ(run("XDG_CACHE_HOME=" + (dir / "cache").string() + " " + ELGEN_EXE + " worksheet " + model.string() +
                " --output-dir " + (dir / "out").string() + " --simulator " + ELSIM_EXE + " > /dev/null 2> " + err),
            0)
      << read(err);
  const std::string md = read(dir / "out" / "strobed_pendulum.md");
  // The section: rows at t = k pi, counted before and after the transient.
  std::size_t rows = 0, after = 0;
  {
    std::ifstream csv(dir / "out" / "strobed_pendulum_section.csv");
    std::string line;
    std::getline(csv, line);
    EXPECT_EQ(line, "time,theta,theta_dot,energy");  // no stop: no contact force
    while (std::getline(csv, line)) {
      const double t = std::stod(line.substr(0, line.find(',')));
      EXPECT_NEAR(t / M_PI, std::round(t / M_PI), 1e-9) << line;
      ++rows;
      after += t >= 50 ? 1 : 0;
    }
  }
  EXPECT_EQ(rows, 63u);  // t = pi, 2 pi, ..., 63 pi < 200
  EXPECT_THAT(md,
              HasSubstr(std::to_string(rows) + " section points (" + std::to_string(after) + " after the transient)"));
  EXPECT_THAT(
      md, HasSubstr("![theta\\_dot against theta at each strobe (Poincaré section)](strobed_pendulum_section_1.svg)"));
  EXPECT_GE(first_curve_points(read(dir / "out" / "strobed_pendulum_section_1.svg")), 10u);
  // The sweep of the start: one row per start, in order, each with its outcome.
  EXPECT_THAT(md, HasSubstr("Initial state: $\\theta$ swept"));
  EXPECT_THAT(md, HasSubstr("Each run's state at $t = 5$."));
  EXPECT_THAT(md, HasSubstr("outcomes: `completed` 31."));
  EXPECT_THAT(md, HasSubstr("![theta at t = 5 against the initial theta](strobed_pendulum_start_1.svg)"));
  std::ifstream csv(dir / "out" / "strobed_pendulum_start.csv");
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "theta,time,theta,theta_dot,energy,outcome,events");
  for (int i = 0; i <= 30; ++i) {
    ASSERT_TRUE(std::getline(csv, line)) << i;
    EXPECT_NEAR(std::stod(line.substr(0, line.find(','))), -3 + 0.2 * i, 1e-12) << line;
    EXPECT_THAT(line, ::testing::EndsWith(",completed,1"));  // one strobe by t = 5
  }
  EXPECT_THAT(md, ::testing::Not(HasSubstr("_mechanism.svg")));
}

// A sweep whose data file is too large to draw is not read (a stuck run once wrote 9.5 GB, and
// the worksheet read it into memory): the experiment says why, with the file's size.
TEST(worksheet, a_sweep_too_large_to_draw_is_refused_with_its_size) {
  const elgen::model m = elgen::read_model(elgen::testing::model_path("furze_pivot"));
  const derivation d = derive(m);
  const events_derivation e = derive_events(m, d);
  worksheet_options options;
  options.output_dir = scratch("too_large").string();
  options.simulator = ELSIM_EXE;
  options.max_points_file_bytes = 1000;
  const worksheet_result r = write_worksheet(m, d, e, check_expectations(m, d, e), options);
  ASSERT_EQ(r.problems.size(), 1u);
  EXPECT_THAT(r.problems[0], HasSubstr("experiment 'restitution': the simulator wrote 0 MiB of section points to "
                                       "furze_pivot_restitution.csv, too many to draw"));
  const std::string md = read(r.markdown_path);
  EXPECT_THAT(md, HasSubstr("**Not run:** the simulator wrote"));
  EXPECT_THAT(md, HasSubstr("![upper pendulum between the buffers]"));  // the other experiment is drawn
}

TEST(worksheet, any_model_file_gets_its_experiments_through_elgen_add_worksheet) {
  // tests/models/stopped_pendulum.toml is not in models/: elsim has no built-in model of it.
  const fs::path dir = scratch("any_model");
  const std::string model = std::string(ELGEN_TEST_DIR) + "/models/stopped_pendulum.toml";
  const std::string err = (dir / "err.txt").string();
  // elsim runs it by path; so does the one-model simulator elgen_add_worksheet builds.
  EXPECT_EQ(run("XDG_CACHE_HOME=" + (dir / "cache").string() + " " + ELGEN_EXE + " worksheet " + model +
                " --output-dir " + (dir / "elsim").string() + " --simulator " + ELSIM_EXE + " > /dev/null 2> " + err),
            0)
      << read(err);
  EXPECT_THAT(read(dir / "elsim" / "stopped_pendulum.md"), HasSubstr("stopped_pendulum: completed"));
  ASSERT_EQ(run(std::string(ELGEN_EXE) + " worksheet " + model + " --output-dir " + dir.string() + " --simulator " +
                STOPPED_PENDULUM_SIMULATOR + " > /dev/null 2> " + err),
            0)
      << read(err);
  const std::string md = read(dir / "stopped_pendulum.md");
  EXPECT_THAT(md, HasSubstr("| hand | `acceleration.theta` |"));
  EXPECT_THAT(md, HasSubstr("`stop`"));  // the event table
  const auto figures = links(md, "svg");
  ASSERT_EQ(figures.size(), 2u);
  for (const auto& f : figures) {
    const std::string svg = read(dir / f);
    EXPECT_EQ(xml_problem(svg), "") << f;
    EXPECT_GE(first_curve_points(svg), 20u) << f;
  }
  // The impacts of the event log: theta_dot reverses with restitution e = 0.8 at theta = -0.3.
  std::ifstream log(dir / "stopped_pendulum_bounces_events.csv");
  std::string header, row;
  std::getline(log, header);
  ASSERT_TRUE(std::getline(log, row));
  EXPECT_THAT(row, HasSubstr(",stop,"));
}

// Verdicts, sources and notes are text: '*', '_' and '|' reach the reader as written, not as
// italics or table cells.
TEST(worksheet, check_texts_are_markdown_escaped) {
  model m = parse_model(R"toml(name = "m"
[parameters]
g = 9.8
l = 1.5
[coordinates]
theta = 0.5
[lagrangian]
L = "1/2*l^2*theta_dot^2 + g*l*cos(theta)"
[[expect]]
what = "energy"
value = "1/2*l^2*theta_dot^2 - g*l*cos(theta)"
source = "book *p. 3* | eq_1"
note = "a*b_c"
)toml",
                        "m.toml");
  const derivation d = derive(m);
  const events_derivation e = derive_events(m, d);
  worksheet_options options;
  options.output_dir = scratch("escaped").string();
  options.run_experiments = false;
  const worksheet_result r = write_worksheet(m, d, e, check_expectations(m, d, e), options);
  const std::string text = read(r.markdown_path);
  EXPECT_NE(text.find("book \\*p. 3\\* \\| eq\\_1"), std::string::npos);
  EXPECT_NE(text.find("a\\*b\\_c"), std::string::npos);
  EXPECT_EQ(text.find("book *p. 3*"), std::string::npos);
}

// The check section: a narrow summary table, then one block per entry with its verdict first and
// the hand form typed as math (here with its own names: dt, a jump bracket, a `where`).
TEST(worksheet, the_check_section_has_a_narrow_table_and_a_block_per_entry) {
  model m = parse_model(R"toml(name = "m"
[parameters]
g = 9.8
l = 1.5
[coordinates]
theta = 0.5
[lagrangian]
L = "1/2*l^2*theta_dot^2 + g*l*cos(theta)"
[[expect]]
what = "equation.theta"
value = "dt(R^2*theta_dot) + g*R*sin(theta) = 0"
where = { R = "l" }
source = "a source long enough to need cutting, from a book with a very long title, page 412, equation (17.3b)"
[[expect]]
what = "energy"
value = "1/2*l^2*theta_dot^2 + g*l*cos(theta)"
source = "wrong sign"
)toml",
                        "m.toml");
  const derivation d = derive(m);
  const events_derivation e = derive_events(m, d);
  worksheet_options options;
  options.output_dir = scratch("check_layout").string();
  options.run_experiments = false;
  const worksheet_result r = write_worksheet(m, d, e, check_expectations(m, d, e), options);
  const std::string text = read(r.markdown_path);
  const std::string section = text.substr(text.find("## 3."), text.find("## 4.") - text.find("## 3."));
  EXPECT_THAT(section, HasSubstr("| # | source | quantity | verdict |"));
  std::istringstream lines(section);
  std::size_t rows = 0;
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("| ", 0) != 0) continue;
    ++rows;
    std::size_t chars = 0;
    for (unsigned char c : line) chars += (c & 0xC0) != 0x80;
    EXPECT_LE(chars, 100u) << line;
  }
  EXPECT_EQ(rows, 3u);  // the header and two entries
  EXPECT_THAT(section, HasSubstr("| 2 | wrong sign | `energy` | **differs** |"));
  // Verdict first, then the forms as math; the text as typed folded.
  EXPECT_THAT(section,
              HasSubstr("(`equation.theta`): agrees.\n\nHand-derived (with $R = l$):\n\n$$\\frac{d}{dt}\\left("));
  EXPECT_THAT(section, HasSubstr("(`energy`): **differs**.\n\nHand-derived:\n\n$$E = "));
  EXPECT_THAT(
      section,
      HasSubstr(
          "<details><summary>as typed</summary>\n\n```text\ndt(R^2*theta_dot) + g*R*sin(theta) = 0\nwhere R = l\n```"));
  EXPECT_THAT(section, HasSubstr("The difference (hand − generated) is"));
}

// Each entry's block in the page: from its "**#k " to the next entry's (or the section's end).
std::string entry_block(const std::string& page, std::size_t k, const std::string& open, const std::string& end) {
  const std::size_t at = page.find(open + std::to_string(k) + " ");
  if (at == std::string::npos) return "";
  std::size_t next = page.find(open + std::to_string(k + 1) + " ", at);
  if (next == std::string::npos) next = page.find(end, at);
  return page.substr(at, next == std::string::npos ? std::string::npos : next - at);
}

// Every entry of elgen check, in both formats: its full verdict text, and a witness exactly where
// the checker found one (issue: "differs: it is the x equation, not the theta equation" became an
// empty sentence and an empty witness box).
TEST(worksheet, every_check_entry_shows_its_verdict_and_a_witness_only_where_there_is_one) {
  std::vector<model> models;
  for (const std::string name : {"seated_swing", "standing_swing", "orthogonal_pendulum", "furze_pivot"})
    models.push_back(read_model(elgen::testing::model_path(name)));
  models.push_back(parse_model(R"toml(name = "slider_pendulum"
[parameters]
m = 1
g = 9.8
l = 1
[coordinates]
x = 0
theta = 0.3
[[body]]
mass = "m"
position = ["x", "0"]
[[body]]
mass = "m"
position = ["x + l*sin(theta)", "-l*cos(theta)"]
[[expect]]
what = "equation.theta"
value = "2*m*x_ddot + m*l*cos(theta)*theta_ddot - m*l*sin(theta)*theta_dot^2 = 0"
source = "the x equation, typed as the theta equation"
[[expect]]
what = "energy"
value = "m*x_dot^2 + m*l*cos(theta)*x_dot*theta_dot + 1/2*m*l^2*theta_dot^2 + m*g*l*cos(theta)"
source = "a sign wrong"
[[expect]]
what = "acceleration.theta"
value = "-g/l*sin(theta)"
given = { l = "1/eps" }
order = { eps = 1 }
source = "a long pendulum, to the wrong order"
)toml",
                               "slider_pendulum.toml"));
  std::size_t checked = 0, without_witness = 0, with_witness = 0;
  for (const model& m : models) {
    SCOPED_TRACE(m.name);
    const derivation d = derive(m);
    const events_derivation e = derive_events(m, d);
    const std::vector<check_result> checks = check_expectations(m, d, e);
    worksheet_options options;
    options.output_dir = scratch("verdicts_" + m.name).string();
    options.run_experiments = false;
    const std::string markdown = read(write_worksheet(m, d, e, checks, options).markdown_path);
    options.html = true;
    const std::string html = read(write_worksheet(m, d, e, checks, options).markdown_path);
    for (std::size_t i = 0; i < checks.size(); ++i) {
      const check_result& r = checks[i];
      SCOPED_TRACE("entry " + std::to_string(i + 1) + ": " + r.detail);
      const bool differs = r.outcome == check_result::verdict::differs;
      const std::string said = differs ? r.detail.substr(std::string("differs").size()) : r.detail;
      const std::string md = entry_block(markdown, i + 1, "**#", "\n## "),
                        page = entry_block(html, i + 1, "<strong>#", "<h2");
      ASSERT_FALSE(md.empty());
      ASSERT_FALSE(page.empty());
      EXPECT_THAT(md, HasSubstr((differs ? "**differs**" : "") + markdown_text(said))) << md;
      EXPECT_THAT(page, HasSubstr(html_escape(said))) << page;
      const bool witness = differs && !r.point.empty();
      EXPECT_EQ(md.find("The difference (hand − ") != std::string::npos, witness) << md;
      EXPECT_EQ(page.find("The difference (hand − ") != std::string::npos, witness) << page;
      if (witness) {  // the point as math, each name the comparison reads
        EXPECT_THAT(md, HasSubstr("At $" + expression_printer::latex_name(r.witness.front().first) + " = ")) << md;
        EXPECT_THAT(page, Not(HasSubstr("<code>" + r.difference))) << page;
      }
      if (differs && !witness && !r.difference.empty()) {  // an asymptotic entry: its leading term, as math
        EXPECT_THAT(md, HasSubstr("The leading term of the difference (hand − generated) is\n\n$$")) << md;
      }
      ++checked;
      without_witness += differs && !witness;
      with_witness += witness;
    }
  }
  EXPECT_GE(checked, 33u);
  EXPECT_GE(without_witness, 1u);  // the x equation
  EXPECT_GE(with_witness, 1u);     // the wrong sign
}

// A model file written to break out of every place its texts reach (issue: a plot title ran a
// shell command through gnuplot, a title ran a script in the page): the worksheet is written in
// both formats into a directory whose name holds a newline and a command, and nothing runs.
TEST(worksheet, a_hostile_model_file_runs_no_command_and_adds_no_markup) {
  const fs::path dir = scratch("hostile");
  const std::string marker = (dir / "MARKER").string();
  const std::string inject = "x\\nsystem \\\"touch " + marker + "\\\" #\\n<details><script>alert(1)</script>\\n" +
                             "[x](javascript:alert(2)) `touch " + marker + "` $(touch " + marker + ")";
  std::string model = read(elgen::testing::model_path("simple_pendulum"));
  model.replace(model.find("title = "), model.find('\n', model.find("title = ")) - model.find("title = "),
                "title = \"" + inject + "\"");
  model.replace(model.find("description = "),
                model.find('\n', model.find("description = ")) - model.find("description = "),
                "description = \"" + inject + "\"");
  model += "\n[[expect]]\nwhat = \"energy" + inject + "\"\nvalue = \"1" + inject + "\"\nsource = \"" + inject +
           "\"\n"
           "[[expect]]\nwhat = \"energy\"\nvalue = \"m*g\"\nsource = \"" +
           inject +
           "\"\n"
           "[[experiment]]\nname = \"swing\"\ntitle = \"" +
           inject +
           "\"\nt_end = 1\n"
           "plots = [ { y = [\"theta\"], title = \"" +
           inject + "\" } ]\n";
  fs::create_directories(dir / "in");
  std::ofstream(dir / "in" / "simple_pendulum.toml") << model;
  const fs::path out = dir / "out\nsystem \"touch MARKER2\" #";
  for (const std::string format : {"markdown", "html"}) {
    const std::string err = (dir / "err.txt").string();
    // The expectations' verdicts (one cannot be checked) make the exit status 1; what matters
    // here is what was written and what ran.
    run("cd " + dir.string() + " && " + ELGEN_EXE + " worksheet in/simple_pendulum.toml --format " + format +
        " --output-dir '" + out.string() + "' --simulator " + ELSIM_EXE + " > /dev/null 2> " + err);
    const bool html = format == "html";
    const std::string page = read(out / (html ? "simple_pendulum.html" : "simple_pendulum.md"));
    ASSERT_THAT(page, HasSubstr(html ? "<h2>4. Experiments</h2>" : "## 4. Experiments")) << read(err);
    EXPECT_FALSE(fs::exists(marker)) << format << ": a text of the model ran a command";
    EXPECT_FALSE(fs::exists(dir / "MARKER2")) << format << ": the output directory's name ran a command";
    EXPECT_TRUE(fs::exists(out / "simple_pendulum_swing_1.svg")) << read(err);
    if (html) {
      const std::string body = page.substr(page.find("<main>"));
      EXPECT_THAT(body, Not(HasSubstr("<script>")));
      EXPECT_THAT(body, Not(HasSubstr("<details><script")));
      EXPECT_THAT(body, Not(HasSubstr("href=\"javascript")));
      continue;
    }
    // Outside code blocks (where text is literal) no line of the Markdown starts with a model's
    // text: every block was started by the worksheet.
    std::istringstream lines(page);
    bool code = false;
    for (std::string line; std::getline(lines, line);) {
      if (line.rfind("```", 0) == 0) code = !code;
      if (code) continue;
      EXPECT_NE(line.rfind("system", 0), 0u) << line;
      EXPECT_NE(line.rfind("<details><script", 0), 0u) << line;
    }
  }
}

// A [[constraint]]'s derived force in the derivation (its name escaped as text).
TEST(worksheet, the_derivation_shows_each_constraint_force) {
  model m = parse_model(elgen::testing::rope_tension_model("rope", "0.3"), "rope.toml");
  m.constraints[0].name = "rope_tension";
  const derivation d = derive(m);
  const events_derivation e = derive_events(m, d);
  worksheet_options options;
  options.output_dir = scratch("constraint").string();
  options.run_experiments = false;
  const std::string text = read(write_worksheet(m, d, e, check_expectations(m, d, e), options).markdown_path);
  EXPECT_NE(text.find("### Constraint forces"), std::string::npos) << text;
  EXPECT_NE(text.find("**rope\\_tension** (holds $l$; a rope: the model is valid while it is positive)"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("= m\\,l\\,\\dot{\\theta}^{2} + m\\,g\\,\\cos\\left(\\theta\\right)$$"), std::string::npos)
      << text;
}
