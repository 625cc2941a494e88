#pragma once
// Reading and writing whole files, every write checked: a full disk or an unwritable directory is
// an error with the file's name and the system's reason, never a silently short file.

#include <string>

#include "elgen/runtime/text.hpp"

namespace elgen {

// A file's bytes; empty when it cannot be read (for logs and optional files): the runtime's,
// which elsim shares.
using runtime::read_file;

// Writes `content` to `path`; throws std::runtime_error naming the file and the reason when any
// of it could not be written (the file is closed and checked, not only the stream).
void write_file(const std::string& path, const std::string& content);

// The same through a temporary file beside it, renamed into place, and only when the content
// differs: a build never sees a half-written file, and an unchanged one keeps its time.
void write_file_if_changed(const std::string& path, const std::string& content);

}  // namespace elgen
