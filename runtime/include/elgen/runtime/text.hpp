#pragma once
// Small text utilities the generator, the runtime's programs and the loader share, each written
// once: the model hash (the generated headers' model_hash, elsim's cache keys), reading a file
// whole, and quoting a word for sh (for messages and the commands the worksheets run).

#include <cstdint>
#include <cstdio>
#include <string>

namespace elgen::runtime {

// The offset basis of elgen's hash: FNV-1a's 64-bit prime with the basis 1469598103934665603, a
// digit short of the standard's 14695981039346656037 (the first generated headers had it so; it
// is kept, so that every model_hash stays what it was). The hash only tells files apart.
inline constexpr std::uint64_t hash_basis = 1469598103934665603ULL;

// FNV-1a 64 (with hash_basis) of `size` bytes, continuing from `h`.
inline std::uint64_t fnv1a(const char* data, std::size_t size, std::uint64_t h = hash_basis) {
  for (std::size_t i = 0; i < size; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 0x100000001b3ULL;
  }
  return h;
}

// As 16 hex digits.
inline std::string hex64(std::uint64_t h) {
  char buffer[17];
  std::snprintf(buffer, sizeof buffer, "%016llx", static_cast<unsigned long long>(h));
  return buffer;
}

// The hash of a model file's bytes (model_hash in every generated header; elsim --list).
inline std::string model_hash(const std::string& bytes) { return hex64(fnv1a(bytes.data(), bytes.size())); }

// A file's bytes; empty when it cannot be read.
inline std::string read_file(const std::string& path) {
  std::string out;
  if (std::FILE* f = std::fopen(path.c_str(), "rb")) {
    char buffer[65536];
    for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, f)) > 0;) out.append(buffer, n);
    std::fclose(f);
  }
  return out;
}

// A word for sh: in single quotes, a quote written '\''.
inline std::string shell_quote(const std::string& word) {
  std::string out = "'";
  for (char c : word) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace elgen::runtime
