// The HTML worksheets in a real browser: headless Chromium opens each founding worksheet's page
// (#selftest), waits for the math to typeset and the page to check itself, and this test reads
// the result: no KaTeX error, no display wider than its column and no horizontal overflow at a
// 1000-pixel viewport, and the animation's drawn positions at two times differ and equal the
// positions of the bodies and points computed here, independently, from the trajectory file.
// A screenshot of each page is written beside it for people to look at. Skipped, with a message,
// where Chromium is not installed.
#include <ginac/ginac.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "figures.hpp"
#include "model.hpp"
#include "runtime_support.hpp"
#include "test_support.hpp"

using namespace elgen;
namespace fs = std::filesystem;

namespace {

const std::vector<std::string>& founding = elgen::testing::founding_models;

std::string read(const fs::path& p) { return elgen::testing::read_text(p); }
int run(const std::string& command) { return elgen::testing::run_status(command); }

std::string chromium() {
  if (const char* given = std::getenv("ELGEN_CHROMIUM")) return given;
  for (const char* name : {"/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome"})
    if (fs::exists(name)) return name;
  return "";
}

std::string browser_command(const std::string& browser) {
  return "'" + browser +
         "' --headless --no-sandbox --disable-gpu --hide-scrollbars --window-size=1000,900 "
         "--virtual-time-budget=20000 ";
}

long integer_field(const std::string& json, const std::string& key) {
  const std::regex r("\"" + key + "\":(-?[0-9]+)");
  std::smatch m;
  if (!std::regex_search(json, m, r)) return -999999;
  return std::stol(m[1]);
}

struct sample {
  double t = 0;
  std::vector<std::pair<double, double>> drawn;
};

// The samples of the animation of experiment `name` in the self-test's JSON.
std::vector<sample> samples_of(const std::string& all, const std::string& name) {
  std::vector<sample> out;
  const auto begin = all.find("{\"id\":\"mechanism-" + name + "\"");
  if (begin == std::string::npos) return out;
  const auto end = all.find("{\"id\":", begin + 1);
  const std::string json = all.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
  const std::regex one(R"(\{"t":([-0-9.e+]+),"drawn":\[((\[[-0-9.e+]+,[-0-9.e+]+\],?)*)\]\})");
  const std::regex pair(R"(\[([-0-9.e+]+),([-0-9.e+]+)\])");
  for (auto it = std::sregex_iterator(json.begin(), json.end(), one); it != std::sregex_iterator(); ++it) {
    sample s;
    s.t = std::stod((*it)[1]);
    const std::string points = (*it)[2];
    for (auto p = std::sregex_iterator(points.begin(), points.end(), pair); p != std::sregex_iterator(); ++p)
      s.drawn.emplace_back(std::stod((*p)[1]), std::stod((*p)[2]));
    out.push_back(s);
  }
  return out;
}

// The drawn positions at the trajectory row of time t, computed with GiNaC from the model file
// (bodies, then points; three components in the documented oblique view x + y/2, z + 3y/10).
std::vector<std::pair<double, double>> expected_positions(const model& m, const experiment& x, const csv_table& data,
                                                          double t) {
  const std::vector<std::string>* row = nullptr;
  for (const auto& r : data.rows)
    if (std::abs(cell_number(r[0]) - t) <= 1e-9 * std::max(1.0, std::abs(t))) row = &r;
  if (!row) return {};
  GiNaC::exmap at;
  for (const auto& p : m.parameters) at[p.symbol] = p.value;
  for (const auto& [name, value] : x.parameters)
    for (const auto& p : m.parameters)
      if (p.name == name) at[p.symbol] = value;
  for (const auto& c : m.coordinates) at[c.q] = cell_number((*row)[static_cast<std::size_t>(data.column(c.name))]);
  for (const auto& c : m.controls) at[c.u] = cell_number((*row)[static_cast<std::size_t>(data.column(c.name))]);
  at[m.t] = t;
  std::vector<std::vector<GiNaC::ex>> positions;
  for (const auto& b : m.bodies) positions.push_back(b.position);
  for (const auto& p : m.points) positions.push_back(p.position);
  std::vector<std::pair<double, double>> out;
  for (const auto& r : positions) {
    std::vector<double> v;
    for (const auto& c : r) v.push_back(GiNaC::ex_to<GiNaC::numeric>(GiNaC::evalf(c.subs(at))).to_double());
    out.push_back(v.size() == 3 ? std::make_pair(v[0] + v[1] / 2, v[2] + 3 * v[1] / 10) : std::make_pair(v[0], v[1]));
  }
  return out;
}

// The shipped models' names (models/*.toml), sorted.
std::vector<std::string> shipped_models() { return elgen::testing::model_files_in(ELGEN_MODELS_DIR); }

// An empty directory of this test's own (tests run in parallel).
fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(ELGEN_TEST_WORK_DIR) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

}  // namespace

// One founding worksheet per test (each a browser run of a few seconds).
class founding_page : public ::testing::TestWithParam<std::string> {};

TEST_P(founding_page, typesets_fits_the_page_and_animates_the_trajectory) {
  const std::string browser = chromium();
  if (browser.empty())
    GTEST_SKIP() << "Chromium is not installed (Debian's chromium, or set ELGEN_CHROMIUM): the HTML worksheets are not "
                    "checked in a browser";
  const std::string name = GetParam();
  const fs::path dir = fresh_dir("browser_" + name);
  {
    const std::string model_file = std::string(ELGEN_MODELS_DIR) + "/" + name + ".toml";
    ASSERT_EQ(run(std::string(ELGEN_EXE) + " worksheet " + model_file + " --format html --output-dir " + dir.string() +
                  " --simulator " + ELSIM_EXE + " > /dev/null"),
              0);
    const fs::path page = dir / (name + ".html");
    ASSERT_TRUE(fs::exists(page));
    ASSERT_TRUE(fs::exists(dir / "katex" / "katex.min.js"));
    const std::string html = read(page);
    EXPECT_EQ(html.find("http://"), html.find("http://www.w3.org/2000/svg"))
        << "the page loads nothing from the network";
    EXPECT_EQ(html.find("https://"), std::string::npos);
    const fs::path dom = dir / (name + ".dom.html");
    ASSERT_EQ(run(browser_command(browser) + "--dump-dom 'file://" + page.string() + "#selftest' > " + dom.string() +
                  " 2> /dev/null"),
              0);
    const std::string result = read(dom);
    const auto begin = result.find("<pre id=\"selftest\">");
    ASSERT_NE(begin, std::string::npos) << "the page did not check itself (no #selftest result)";
    const std::string json = result.substr(begin, result.find("</pre>", begin) - begin);
    EXPECT_GT(integer_field(json, "math"), 20) << "the math was not typeset";
    EXPECT_EQ(integer_field(json, "katex_errors"), 0);
    EXPECT_EQ(integer_field(json, "wide_math"), 0)
        << "a display is wider than its 1000-pixel column: " << json.substr(0, 2000);
    EXPECT_LE(integer_field(json, "page_overflow"), 0) << "the page scrolls sideways at 1000 pixels";
    // Each animation at two times: the positions drawn are the trajectory's, and they move.
    const model m = read_model(model_file);
    ASSERT_FALSE(m.experiments.empty());
    for (const experiment& x : m.experiments) {
      SCOPED_TRACE("experiment " + x.name);
      if (x.draws_points()) {  // a sweep or a section: points, no mechanism to animate
        EXPECT_TRUE(samples_of(json, x.name).empty()) << json;
        continue;
      }
      const csv_table data = read_csv((dir / (name + "_" + x.name + ".csv")).string());
      const std::vector<sample> samples = samples_of(json, x.name);
      ASSERT_EQ(samples.size(), 2u) << json;
      for (const sample& s : samples) {
        const auto expected = expected_positions(m, x, data, s.t);
        ASSERT_EQ(expected.size(), s.drawn.size())
            << "t = " << s.t << " is no row of the trajectory, or points are missing";
        for (std::size_t k = 0; k < expected.size(); ++k) {
          EXPECT_NEAR(s.drawn[k].first, expected[k].first, 1e-5 * std::max(1.0, std::abs(expected[k].first)))
              << "point " << k;
          EXPECT_NEAR(s.drawn[k].second, expected[k].second, 1e-5 * std::max(1.0, std::abs(expected[k].second)))
              << "point " << k;
        }
      }
      EXPECT_GT(samples[1].t, samples[0].t);
      double moved = 0;
      for (std::size_t k = 0; k < samples[0].drawn.size(); ++k)
        moved = std::max(moved, std::hypot(samples[1].drawn[k].first - samples[0].drawn[k].first,
                                           samples[1].drawn[k].second - samples[0].drawn[k].second));
      EXPECT_GT(moved, 1e-3) << "the mechanism did not move between the two times";
    }
    // A screenshot for people to look at (build/tests/worksheet_work/browser/<name>.png).
    EXPECT_EQ(run(browser_command(browser) + "--screenshot=" + (dir / (name + ".png")).string() + " 'file://" +
                  page.string() + "' > /dev/null 2>&1"),
              0);
    EXPECT_TRUE(fs::exists(dir / (name + ".png")));
  }
}

INSTANTIATE_TEST_SUITE_P(browser, founding_page, ::testing::ValuesIn(founding),
                         [](const auto& info) { return info.param; });

TEST(browser, the_founding_models_are_checked) { EXPECT_GE(founding.size(), 4u); }

// Every shipped model's derivation as an HTML page: typeset without an error, nothing wider than
// the 1000-pixel column (the widest displays are the double pendulum's impact laws).
class shipped_page : public ::testing::TestWithParam<std::string> {};

TEST_P(shipped_page, typesets_within_the_column) {
  const std::string browser = chromium();
  if (browser.empty()) GTEST_SKIP() << "Chromium is not installed (Debian's chromium, or set ELGEN_CHROMIUM)";
  const std::string name = GetParam();
  const fs::path dir = fresh_dir("browser_all_" + name);
  const fs::path model_file = fs::path(ELGEN_MODELS_DIR) / (name + ".toml");
  {
    ASSERT_EQ(run(std::string(ELGEN_EXE) + " worksheet " + model_file.string() +
                  " --format html --no-experiments --output-dir " + dir.string() + " > /dev/null"),
              0);
    const fs::path dom = dir / (name + ".dom.html");
    ASSERT_EQ(run(browser_command(browser) + "--dump-dom 'file://" + (dir / (name + ".html")).string() +
                  "#selftest' > " + dom.string() + " 2> /dev/null"),
              0);
    const std::string result = read(dom);
    const auto begin = result.find("<pre id=\"selftest\">");
    ASSERT_NE(begin, std::string::npos);
    const std::string json = result.substr(begin, result.find("</pre>", begin) - begin);
    EXPECT_GT(integer_field(json, "math"), 10);
    EXPECT_EQ(integer_field(json, "katex_errors"), 0);
    EXPECT_EQ(integer_field(json, "wide_math"), 0) << json.substr(0, 1500);
    EXPECT_LE(integer_field(json, "page_overflow"), 0);
  }
}

INSTANTIATE_TEST_SUITE_P(browser, shipped_page, ::testing::ValuesIn(shipped_models()),
                         [](const auto& info) { return info.param; });

TEST(browser, every_shipped_model_is_checked) { EXPECT_GE(shipped_models().size(), 10u); }
