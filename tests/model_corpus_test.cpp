// The corpora of odd model files. Every file under tests/bad_models/ must be refused by derive,
// generate and check with the message its first line names ("# expect: :LINE: item: rule"),
// after the file's path; never a crash, a hang or an exit status 0. Every file under
// tests/odd_models/ is accepted: the build generated it and compiled it under -Wall -Wextra
// -Werror (see CMakeLists.txt), and here each runs.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "elgen/runtime/simulation.hpp"
#include "odd_constants_runs.hpp"
#include "odd_control_guard_runs.hpp"
#include "odd_functions_runs.hpp"
#include "odd_minimal_runs.hpp"
#include "odd_move_guard_runs.hpp"
#include "odd_names_runs.hpp"
#include "odd_outputs_runs.hpp"
#include "odd_title_runs.hpp"
#include "process_support.hpp"
#include "runtime_support.hpp"

using ::testing::HasSubstr;
using ::testing::StartsWith;
namespace fs = std::filesystem;

namespace {

const std::string elgen = ELGEN_EXE;
const std::string test_dir = ELGEN_TEST_DIR;

using elgen::testing::model_files_in;

std::string expectation_of(const std::string& path) {
  std::ifstream in(path);
  std::string first;
  std::getline(in, first);
  const std::string marker = "# expect: ";
  return first.rfind(marker, 0) == 0 ? first.substr(marker.size()) : "";
}

class bad_model : public ::testing::TestWithParam<std::string> {};

TEST_P(bad_model, is_refused_with_its_message_by_every_command) {
  const std::string path = test_dir + "/bad_models/" + GetParam() + ".toml";
  const std::string expected = expectation_of(path);
  ASSERT_FALSE(expected.empty()) << path << ": the first line must be '# expect: <message after the path>'";
  const std::string out_dir = std::string(::testing::TempDir()) + "/bad_model_" + GetParam();
  for (const std::string command : {"derive", "generate", "check"}) {
    const std::string extra = command == "generate" ? " --output-dir " + out_dir : "";
    const auto r = process_support::run(elgen + " " + command + " " + path + extra);
    EXPECT_EQ(r.status, 1) << command << ": " << r.output;
    EXPECT_THAT(r.output, StartsWith(path + expected)) << command;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << command << ": one line\n" << r.output;
  }
  EXPECT_FALSE(fs::exists(out_dir + "/" + GetParam() + ".hpp")) << "a refused model wrote a header";
}

INSTANTIATE_TEST_SUITE_P(corpus, bad_model, ::testing::ValuesIn(model_files_in(test_dir + "/bad_models")),
                         [](const auto& info) { return info.param; });

TEST(bad_model_corpus, has_at_least_60_kinds) { EXPECT_GE(model_files_in(test_dir + "/bad_models").size(), 60u); }

// Runs a model for two time units from its defaults: it completes, with a finite energy.
template <class Model>
void runs_from_its_defaults() {
  const elgen::runtime::lagrangian_system<Model> s;
  elgen::runtime::run_options o;
  o.t_end = 2;
  o.sample_dt = 0.01;
  double last_t = -1, last_energy = 0;
  const auto result =
      elgen::runtime::simulate(s, elgen::testing::default_state<Model>(), o, [&](double t, const auto& y) {
        last_t = t;
        last_energy = s.energy(t, y);
      });
  EXPECT_EQ(result.status, elgen::runtime::outcome::completed) << Model::name << ": " << result.message;
  EXPECT_DOUBLE_EQ(last_t, 2.0) << Model::name;
  EXPECT_TRUE(std::isfinite(last_energy)) << Model::name;
}

TEST(odd_models, each_generates_compiles_and_runs) {
  namespace models = elgen::models;
  runs_from_its_defaults<models::odd_constants>();
  runs_from_its_defaults<models::odd_control_guard>();
  runs_from_its_defaults<models::odd_functions>();
  runs_from_its_defaults<models::odd_minimal>();
  runs_from_its_defaults<models::odd_move_guard>();
  runs_from_its_defaults<models::odd_names>();
  runs_from_its_defaults<models::odd_outputs>();
  runs_from_its_defaults<models::odd_title>();
  EXPECT_EQ(model_files_in(test_dir + "/odd_models").size(), 8u) << "a new odd model must be run here too";
}

// What the title and description become in the generated code: the same text (escaped).
// Every command reads every odd model (and in seconds: odd_constants' theta^1000 made `elgen derive`
// factor a degree-999 polynomial for minutes).
TEST(odd_models, every_command_reads_each_and_derive_prints_every_format) {
  for (const std::string& name : model_files_in(test_dir + "/odd_models")) {
    const std::string path = test_dir + "/odd_models/" + name + ".toml";
    for (const std::string format : {"text", "latex", "json"}) {
      const auto r =
          process_support::run("timeout 60 " + elgen + " derive " + path + " --format " + format + " > /dev/null");
      EXPECT_EQ(r.status, 0) << name << " " << format << ": " << r.output;
    }
    const auto c = process_support::run("timeout 60 " + elgen + " check " + path + " > /dev/null");
    EXPECT_EQ(c.status, 0) << name << ": " << c.output;
  }
}

TEST(odd_models, a_title_with_control_characters_survives_escaping) {
  static constexpr char written[] = "a\0b\nc \?\?= */ \"quoted\" \\ \?\?/";
  EXPECT_EQ(std::string(elgen::models::odd_title::title, sizeof written - 1), std::string(written, sizeof written - 1));
}

}  // namespace
