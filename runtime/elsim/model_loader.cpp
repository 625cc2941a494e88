#include "model_loader.hpp"

#include <algorithm>

#include <dlfcn.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

namespace fs = std::filesystem;

namespace elsim {
namespace {

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// Runs a shell command; its standard output and error go to `log`.
int run_logged(const std::string& command, const fs::path& log) {
  const int status = std::system((command + " > " + quote(log.string()) + " 2>&1").c_str());
  return status == -1 ? -1 : WEXITSTATUS(status);
}

std::string cache_root(const loader_settings& s) {
  if (!s.cache_dir.empty()) return s.cache_dir;
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) return std::string(xdg) + "/elgen";
  if (const char* home = std::getenv("HOME"); home && *home) return std::string(home) + "/.cache/elgen";
  return (fs::temp_directory_path() / "elgen-cache").string();
}

// What identifies the elgen program: its path, size and modification time (a rebuilt elgen
// generates anew).
std::string program_identity(const std::string& program) {
  struct stat st {};
  if (stat(program.c_str(), &st) != 0) return program;
  return program + ":" + std::to_string(st.st_size) + ":" + std::to_string(st.st_mtim.tv_sec) + "." +
         std::to_string(st.st_mtim.tv_nsec);
}

// The runtime headers a model is compiled against (elgen/runtime/*.hpp and elsim_model.hpp in the
// -I directories of the flags), by size and modification time: a cached model built against
// other headers (another layout of run_request) must not be loaded.
std::string runtime_headers_identity(const std::string& flags) {
  std::string out;
  std::istringstream words(flags);
  for (std::string w; words >> w;) {
    if (w.rfind("-I", 0) != 0 || w.size() <= 2) continue;
    const fs::path dir = w.substr(2);
    std::error_code ec;
    std::vector<std::string> files;
    if (fs::is_directory(dir / "elgen" / "runtime", ec))
      for (const auto& e : fs::directory_iterator(dir / "elgen" / "runtime", ec)) files.push_back(e.path().string());
    if (fs::exists(dir / "elsim_model.hpp", ec)) files.push_back((dir / "elsim_model.hpp").string());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) out += program_identity(f) + "\n";
  }
  return out;
}

// What a cache entry holds. A table: the model's functions and facts (erased_model), run by the
// runtime compiled into this program, so that only the model's own functions are compiled. A
// compiled entry: the runtime instantiated for the model's sizes (with the linearization, or for a
// model larger than the table's runtime holds).
enum class entry_kind { table, compiled };

using entry_function = const model_entry* (*)();
using table_function = const elgen::runtime::erased_model* (*)();

// The entry of a loaded library; `too_large`: a table the runtime cannot hold (no error).
const model_entry* open_entry(const fs::path& library, entry_kind kind, std::string& error, bool& too_large) {
  void* handle = dlopen(library.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* e = dlerror();
    error = e ? e : "dlopen failed";
    return nullptr;
  }
  const char* symbol = kind == entry_kind::table ? "elsim_model_table" : "elsim_model_entry";
  void* f = dlsym(handle, symbol);
  if (!f) {
    error = std::string("no ") + symbol + " in " + library.string();
    dlclose(handle);
    return nullptr;
  }
  // The library stays loaded for the rest of the program (its table and code are used until then).
  if (kind == entry_kind::compiled) return reinterpret_cast<entry_function>(f)();
  const elgen::runtime::erased_model* table = reinterpret_cast<table_function>(f)();
  if (!elgen::runtime::same_erased_layout(*table)) {
    error = "the table in " + library.string() + " was compiled against other runtime headers";
    dlclose(handle);
    return nullptr;  // rebuilt
  }
  if (!elgen::runtime::fits_erased_runtime(*table)) {
    too_large = true;
    dlclose(handle);
    return nullptr;
  }
  static std::deque<model_entry> entries;  // one per table loaded, for the rest of the program
  entries.push_back(make_erased_entry(table));
  return &entries.back();
}

// Where a model comes from: a file, or the bytes of standard input (path empty).
struct model_source {
  std::string bytes, display, key_stem, path;
};

// The precompiled runtime, where it was built (GCC reads PATH.gch for -include PATH, and parses
// PATH itself when the .gch does not fit the flags). With it GCC warns, wrongly, about Eigen's
// packet types (-Wignored-attributes, which Eigen's own headers switch off).
bool has_precompiled_header(const loader_settings& s) {
  std::error_code ec;
  return !s.pch.empty() && fs::exists(s.pch + ".gch", ec);
}

std::string precompiled_header_flags(const loader_settings& s) {
  return has_precompiled_header(s) ? " -Wno-ignored-attributes -include " + quote(s.pch) : "";
}

// The stem of the one header elgen generated into `dir` (the model's name).
std::string generated_stem(const fs::path& dir) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec))
    if (entry.path().extension() == ".hpp") return entry.path().stem().string();
  return {};
}

// The translation unit of an entry of the model `stem`.
std::string entry_source(const std::string& stem, entry_kind kind, const loader_settings& s) {
  std::ostringstream out;
  if (kind == entry_kind::table) {
    out << "// elsim's table of the model " << stem << " (generated by elsim)\n"
        << "#include \"elgen/runtime/erased_model.hpp\"\n#include \"" << stem << ".hpp\"\n"
        << "extern \"C\" const elgen::runtime::erased_model* elsim_model_table() {\n"
        << "  static const elgen::runtime::erased_model table = elgen::runtime::erase_model<elgen::models::" << stem
        << ">();\n  return &table;\n}\n";
    return out.str();
  }
  out << "// elsim's entry into the model " << stem << " (generated by elsim)\n#include \"elsim_model.hpp\"\n#include \""
      << stem << ".hpp\"\nextern \"C\" const elsim::model_entry* elsim_model_entry() {\n"
      << "  using model = elgen::models::" << stem << ";\n"
      << "  static const elsim::model_entry entry = elsim::make_entry<model, model::has_linearization, elsim::pairs::"
      << elgen::runtime::method_name(s.integration) << ">();\n"
      << "  return &entry;\n}\n";
  return out.str();
}

// Generates and compiles the model into `dir` (a fresh directory).
std::string build_entry(const model_source& source, const fs::path& dir, const loader_settings& s, entry_kind kind) {
  const fs::path log = dir / "build.log";
  std::string input = quote(source.path);
  if (source.path.empty()) {  // elgen reads standard input; the name need not be a file's stem
    const fs::path copy = dir / "standard_input.toml";
    std::ofstream(copy, std::ios::binary) << source.bytes;
    input = "- < " + quote(copy.string());
  }
  const bool linearization = kind == entry_kind::compiled && s.linearization;
  const std::string generate = quote(s.elgen) + " generate " + input + " --output-dir " + quote(dir.string()) +
                               (linearization ? " --linearization" : "");
  if (run_logged(generate, log) != 0)
    return "elgen could not generate the model (" + generate + "):\n" + read_bytes(log.string());
  const std::string stem = generated_stem(dir);
  if (stem.empty()) return "elgen generated no header (" + generate + ")";
  // One translation unit: split by integration pair and compiled side by side it took longer on
  // two cores (each unit parses and instantiates the runtime again).
  std::ofstream(dir / "entry.cpp") << entry_source(stem, kind, s);
  // A table includes no runtime: the precompiled one would only cost its loading.
  const bool pch = kind == entry_kind::compiled && has_precompiled_header(s);
  // -Bsymbolic: the library's own definitions win over the program's. A model compiled at run
  // time may share its name (and so the names of its template instantiations) with a built-in
  // model exported by the program; without it the built-in code would run for the new file.
  const auto command = [&](const std::string& pch_flags) {
    return quote(s.compiler) + " " + s.flags + pch_flags + " -shared -Wl,-Bsymbolic -I" + quote(dir.string()) + " " +
           quote((dir / "entry.cpp").string()) + " -o " + quote((dir / "model.so").string());
  };
  std::string compile = command(pch ? precompiled_header_flags(s) : "");
  if (run_logged(compile, log) == 0) return {};
  // A precompiled runtime GCC cannot read (truncated, made by another compiler) is a fatal error
  // for it: compiled again without.
  if (pch) {
    compile = command("");
    if (run_logged(compile, log) == 0) return {};
  }
  return "the model's shared object did not compile (this should not happen; please report it).\n"
         "command: " + compile + "\n" + read_bytes(log.string());
}

// What distinguishes the kinds of entry in the cache key: a table runs with either pair and needs
// no precompiled runtime; a compiled entry has one pair, perhaps the linearization, and was
// compiled against the precompiled runtime.
std::string entry_key(const loader_settings& s, entry_kind kind) {
  if (kind == entry_kind::table) return "\ntable";
  return std::string("\ncompiled") + (s.linearization ? "\nlinearization" : "") +
         (has_precompiled_header(s) ? "\n" + program_identity(s.pch + ".gch") : "") + "\n" +
         elgen::runtime::method_name(s.integration);
}

}  // namespace

std::string fnv1a_hex(const std::string& text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  char buffer[17];
  std::snprintf(buffer, sizeof buffer, "%016llx", static_cast<unsigned long long>(h));
  return buffer;
}

bool names_a_file(const std::string& argument) {
  const bool toml = argument.size() > 5 && argument.compare(argument.size() - 5, 5, ".toml") == 0;
  return toml || argument.find('/') != std::string::npos;
}

loader_settings default_loader_settings() {
  loader_settings s;
#ifdef ELSIM_ELGEN
  s.elgen = ELSIM_ELGEN;
#endif
#ifdef ELSIM_CXX
  s.compiler = ELSIM_CXX;
#endif
#ifdef ELSIM_FLAGS
  s.flags = ELSIM_FLAGS;
#endif
#ifdef ELSIM_VERSION
  s.version = ELSIM_VERSION;
#endif
#ifdef ELSIM_PCH
  s.pch = ELSIM_PCH;
#endif
  if (const char* e = std::getenv("ELGEN"); e && *e) s.elgen = e;
  if (const char* c = std::getenv("ELGEN_CXX"); c && *c) s.compiler = c;
  if (const char* h = std::getenv("ELGEN_PCH")) s.pch = h;  // empty: none
  if (s.compiler.empty()) s.compiler = "c++";
  return s;
}

static loaded_model load_entry(const model_source& source, const loader_settings& s, entry_kind kind, bool& too_large) {
  loaded_model out;
  std::error_code ec;
  if (s.elgen.empty()) {
    out.error = "this simulator does not know where elgen is (set ELGEN to the elgen program)";
    return out;
  }
  const std::string key = source.key_stem + "-" +
                          fnv1a_hex(source.bytes + "\n" + s.version + "\n" + program_identity(s.elgen) + "\n" +
                                    program_identity(s.compiler) + "\n" + s.flags + "\n" +
                                    runtime_headers_identity(s.flags) + entry_key(s, kind));
  const fs::path root = cache_root(s), entry_dir = root / key, library = entry_dir / "model.so";
  fs::create_directories(root, ec);
  if (ec) {
    out.error = "cannot create the cache directory " + root.string() + ": " + ec.message();
    return out;
  }
  // One compile per key at a time; the others wait here and then load what it built.
  const fs::path lock_path = root / (key + ".lock");
  const int lock = open(lock_path.c_str(), O_CREAT | O_RDWR, 0644);
  if (lock < 0 || flock(lock, LOCK_EX) != 0) {
    out.error = "cannot lock " + lock_path.string();
    if (lock >= 0) close(lock);
    return out;
  }
  out.library = library.string();
  if (fs::exists(library, ec)) {
    out.entry = open_entry(library, kind, out.error, too_large);
    if (!out.entry && !too_large) fs::remove_all(entry_dir, ec);  // a broken entry: rebuilt below
  }
  if (!out.entry && !too_large) {
    const fs::path tmp = root / (key + ".tmp-" + std::to_string(getpid()));
    fs::remove_all(tmp, ec);
    fs::create_directories(tmp, ec);
    std::fprintf(stderr, "elsim: compiling %s (first run of this model file; cached in %s)\n", source.display.c_str(),
                 entry_dir.c_str());
    out.error = build_entry(source, tmp, s, kind);
    if (out.error.empty()) {
      fs::rename(tmp, entry_dir, ec);
      if (ec) out.error = "cannot move the compiled model into the cache: " + ec.message();
    }
    if (out.error.empty()) {
      out.entry = open_entry(library, kind, out.error, too_large);
      out.compiled = out.entry != nullptr || too_large;
    } else {
      fs::remove_all(tmp, ec);
    }
  }
  flock(lock, LOCK_UN);
  close(lock);
  return out;
}

// A table when the run needs no linearization, is not asked to specialize and the model fits the
// runtime compiled into this program; else a compiled entry.
static loaded_model load_model(const model_source& source, const loader_settings& s) {
  bool too_large = false, table_compiled = false;
  if (!s.linearization && !s.specialize) {
    loaded_model out = load_entry(source, s, entry_kind::table, too_large);
    if (!too_large) return out;
    table_compiled = out.compiled;
  }
  bool unused = false;
  loaded_model out = load_entry(source, s, entry_kind::compiled, unused);
  out.compiled = out.compiled || table_compiled;
  return out;
}

loaded_model load_model_file(const std::string& path, const loader_settings& s) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    loaded_model out;
    out.error = "'" + path + "' is not a model file (no such file)";
    return out;
  }
  return load_model({read_bytes(path), path, fs::path(path).stem().string(), path}, s);
}

loaded_model load_model_text(const std::string& bytes, const loader_settings& s) {
  return load_model({bytes, "the model on standard input", "stdin", ""}, s);
}

}  // namespace elsim
