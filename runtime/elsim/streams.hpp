#pragma once
// What elsim prints on standard output and standard error, redirected by a program that embeds
// it (the Python module: a run's messages become an exception's, a JSON answer a Python object).
// Per thread: a redirection on one thread leaves another's output alone.

#include <cstdarg>
#include <cstdio>
#include <iostream>
#include <string>

namespace elsim {

namespace detail {
inline thread_local std::ostream* redirected_out = nullptr;
inline thread_local std::ostream* redirected_err = nullptr;
}  // namespace detail

inline std::ostream& standard_output() { return detail::redirected_out ? *detail::redirected_out : std::cout; }
inline std::ostream& standard_error() { return detail::redirected_err ? *detail::redirected_err : std::cerr; }
// Whether standard error is the process's own (a progress line may be drawn on a terminal).
inline bool errors_redirected() { return detail::redirected_err != nullptr; }

// printf to standard_error().
#if defined(__GNUC__)
__attribute__((format(printf, 1, 2)))
#endif
inline void
print_error(const char* format, ...) {
  std::va_list args;
  va_start(args, format);
  std::va_list again;
  va_copy(again, args);
  const int n = std::vsnprintf(nullptr, 0, format, args);
  va_end(args);
  std::string text(n > 0 ? static_cast<std::size_t>(n) : 0, '\0');
  if (n > 0) std::vsnprintf(text.data(), text.size() + 1, format, again);
  va_end(again);
  standard_error() << text << std::flush;
}

// Redirects this thread's standard output and error while it lives.
class redirect_streams {
 public:
  redirect_streams(std::ostream& out, std::ostream& err) : out_(detail::redirected_out), err_(detail::redirected_err) {
    detail::redirected_out = &out;
    detail::redirected_err = &err;
  }
  ~redirect_streams() {
    detail::redirected_out = out_;
    detail::redirected_err = err_;
  }
  redirect_streams(const redirect_streams&) = delete;
  redirect_streams& operator=(const redirect_streams&) = delete;

 private:
  std::ostream* out_;
  std::ostream* err_;
};

}  // namespace elsim
