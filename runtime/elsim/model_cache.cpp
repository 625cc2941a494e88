#include "model_cache.hpp"

#include <fcntl.h>
#include <pwd.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "elgen/runtime/text.hpp"

namespace fs = std::filesystem;

namespace elsim {
namespace {

constexpr const char* record_file = "record.txt";

std::string octal_mode(mode_t mode) {
  char buffer[8];
  std::snprintf(buffer, sizeof buffer, "%04o", static_cast<unsigned>(mode & 07777));
  return buffer;
}

// The home directory of this user's account (for a process without HOME).
std::string account_home() {
  if (const passwd* pw = getpwuid(geteuid()); pw && pw->pw_dir && pw->pw_dir[0] == '/') return pw->pw_dir;
  return "";
}

// Creates `path` and its missing parents with mode 0700 (as with umask 077, whatever the umask).
bool make_directories(const fs::path& path, int& error) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return true;
  if (path.has_parent_path() && path.parent_path() != path && !make_directories(path.parent_path(), error))
    return false;
  if (mkdir(path.c_str(), 0700) != 0 && errno != EEXIST) {
    error = errno;
    return false;
  }
  return true;
}

// The directory the cache goes in, and how it was chosen (for messages).
std::pair<fs::path, std::string> cache_place(const std::string& override_dir) {
  if (!override_dir.empty()) return {override_dir, "the cache directory given"};
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && xdg[0] == '/')
    return {fs::path(xdg) / "elgen", "$XDG_CACHE_HOME/elgen"};
  if (const char* home = std::getenv("HOME"); home && home[0] == '/')
    return {fs::path(home) / ".cache" / "elgen", "$HOME/.cache/elgen"};
  if (const std::string home = account_home(); !home.empty())
    return {fs::path(home) / ".cache" / "elgen", "the account's home directory"};
  const char* tmp = std::getenv("TMPDIR");
  const fs::path base = tmp && tmp[0] == '/' ? fs::path(tmp) : fs::path("/tmp");
  return {base / ("elgen-" + std::to_string(geteuid())), "a directory of this user's in the temporary directory"};
}

// The size and hash of a file's bytes ("" when it cannot be read).
std::string file_fingerprint(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return "";
  std::uint64_t h = elgen::runtime::hash_basis, size = 0;
  std::vector<char> buffer(1 << 16);
  for (std::size_t n; (n = std::fread(buffer.data(), 1, buffer.size(), f)) > 0;) {
    h = elgen::runtime::fnv1a(buffer.data(), n, h);
    size += n;
  }
  const bool ok = !std::ferror(f);
  std::fclose(f);
  if (!ok) return "";
  char out[64];
  std::snprintf(out, sizeof out, "size %llu hash %016llx", static_cast<unsigned long long>(size),
                static_cast<unsigned long long>(h));
  return out;
}

}  // namespace

std::string trust_problem(const std::string& path, bool directory) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) return path + " cannot be read: " + std::strerror(errno);
  if (directory ? !S_ISDIR(st.st_mode) : !S_ISREG(st.st_mode))
    return path + " is not a " + (directory ? "directory" : "regular file");
  if (st.st_uid != geteuid())
    return path + " belongs to another user (uid " + std::to_string(st.st_uid) + ", not " + std::to_string(geteuid()) +
           ")";
  if ((st.st_mode & (S_IWGRP | S_IWOTH)) != 0)
    return path + " is writable by other users (mode " + octal_mode(st.st_mode) + ")";
  return "";
}

cache_directory open_cache(const std::string& override_dir) {
  cache_directory out;
  const auto [path, how] = cache_place(override_dir);
  out.path = path.string();
  int error = 0;
  if (!make_directories(path, error)) {
    out.error = "cannot create the cache directory " + out.path + " (" + how + "): " + std::strerror(error) +
                " (set XDG_CACHE_HOME to a directory of yours)";
    return out;
  }
  if (const std::string problem = trust_problem(out.path, true); !problem.empty())
    out.error = "the cache directory is not private: " + problem +
                "; elsim loads compiled code from it, so it must be yours alone (remove it, or set XDG_CACHE_HOME "
                "to a directory of yours)";
  return out;
}

std::string cache_entry_name(const std::string& stem, const std::string& hash) {
  // The longest name made from it: "<stem>-<hash>.tmp-<pid>" (a pid has at most 10 digits).
  const std::size_t room = NAME_MAX - (1 + hash.size() + 5 + 10);
  return stem.substr(0, std::min<std::size_t>(stem.size(), std::min<std::size_t>(room, 64))) + "-" + hash;
}

std::string make_private_directory(const std::string& path) {
  std::error_code ec;
  fs::remove_all(path, ec);
  if (mkdir(path.c_str(), 0700) != 0) return "cannot create " + path + ": " + std::strerror(errno);
  return "";
}

std::string seal_entry(const std::string& dir, const std::string& object) {
  std::error_code ec;
  for (const auto& e : fs::recursive_directory_iterator(dir, ec)) {
    const bool executable = e.is_directory() || e.path() == fs::path(object);
    if (chmod(e.path().c_str(), executable ? 0700 : 0600) != 0)
      return "cannot make " + e.path().string() + " private: " + std::strerror(errno);
  }
  if (chmod(dir.c_str(), 0700) != 0) return "cannot make " + dir + " private: " + std::strerror(errno);
  const std::string fingerprint = file_fingerprint(object);
  if (fingerprint.empty()) return "cannot read " + object;
  const fs::path record = fs::path(dir) / record_file;
  const int fd = open(record.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_NOFOLLOW | O_CLOEXEC, 0600);
  if (fd < 0) return "cannot write " + record.string() + ": " + std::strerror(errno);
  const std::string text = fingerprint + "\n";
  const bool written = write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  if (close(fd) != 0 || !written) return "cannot write " + record.string();
  return "";
}

std::string entry_problem(const std::string& dir, const std::string& object) {
  if (std::string p = trust_problem(dir, true); !p.empty()) return p;
  if (std::string p = trust_problem(object, false); !p.empty()) return p;
  const fs::path record = fs::path(dir) / record_file;
  if (std::string p = trust_problem(record.string(), false); !p.empty()) return p;
  std::string recorded = elgen::runtime::read_file(record.string());
  while (!recorded.empty() && recorded.back() == '\n') recorded.pop_back();
  if (file_fingerprint(object) != recorded)
    return object + " is not the file that was built (" + recorded + " recorded): truncated or changed";
  return "";
}

cache_lock::cache_lock(const std::string& path) {
  fd_ = open(path.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0600);
  if (fd_ < 0) {
    const int e = errno;
    read_only_ = e == EROFS || e == EACCES || e == EPERM;
    error_ = "cannot open the lock " + path + ": " + std::strerror(e) +
             (e == ELOOP ? " (it is a symbolic link: refused)" : "");
    return;
  }
  struct stat st {};
  if (fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode) || st.st_uid != geteuid()) {
    error_ = "the lock " + path + " is not this user's regular file: refused";
  } else if (flock(fd_, LOCK_EX) != 0) {
    error_ = "cannot lock " + path + ": " + std::strerror(errno);
  } else {
    return;
  }
  close(fd_);
  fd_ = -1;
}

cache_lock::~cache_lock() {
  if (fd_ < 0) return;
  flock(fd_, LOCK_UN);
  close(fd_);
}

std::string cache_info(const cache_directory& cache) {
  std::ostringstream o;
  o << "cache: " << cache.path << "\n";
  if (!cache.error.empty()) {
    o << "  not usable: " << cache.error << "\n";
    return o.str();
  }
  std::error_code ec;
  std::vector<std::pair<std::string, std::uintmax_t>> entries;
  std::uintmax_t total = 0;
  for (const auto& e : fs::directory_iterator(cache.path, ec)) {
    if (!e.is_directory() || e.path().string().find(".tmp-") != std::string::npos) continue;
    std::uintmax_t size = 0;
    for (const auto& f : fs::recursive_directory_iterator(e.path(), ec))
      if (f.is_regular_file()) size += f.file_size();
    entries.emplace_back(e.path().filename().string(), size);
    total += size;
  }
  std::sort(entries.begin(), entries.end());
  for (const auto& [name, size] : entries) o << "  " << name << "  " << (size + 1023) / 1024 << " KiB\n";
  o << entries.size() << " entr" << (entries.size() == 1 ? "y" : "ies") << ", " << (total + 1023) / 1024
    << " KiB (elsim --cache-clear removes them)\n";
  return o.str();
}

long clear_cache(const cache_directory& cache, std::string& error) {
  if (!cache.error.empty()) {
    error = cache.error;
    return -1;
  }
  std::error_code ec;
  long removed = 0;
  std::vector<fs::path> items;
  for (const auto& e : fs::directory_iterator(cache.path, ec)) items.push_back(e.path());
  for (const auto& p : items) {
    if (fs::remove_all(p, ec) == static_cast<std::uintmax_t>(-1) || ec) {
      error = "cannot remove " + p.string() + ": " + ec.message();
      return -1;
    }
    if (p.extension() != ".lock") ++removed;
  }
  return removed;
}

}  // namespace elsim
