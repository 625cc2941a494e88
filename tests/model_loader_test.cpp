// What keys a cached model entry (model_loader.hpp): the runtime headers it was compiled against.

#include "model_loader.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "simulator.hpp"

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// A simulator program defines its build facts (elgen_add_simulator writes them); this test
// loads no model, so it has none.
const elsim::build_facts& elsim::simulator_build_facts() {
  static const build_facts none{};
  return none;
}

// A cached entry is keyed by every runtime header it was compiled against, those of the event
// engine in elgen/runtime/events/ and elgen/runtime/detail/ too (a specialized entry compiles the
// engine in: an entry built before an engine change must not be loaded after it).
TEST(model_loader, the_headers_identity_reads_every_runtime_header) {
  const fs::path dir = fs::temp_directory_path() / ("elgen_headers_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "elgen" / "runtime" / "events");
  fs::create_directories(dir / "elgen" / "runtime" / "detail");
  const auto write = [](const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; };
  write(dir / "elgen" / "runtime" / "run.hpp", "a");
  write(dir / "elgen" / "runtime" / "events" / "guard_scan.hpp", "b");
  write(dir / "elgen" / "runtime" / "detail" / "hybrid_run.hpp", "c");
  write(dir / "elsim_model.hpp", "d");
  const std::string flags = "-O2 -I" + dir.string();
  const std::string before = elsim::runtime_headers_identity(flags);
  for (const char* name : {"run.hpp", "events/guard_scan.hpp", "detail/hybrid_run.hpp"})
    EXPECT_THAT(before, HasSubstr((dir / "elgen" / "runtime" / name).string())) << before;
  EXPECT_THAT(before, HasSubstr((dir / "elsim_model.hpp").string()));
  write(dir / "elgen" / "runtime" / "events" / "guard_scan.hpp", "b, edited");
  EXPECT_NE(elsim::runtime_headers_identity(flags), before);
  const std::string edited = elsim::runtime_headers_identity(flags);
  write(dir / "elgen" / "runtime" / "detail" / "hybrid_run.hpp", "c, edited");
  EXPECT_NE(elsim::runtime_headers_identity(flags), edited);
  EXPECT_EQ(elsim::runtime_headers_identity("-O2"), "");  // no -I: nothing read
  fs::remove_all(dir);
}
