#pragma once
// The end of the command-line programs' main (elgen, elsim): no exception escapes it, and output
// that could not be written is never reported as a success.

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <iostream>
#include <string>

namespace elgen::runtime {

// Whether everything written to standard output so far reached it: flushes std::cout and stdout.
inline bool standard_output_written() {
  std::cout.flush();
  return std::cout.good() && std::fflush(stdout) == 0 && !std::ferror(stdout);
}

// Runs `body` (returning an exit status) as a program's main: an exception that escapes it is
// reported as "<program>: <what>" with exit status 1; a success whose standard output could not
// be written (a full disk, /dev/full) becomes exit status 1 with a message.
template <class Body>
int run_program(const char* program, Body&& body) noexcept {
  int status = 1;
  try {
    status = body();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", program, e.what());
    status = 1;
  } catch (...) {
    std::fprintf(stderr, "%s: stopped by an unexpected error (please report it)\n", program);
    status = 1;
  }
  errno = 0;
  if (!standard_output_written()) {
    const int error = errno;
    std::fprintf(stderr, "%s: writing standard output failed%s%s\n", program, error ? ": " : "",
                 error ? std::strerror(error) : "");
    if (status == 0) status = 1;
  }
  return status;
}

}  // namespace elgen::runtime
