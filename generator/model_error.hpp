#pragma once
// Errors in a model file: each names the file, the line, the item and the rule it breaks,
// formatted as `models/x.toml:14: event 'lean_back': 'set' names 'psi', which is not a control`.

#include <stdexcept>
#include <string>

namespace elgen {

class model_error : public std::runtime_error {
 public:
  model_error(std::string file, int line, std::string item, std::string rule)
      : std::runtime_error(format(file, line, item, rule)),
        file_(std::move(file)),
        line_(line),
        item_(std::move(item)),
        rule_(std::move(rule)) {}

  const std::string& file() const { return file_; }
  int line() const { return line_; }  // 1-based; 0 when no line applies
  const std::string& item() const { return item_; }
  const std::string& rule() const { return rule_; }

 private:
  static std::string format(const std::string& file, int line, const std::string& item, const std::string& rule) {
    std::string s = file;
    if (line > 0) s += ":" + std::to_string(line);
    s += ": ";
    if (!item.empty()) s += item + ": ";
    return s + rule;
  }
  std::string file_;
  int line_;
  std::string item_;
  std::string rule_;
};

}  // namespace elgen
