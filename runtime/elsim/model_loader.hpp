#pragma once
// Any model file runs: `elsim PATH.toml ...` generates the model's header with elgen, compiles
// it with the compiler elsim was built with into a shared object against the same runtime
// headers, caches it and loads it; the run is then exactly that of a built-in model (the same
// generated code, the same runtime computation, the same output).
//
// What is compiled: for a plain run, only the model's functions and facts, as a table
// (elgen::runtime::erased_model), which the runtime compiled into the program once runs (a
// fraction of a second to compile); with the linearization (--sensitivity, --periodic-orbit),
// with --specialize, or for a model larger than that runtime holds, the runtime instantiated for
// the model's sizes (seconds; one entry per integration pair).
//
// The cache (model_cache.hpp: private to the user, every entry checked before it is loaded): one
// directory per key, the key a 64-bit FNV-1a of the model file's bytes, elgen's version and the
// identity of the elgen program, the compiler and the flags. elgen generates from exactly those
// bytes (on its standard input, never by reading the path again). An entry is built in a
// temporary directory and renamed into place only when complete, under an exclusive lock per
// key: concurrent first runs compile once, an interrupted compile leaves no entry, and an entry
// that does not load or check is rebuilt. The programs run (elgen, the compiler) get their
// arguments as a vector: no shell reads a path.
//
// Where elgen and the headers are: built in, as the build made them; an elsim that is not where
// it was built (installed with cmake --install, then perhaps moved) finds them beside itself in
// the installed layout (bin/elgen, include/, share/elgen/elsim/) and does not use the build tree.

#include <string>

#include "elsim_model.hpp"
#include "model_cache.hpp"

namespace elsim {

struct loader_settings {
  std::string elgen;      // the elgen program (ELGEN overrides)
  std::string compiler;   // the C++ compiler (ELGEN_CXX overrides)
  std::string flags;      // compile flags, include directories among them
  std::string pch;        // a header precompiled with those flags (PATH.gch beside it), or empty
  std::string version;    // elgen's version
  std::string cache_dir;  // empty: the user's cache (model_cache.hpp)
  std::string layout;     // "build" or "installed at <prefix>": where the above were found
  // With --sensitivity and --periodic-orbit (a cache entry of its own): the linearization's code
  // takes about as long to compile as the rest, so plain runs go without it.
  bool linearization = false;
  // With --continue (and the linearization): branches of orbits, compiled only when asked (about
  // 2 s more per entry; an entry of its own).
  bool continuation = false;
  // With --sensitivity-to (and the linearization): the parameters' derivatives, compiled only when
  // asked (about 2 s more per entry; an entry of its own).
  bool parameter_sensitivity = false;
  // The runtime compiled for the model's sizes (as with the linearization) rather than its table
  // run on the program's shared runtime (elsim --specialize).
  bool specialize = false;
  // --slack follow: the model compiled with its relaxed twin (elgen generate --relaxed) and the
  // follower between them (a compiled entry of its own).
  bool slack_follow = false;
  // The integration pair a compiled entry has (a cache entry per pair; a table runs either).
  elgen::runtime::method integration = elgen::runtime::method::dop853;
};

// Settings baked in at build time, with the environment's overrides.
loader_settings default_loader_settings();

struct loaded_model {
  const model_entry* entry = nullptr;
  bool compiled = false;  // this call compiled it (else it came from the cache)
  std::string library;    // the shared object's path
  std::string error;      // when entry is null: what went wrong (with the command used)
};

// Whether `argument` names a model file rather than a built-in model.
bool names_a_file(const std::string& argument);

loaded_model load_model_file(const std::string& path, const loader_settings& settings);

// The same for the bytes of the model file at `path`, read before (a program that loads several
// entries of one file, all from the same bytes): named, hashed and cached as that file's.
loaded_model load_model_bytes(const std::string& bytes, const std::string& path, const loader_settings& settings);

// What a cached entry's runtime headers are: every file under elgen/runtime/ (and elsim_model.hpp)
// in the -I directories of `flags`, by path, size and modification time (part of the entry's key).
std::string runtime_headers_identity(const std::string& flags);

// `elsim --cache-info`: the cache and the programs and flags models are compiled with.
std::string loader_info(const loader_settings& settings);

// The same for a model file's bytes read from standard input (`elsim -`); its name need not be
// a file's stem.
loaded_model load_model_text(const std::string& bytes, const loader_settings& settings);

}  // namespace elsim
