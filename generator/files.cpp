#include "files.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace elgen {
namespace {

[[noreturn]] void fail(const std::string& what, const std::string& path, int error) {
  throw std::runtime_error("cannot " + what + " " + path + (error ? std::string(": ") + std::strerror(error) : ""));
}

}  // namespace

void write_file(const std::string& path, const std::string& content) {
  errno = 0;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) fail("write", path, errno);
  const bool written = std::fwrite(content.data(), 1, content.size(), f) == content.size() && std::fflush(f) == 0;
  const int error = errno;
  if (std::fclose(f) != 0 || !written) fail("write", path, error ? error : errno);
}

void write_file_if_changed(const std::string& path, const std::string& content) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(path, ec) && read_file(path) == content) return;
  // Beside it, with a short name (a file name near NAME_MAX leaves no room for a suffix).
  const std::filesystem::path target(path);
  const std::string tmp =
      (target.parent_path() / ("." + target.filename().string().substr(0, 64) + ".tmp-" + std::to_string(::getpid())))
          .string();
  try {
    write_file(tmp, content);
  } catch (...) {
    std::filesystem::remove(tmp, ec);
    throw;
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    const std::string reason = ec.message();
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error("cannot replace " + path + ": " + reason);
  }
}

}  // namespace elgen
