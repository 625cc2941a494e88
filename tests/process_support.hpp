#pragma once
// Running the programs from the tests: exit status and everything they print.

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace process_support {

struct process_result {
  int status;
  std::string output;  // standard output and standard error
};

inline process_result run(const std::string& command) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
  const int status = pclose(pipe);
  return {WEXITSTATUS(status), out};
}

}  // namespace process_support
