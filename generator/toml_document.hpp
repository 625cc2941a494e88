#pragma once
// A model file's TOML, read once: the only part of elgen that includes toml11. The file is
// checked first for what would make toml11 misbehave (invalid UTF-8, which it reads past the end
// of its buffer on; nesting deeper than max_nesting, which would exhaust the stack), then parsed;
// a syntax error is a model_error naming the file and line. The values form a tree of
// toml_node, each with its line, the text it was written as, and a table's entries in the order
// of the file (toml11 keeps tables unordered; the order of coordinates is part of the model).

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace elgen {

class toml_node {
 public:
  toml_node() = default;
  toml_node(toml_node&&) noexcept = default;  // (a table's entries point into its items)
  toml_node& operator=(toml_node&&) noexcept = default;
  toml_node(const toml_node&) = delete;
  toml_node& operator=(const toml_node&) = delete;

  bool is_string() const { return kind_ == kind::string; }
  bool is_integer() const { return kind_ == kind::integer; }
  bool is_floating() const { return kind_ == kind::floating; }
  bool is_boolean() const { return kind_ == kind::boolean; }
  bool is_array() const { return kind_ == kind::array; }
  bool is_table() const { return kind_ == kind::table; }

  const std::string& as_string() const { return string_; }
  long long as_integer() const { return integer_; }
  double as_floating() const { return floating_; }
  bool as_boolean() const { return boolean_; }
  const std::vector<toml_node>& as_array() const { return items_; }
  // A table's entries in the order of the file.
  const std::vector<std::pair<std::string, const toml_node*>>& as_table() const { return entries_; }
  bool contains(const std::string& key) const;
  const toml_node& at(const std::string& key) const;  // throws std::out_of_range when absent

  int line() const { return line_; }
  // As written in the file ("1e400"), without TOML's digit separators; empty when not known.
  const std::string& literal() const { return literal_; }
  // TOML's name of the value's type: "string", "integer", "floating", "boolean", "array",
  // "table", "local_datetime", ...
  const std::string& type_name() const { return type_name_; }
  // The value as toml11 writes it (arrays and tables over several lines).
  std::string text() const;

 private:
  friend class toml_builder;
  enum class kind { string, integer, floating, boolean, array, table, other };
  kind kind_ = kind::other;
  std::string string_;
  long long integer_ = 0;
  double floating_ = 0;
  bool boolean_ = false;
  std::vector<toml_node> items_;                                   // an array's, or a table's values (in file order)
  std::vector<std::pair<std::string, const toml_node*>> entries_;  // a table's keys, into items_
  int line_ = 0;
  std::string literal_, type_name_;
  const void* value_ = nullptr;  // the toml11 value (kept by the document), for text()
};

class toml_document {
 public:
  // Reads `text` (the file `file`, for messages); throws model_error.
  toml_document(const std::string& text, const std::string& file);
  ~toml_document();
  toml_document(const toml_document&) = delete;
  toml_document& operator=(const toml_document&) = delete;
  const toml_node& root() const { return root_; }

 private:
  struct parsed;
  std::unique_ptr<parsed> parsed_;
  toml_node root_;
};

// The reader's vocabulary for nodes.
inline int line_of(const toml_node& v) { return v.line(); }
inline const std::vector<std::pair<std::string, const toml_node*>>& in_file_order(const toml_node& table) {
  return table.as_table();
}
inline const std::string& literal_text(const toml_node& v) { return v.literal(); }
inline const std::string& type_name(const toml_node& v) { return v.type_name(); }

}  // namespace elgen
