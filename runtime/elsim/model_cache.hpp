#pragma once
// elsim's cache of compiled model files, private to its user: the shared objects it holds are
// loaded into elsim (dlopen runs their code), so nothing in it may come from anyone else.
//   - Where: $XDG_CACHE_HOME/elgen (an absolute XDG_CACHE_HOME), else $HOME/.cache/elgen, else
//     .cache/elgen in the home directory of the user's account, else $TMPDIR/elgen-<uid> (or
//     /tmp/elgen-<uid>): never a shared fixed path. Created with mode 0700; refused, with a
//     message, when it is not a directory, not owned by this user, or writable by others.
//   - Entries: one directory per key (cache_entry_name: within NAME_MAX), built in a temporary
//     directory of the cache, its files made 0700/0600, then renamed into place: an entry is
//     never changed after that. It records the size and hash of its shared object (record.txt);
//     before a shared object is mapped, its owner, mode, size and hash are checked, and an entry
//     that fails is rebuilt (a truncated file is never mapped: that was a SIGBUS).
//   - Locks: an exclusive flock per key while an entry is built, on a file opened without
//     following a symbolic link (O_NOFOLLOW) and checked to be this user's regular file.
//   - Lookups take no lock: a cache that is read-only (a shared, prepared installation) still
//     serves the entries it has.
//   - elsim --cache-info lists the cache; elsim --cache-clear empties it.

#include <cstdint>
#include <string>

namespace elsim {

// The cache directory, or why it cannot be used.
struct cache_directory {
  std::string path;
  std::string error;  // non-empty: the cache cannot be used (the message says why and what to do)
};

// The cache directory for this user (see above), created if missing; `override_dir` (tests,
// loader_settings::cache_dir), when not empty, is used instead of the environment's.
cache_directory open_cache(const std::string& override_dir = "");

// Why `path` may not be trusted: it does not exist, is not a directory (or, with
// `directory` false, a regular file), is owned by another user, or is writable by group or
// others. Empty when it may.
std::string trust_problem(const std::string& path, bool directory);

// The name of the entry for a model `stem` and a key's hash: the stem cut so that the name and
// its lock and temporary names stay within NAME_MAX.
std::string cache_entry_name(const std::string& stem, const std::string& hash);

// Makes the entry being built in `dir` private (files 0600, the shared object and directories
// 0700) and writes its record of `object` (size and hash). Empty, or what went wrong.
std::string seal_entry(const std::string& dir, const std::string& object);

// Why the entry `dir` with shared object `object` may not be loaded: untrusted (trust_problem),
// no record, or the object's size or hash differ from the record. Empty when it may.
std::string entry_problem(const std::string& dir, const std::string& object);

// An exclusive lock on the file `path` (created 0600 if missing; a symbolic link or another
// user's file is refused), held until destroyed.
class cache_lock {
 public:
  explicit cache_lock(const std::string& path);
  ~cache_lock();
  cache_lock(const cache_lock&) = delete;
  cache_lock& operator=(const cache_lock&) = delete;
  const std::string& error() const { return error_; }  // non-empty: not locked, and why
  // Whether the lock could not be taken because the cache is read-only.
  bool read_only() const { return read_only_; }

 private:
  int fd_ = -1;
  bool read_only_ = false;
  std::string error_;
};

// A temporary directory for building an entry: `path`, created 0700 (a stale one of the same
// name removed first). Empty, or what went wrong.
std::string make_private_directory(const std::string& path);

// `elsim --cache-info`: where the cache is, its entries (name, size) and their total size.
std::string cache_info(const cache_directory& cache);

// `elsim --cache-clear`: removes every entry, lock and temporary directory; the number removed,
// or -1 with `error` set.
long clear_cache(const cache_directory& cache, std::string& error);

}  // namespace elsim
