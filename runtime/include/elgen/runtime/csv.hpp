#pragma once
// CSV output: numbers in the shortest form that reads back exactly (std::to_chars).

#include <cstdio>
#include <string>
#include <vector>

namespace elgen::runtime {

class csv_writer {
 public:
  // Opens `path` ("-" for standard output); throws std::runtime_error when it cannot.
  explicit csv_writer(const std::string& path);
  ~csv_writer();
  csv_writer(csv_writer&& other) noexcept : file_(other.file_), owned_(other.owned_), path_(other.path_) {
    other.file_ = nullptr;
  }
  csv_writer(const csv_writer&) = delete;
  csv_writer& operator=(const csv_writer&) = delete;

  void header(const std::vector<std::string>& columns);
  void row(const double* values, std::size_t n);
  // The numbers, then text cells (words of the program's own, or names: no quoting).
  void row(const double* values, std::size_t n, const std::vector<std::string>& text);
  // index,time,label,energy_before,energy_after,values...,zeno_impacts,zeno_remainder (the last
  // two empty unless `zeno`).
  void event_row(std::size_t index, double time, const std::string& label, double energy_before, double energy_after,
                 const std::vector<double>& values, bool zeno = false, std::size_t zeno_impacts = 0,
                 double zeno_remainder = 0);
  // Flushes; throws std::runtime_error when anything written so far failed (a full disk,
  // /dev/full): a run never reports success for output that was not written.
  void flush();

 private:
  std::FILE* file_ = nullptr;
  bool owned_ = false;
  std::string path_;
};

}  // namespace elgen::runtime
