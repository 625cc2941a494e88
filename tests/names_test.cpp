// Every name the reader accepts compiles: hostile names (macros of the C and C++ libraries, the
// compiler's reserved identifiers, keywords, members of the generated struct) are tried as the
// model's name, a coordinate, a control, a parameter, an output and an event; each is refused
// with a message, or the generated code using it compiles under -DNDEBUG -Wall -Wextra -Werror
// in the GNU dialect (which defines `linux` and `unix`), after the headers elsim includes.

#include "names.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "codegen.hpp"
#include "euler_lagrange.hpp"
#include "events.hpp"
#include "model.hpp"
#include "model_error.hpp"
#include "process_support.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// Names that would not compile, or would mean something else, if they reached the C++ as they
// are; and a few ordinary ones (the test must see some accepted).
std::vector<std::string> hostile_names() {
  std::vector<std::string> names = {
      "NDEBUG", "M_SQRT2", "M_PI_2", "M_PI", "M_E", "M_LN2", "M_SQRT1_2", "M_2_SQRTPI", "FP_NAN", "FP_ZERO",
      "FP_INFINITE", "EXIT_SUCCESS", "EXIT_FAILURE", "RAND_MAX", "EOF", "NULL", "INFINITY", "NAN", "HUGE_VAL",
      "CHAR_BIT", "INT_MAX", "LONG_MIN", "DBL_MAX", "DBL_EPSILON", "FLT_EVAL_METHOD", "SIGINT", "SIGSEGV", "O_RDONLY",
      "S_IRUSR", "EINVAL", "ERANGE", "EDOM", "BUFSIZ", "FILENAME_MAX", "L_tmpnam", "SEEK_SET", "stdin", "stdout",
      "stderr", "errno", "assert", "offsetof", "alloca", "math_errhandling", "linux", "unix", "major", "minor", "isnan",
      "signbit", "fpclassify", "isinf", "isfinite", "char16_t", "char32_t", "char8_t", "wchar_t", "concept", "requires",
      "co_await", "typeof", "asm", "restrict", "constinit", "consteval", "__linux", "__linux__", "_GNU_SOURCE",
      "__int128", "__GNUC__", "__cplusplus", "_Pragma", "__func__", "__FILE__", "__LINE__", "_X", "a__b",
      "EIGEN_VERSION_AT_LEAST", "EIGEN_WORLD_VERSION", "eigen_assert", "std", "Eigen", "elgen", "elsim", "models",
      "generated", "y", "p", "u", "dydt", "M", "f", "q", "out", "model", "state", "result", "value", "k", "i", "n",
      "sin", "Pi", "t", "time", "energy",
      // ordinary names: accepted, and they must compile too
      "theta", "x1", "length", "omega_0", "alpha"};
  for (const auto& member : elgen::generated_member_names()) names.push_back(member);
  std::vector<std::string> distinct;
  for (const auto& n : names)
    if (std::find(distinct.begin(), distinct.end(), n) == distinct.end()) distinct.push_back(n);
  return distinct;
}

enum class role { model_name, coordinate, control, parameter, output, event };
const std::vector<role> roles = {role::model_name, role::coordinate, role::control,
                                 role::parameter,  role::output,     role::event};

const char* role_name(role r) {
  switch (r) {
    case role::model_name:
      return "model name";
    case role::coordinate:
      return "coordinate";
    case role::control:
      return "control";
    case role::parameter:
      return "parameter";
    case role::output:
      return "output";
    case role::event:
      return "event";
  }
  return "";
}

// A model file using every name of `names` in role `r` (a model's name: the first only).
std::string model_text(role r, const std::vector<std::string>& names, const std::string& model_name) {
  std::string coordinates = "[coordinates]\n", parameters = "[parameters]\ngk = 9.8\n", controls, outputs, events;
  std::string kinetic = "1/2*zq_dot^2", potential = "gk*zq^2";
  coordinates += "zq = { initial = 0.1, velocity = 0 }\n";
  for (const auto& n : names) {
    switch (r) {
      case role::coordinate:
        coordinates += n + " = { initial = 0.2, velocity = 0.1 }\n";
        kinetic += " + 1/2*" + n + "_dot^2";
        potential += " + gk*" + n + "^2";
        break;
      case role::control:
        if (controls.empty()) controls = "[controls]\n";
        controls += n + " = { initial = 0.5 }\n";
        potential += " + " + n + "*zq^2";
        break;
      case role::parameter:
        parameters += n + " = 1.5\n";
        potential += " + " + n + "*zq^2";
        break;
      case role::output:
        if (outputs.empty()) outputs = "[outputs]\n";
        outputs += n + " = \"2*zq\"\n";
        break;
      case role::event:
        events += "[[event]]\nname = \"" + n + "\"\nwhen = \"zq - 0.05\"\ndirection = \"falling\"\n";
        break;
      case role::model_name:
        break;
    }
  }
  return "name = \"" + model_name + "\"\n" + parameters + coordinates + controls + "[lagrangian]\nL = \"" + kinetic +
         " - (" + potential + ")\"\n" + outputs + events;
}

std::string model_name_of(role r, const std::string& name) {
  return r == role::model_name ? name : std::string("hostile_") + role_name(r)[0] + std::to_string(static_cast<int>(r));
}

// The reader's verdict on one name in one role: empty when accepted, else its message.
std::string refusal(role r, const std::string& name) {
  const std::string stem = model_name_of(r, name);
  try {
    elgen::parse_model(model_text(r, {name}, stem), stem + ".toml");
    return "";
  } catch (const elgen::model_error& e) {
    return e.what();
  }
}

std::string header_of(const std::string& text, const std::string& file) {
  const elgen::model m = elgen::parse_model(text, file);
  const elgen::derivation d = elgen::derive(m);
  const elgen::events_derivation e = elgen::derive_events(m, d);
  elgen::header_options options;
  options.linearization = true;  // the larger header
  return elgen::generate_header(m, d, e, text, options);
}

TEST(names, every_accepted_hostile_name_compiles_in_every_role) {
  const fs::path dir = fs::temp_directory_path() / ("elgen_names_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream source(dir / "all.cpp");
  source << "#include \"elsim_model.hpp\"\n";
  std::size_t accepted = 0, refused = 0;
  for (role r : roles) {
    std::vector<std::string> ok;
    for (const auto& name : hostile_names()) {
      const std::string why = refusal(r, name);
      if (why.empty()) {
        ok.push_back(name);
        continue;
      }
      ++refused;
      // A refusal names the item and says why.
      EXPECT_THAT(why, HasSubstr("'" + name + "'")) << role_name(r) << ": " << why;
    }
    accepted += ok.size();
    EXPECT_FALSE(ok.empty()) << role_name(r);
    if (r == role::model_name) {
      for (const auto& name : ok) {
        std::ofstream(dir / (name + ".hpp")) << header_of(model_text(r, {}, name), name + ".toml");
        source << "#include \"" << name << ".hpp\"\nstatic_assert(elgen::models::" << name << "::n_state == 2);\n";
      }
      continue;
    }
    const std::string stem = model_name_of(r, "");
    std::ofstream(dir / (stem + ".hpp")) << header_of(model_text(r, ok, stem), stem + ".toml");
    source << "#include \"" << stem << ".hpp\"\n";
  }
  source << "int main() { return 0; }\n";
  source.close();
  EXPECT_GT(refused, 100u);
  EXPECT_GT(accepted, 20u);
  const auto r =
      process_support::run(std::string(ELGEN_TEST_CXX) + " -std=gnu++17 -DNDEBUG -Wall -Wextra -Werror -fsyntax-only " +
                           ELGEN_TEST_INCLUDES + " -I" + dir.string() + " " + (dir / "all.cpp").string());
  EXPECT_EQ(r.status, 0) << r.output.substr(0, 6000);
  fs::remove_all(dir);
}

TEST(names, the_messages_say_why) {
  EXPECT_THAT(refusal(role::parameter, "NDEBUG"), HasSubstr("parameter 'NDEBUG': 'NDEBUG' is reserved (a macro"));
  EXPECT_THAT(refusal(role::coordinate, "__int128"), HasSubstr("belong to the C++ compiler"));
  EXPECT_THAT(refusal(role::model_name, "n_state"), HasSubstr("'n_state' is reserved (a name of the generated code)"));
  EXPECT_THAT(refusal(role::control, "char16_t"), HasSubstr("a C++ keyword"));
  EXPECT_THAT(refusal(role::output, "M_SQRT2"), HasSubstr("a macro"));
  EXPECT_EQ(refusal(role::parameter, "theta"), "");
}

// The list of the generated struct's members is complete: every name a shipped model's header
// declares at the struct's scope is in it.
TEST(names, every_member_of_a_generated_struct_is_reserved) {
  const std::set<std::string> members(elgen::generated_member_names().begin(), elgen::generated_member_names().end());
  for (const auto& entry : fs::directory_iterator(std::string(ELGEN_TEST_DIR) + "/../generated")) {
    std::ifstream in(entry.path());
    bool inside = false;
    for (std::string line; std::getline(in, line);) {
      if (line.rfind("struct ", 0) == 0) inside = true;
      if (line == "};") inside = false;
      if (!inside || line.size() < 3 || line.compare(0, 2, "  ") != 0 || line[2] == ' ' || line[2] == '/') continue;
      // The declared name: the identifier before '(' (a function), '{' or '=' (a constant).
      const auto end = line.find_first_of("({=;");
      if (end == std::string::npos) continue;
      std::string head = line.substr(0, end);
      while (!head.empty() && head.back() == ' ') head.pop_back();
      const auto start = head.find_last_of(" *&");
      const std::string name = head.substr(start == std::string::npos ? 0 : start + 1);
      if (name.empty() || name.back() == '_') continue;
      EXPECT_TRUE(members.count(name)) << entry.path().filename() << ": " << name << " in: " << line;
    }
  }
}

TEST(names, the_compilers_macros_were_listed) {
  const auto& macros = elgen::compiler_macro_names();
  EXPECT_GT(macros.size(), 300u);
  for (const std::string m : {"NDEBUG", "M_SQRT2", "EXIT_SUCCESS", "FP_NAN", "INT_MAX"})
    EXPECT_TRUE(std::find(macros.begin(), macros.end(), m) != macros.end()) << m;
}

}  // namespace
