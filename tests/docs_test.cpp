// The project documents itself: every key the model reader accepts appears in the model-file
// reference, every option of both programs in the command-line reference, every CSV column
// elsim writes in the file formats; the README links them; nothing points outside the project.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "elgen/runtime/text.hpp"
#include "expression.hpp"
#include "model.hpp"
#include "process_support.hpp"

using ::testing::HasSubstr;

namespace {

const std::string root = ELGEN_SOURCE_DIR;

using elgen::runtime::read_file;

// The options a program's --help lists ("--t-end", ...).
std::set<std::string> options_in_help(const std::string& command) {
  const std::string help = process_support::run(command + " --help").output;
  std::set<std::string> options;
  const std::regex option("--[a-z][a-z-]*");
  for (auto it = std::sregex_iterator(help.begin(), help.end(), option); it != std::sregex_iterator(); ++it)
    options.insert(it->str());
  return options;
}

}  // namespace

TEST(docs, every_key_the_reader_accepts_is_in_the_model_file_reference) {
  const std::string reference = read_file(root + "/docs/model-files.md");
  ASSERT_FALSE(reference.empty());
  std::size_t keys = 0;
  for (const auto& [section, names] : elgen::model_file_keys())
    for (const auto& key : names) {
      ++keys;
      const bool documented = reference.find("`" + key + "`") != std::string::npos ||
                              reference.find("`[" + key + "]`") != std::string::npos ||
                              reference.find("`[[" + key + "]]`") != std::string::npos;
      EXPECT_TRUE(documented) << section << " key '" << key << "' is not in docs/model-files.md";
    }
  EXPECT_GE(keys, 50u);
  for (const auto& function : elgen::supported_functions())
    EXPECT_NE(reference.find(" " + function), std::string::npos) << "function " << function;
}

TEST(docs, every_option_of_both_programs_is_in_the_command_line_reference) {
  const std::string reference = read_file(root + "/docs/command-line.md");
  ASSERT_FALSE(reference.empty());
  std::set<std::string> options = options_in_help(ELSIM_EXE);
  for (const char* sub : {"derive", "generate", "check", "worksheet"})
    for (const auto& o : options_in_help(std::string(ELGEN_EXE) + " " + sub)) options.insert(o);
  EXPECT_GE(options.size(), 20u);
  for (const auto& o : options)
    EXPECT_NE(reference.find("`" + o), std::string::npos) << o << " is not in docs/command-line.md";
}

TEST(docs, every_column_elsim_writes_is_in_the_file_formats) {
  const std::string formats = read_file(root + "/docs/file-formats.md");
  for (const char* column : {"time", "energy", "contact_force", "index", "event", "energy_before", "energy_after",
                             "_before", "zeno_impacts", "zeno_remainder", "grazing:", "zeno:", "release:"})
    EXPECT_NE(formats.find(column), std::string::npos) << column << " is not in docs/file-formats.md";
  // The event log's header as elsim writes it.
  const auto run =
      process_support::run(std::string(ELSIM_EXE) + " bouncing_ball --t-end 1 --output /dev/null --events -");
  const std::string header = run.output.substr(0, run.output.find('\n'));
  std::stringstream cells(header);
  for (std::string c; std::getline(cells, c, ',');)
    if (c != "z" && c != "z_dot" && c != "z_before" && c != "z_dot_before") {
      EXPECT_NE(formats.find("`" + c + "`"), std::string::npos) << c << " is not in docs/file-formats.md";
    }
}

TEST(docs, the_readme_links_the_docs_and_nothing_points_outside_the_project) {
  const std::string readme = read_file(root + "/README.md");
  for (const char* page : {"docs/model-files.md", "docs/command-line.md", "docs/file-formats.md", "docs/security.md",
                           "docs/architecture.md", "docs/python.md"}) {
    EXPECT_NE(readme.find(std::string("(") + page + ")"), std::string::npos)
        << page << " is not linked from the README";
    const std::string text = read_file(root + "/" + page);
    EXPECT_FALSE(text.empty()) << page;
    EXPECT_EQ(text.find("../shared"), std::string::npos) << page;
    EXPECT_EQ(text.find("DESIGN.md"), std::string::npos) << page;
  }
  EXPECT_EQ(readme.find("../shared"), std::string::npos);
  EXPECT_EQ(readme.find("DESIGN.md"), std::string::npos);
}

// The architecture page names every part of the generator (the layers of tests/layering.cmake)
// and every header of the runtime, so that a new part cannot go unmentioned.
TEST(docs, the_architecture_names_every_generator_part_and_runtime_header) {
  const std::string page = read_file(root + "/docs/architecture.md");
  ASSERT_FALSE(page.empty());
  const std::string layering = read_file(root + "/tests/layering.cmake");
  // The layers' quoted names, from set(layers to the statement after it.
  const std::size_t begin = layering.find("set(layers"), end = layering.find("set(level 0)", begin);
  ASSERT_NE(begin, std::string::npos);
  ASSERT_NE(end, std::string::npos);
  std::size_t parts = 0;
  const std::regex quoted("\"([^\"]*)\"");
  const std::string layers = layering.substr(begin, end - begin);
  for (auto it = std::sregex_iterator(layers.begin(), layers.end(), quoted); it != std::sregex_iterator(); ++it) {
    std::istringstream names(it->str(1));
    for (std::string name; names >> name; ++parts)
      EXPECT_THAT(page, HasSubstr("`" + name + "`")) << "generator part " << name << " is not in docs/architecture.md";
  }
  EXPECT_GT(parts, 30u);
  std::size_t headers = 0;
  for (const char* dir : {"", "events/", "detail/"}) {
    const std::string path = root + "/runtime/include/elgen/runtime/" + dir;
    for (const auto& entry : std::filesystem::directory_iterator(path)) {
      if (entry.path().extension() != ".hpp") continue;
      ++headers;
      const std::string name = std::string(dir) + entry.path().filename().string();
      const std::string stem = entry.path().stem().string();
      const bool named = page.find("`" + name + "`") != std::string::npos ||
                         page.find("`" + std::string(dir) + stem + "`") != std::string::npos ||
                         page.find("`" + stem + "`") != std::string::npos;
      EXPECT_TRUE(named) << "runtime header " << name << " is not in docs/architecture.md";
    }
  }
  EXPECT_GT(headers, 15u);
}
