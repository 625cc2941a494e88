#include "toml_document.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <toml.hpp>
#include <tuple>

#include "expression.hpp"
#include "model_error.hpp"

namespace elgen {
namespace {

// TOML files are UTF-8, and toml11 reads past the end of its buffer on a malformed sequence
// inside a string (found by fuzzing: the three bytes ' 0xC6 '), so none reaches it.
void check_utf8(const std::string& text, const std::string& file) {
  int line = 1;
  for (std::size_t i = 0; i < text.size();) {
    const auto byte = static_cast<unsigned char>(text[i]);
    if (byte == '\n') ++line;
    std::size_t length = byte < 0x80           ? 1
                         : (byte >> 5) == 0x6  ? 2
                         : (byte >> 4) == 0xe  ? 3
                         : (byte >> 3) == 0x1e ? 4
                                               : 0;
    bool valid = length > 0 && i + length <= text.size();
    std::uint32_t code = length == 1 ? byte : length == 2 ? byte & 0x1f : length == 3 ? byte & 0x0f : byte & 0x07;
    for (std::size_t k = 1; valid && k < length; ++k) {
      const auto next = static_cast<unsigned char>(text[i + k]);
      valid = (next >> 6) == 0x2;
      code = (code << 6) | (next & 0x3f);
    }
    // No overlong forms, surrogates or code points beyond U+10FFFF.
    static const std::uint32_t smallest[] = {0, 0, 0x80, 0x800, 0x10000};
    valid = valid && code >= smallest[length] && !(code >= 0xd800 && code <= 0xdfff) && code <= 0x10ffff;
    if (!valid) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02X", byte);
      throw model_error(file, line, "model file",
                        std::string("is not valid UTF-8 (byte ") + hex + "); TOML files are UTF-8");
    }
    i += length;
  }
}

// toml11 parses arrays and inline tables recursively: a file nested deeper than max_nesting
// would exhaust the stack, so it is refused before parsing (brackets in strings and comments
// do not count).
void check_nesting(const std::string& text, const std::string& file) {
  int depth = 0, line = 1;
  char quote = 0;
  bool comment = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      comment = false;
      if (quote == '"' || quote == '\'') quote = 0;  // basic strings end at the line (multi-line: rare here)
      continue;
    }
    if (comment) continue;
    if (quote) {
      if (c == '\\' && quote == '"')
        ++i;
      else if (c == quote)
        quote = 0;
      continue;
    }
    if (c == '#')
      comment = true;
    else if (c == '"' || c == '\'')
      quote = c;
    else if (c == '[' || c == '{') {
      if (++depth > max_nesting)
        throw model_error(file, line, "TOML",
                          "arrays or inline tables nested more than " + std::to_string(max_nesting) + " levels deep");
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
}

// The first line of a toml11 message, without its decoration.
std::string first_line_of(const std::string& what) {
  std::string s = what;
  const auto nl = s.find('\n');
  if (nl != std::string::npos) s = s.substr(0, nl);
  // toml11 prefixes "[error] " and the name of its function ("toml::parse_table: ").
  const std::string prefix = "[error] ";
  if (s.rfind(prefix, 0) == 0) s = s.substr(prefix.size());
  if (s.rfind("toml::", 0) == 0) {
    const auto colon = s.find(": ");
    if (colon != std::string::npos) s = s.substr(colon + 2);
  }
  // "value ("l") already exists." is a key written twice.
  const std::string twice = "value (\"";
  if (s.rfind(twice, 0) == 0 && s.find("already exists") != std::string::npos) {
    const auto end = s.find('"', twice.size());
    s = "the key '" + s.substr(twice.size(), end - twice.size()) + "' is defined twice";
  }
  return s;
}

// Where a value starts in its file. toml11 counts the newlines before a value every time its
// location is asked for (linear in the offset), which made reading a file with thousands of
// entries quadratic; this keeps one index of the newlines of the file being read.
struct value_position {
  std::size_t offset = 0;
  int line = 0;
};

value_position position_of(const toml::value& v) {
  thread_local std::shared_ptr<const std::vector<char>> source;  // held: its address stays ours
  thread_local std::vector<std::size_t> newlines;
  const auto* reg = dynamic_cast<const toml::detail::region*>(toml::detail::get_region(v));
  if (!reg || !reg->source()) {
    const auto loc = v.location();
    return {static_cast<std::size_t>(loc.line()) << 20 | loc.column(), static_cast<int>(loc.line())};
  }
  if (reg->source() != source) {
    source = reg->source();
    newlines.clear();
    for (std::size_t i = 0; i < source->size(); ++i)
      if ((*source)[i] == '\n') newlines.push_back(i);
  }
  const auto offset = static_cast<std::size_t>(reg->first() - source->cbegin());
  const auto before = std::lower_bound(newlines.begin(), newlines.end(), offset) - newlines.begin();
  return {offset, static_cast<int>(before) + 1};
}

// A value as written in the file ("1e400"), without TOML's digit separators; empty when toml11
// keeps no source for it.
std::string literal_of(const toml::value& v) {
  const auto* reg = toml::detail::get_region(v);
  if (!reg) return "";
  std::string out;
  for (char c : reg->str())
    if (c != '_') out += c;
  return out;
}

}  // namespace

// Builds the node tree of a toml11 value (the document keeps the value alive).
class toml_builder {
 public:
  static toml_node build(const toml::value& v) {
    toml_node n;
    n.value_ = &v;
    const value_position at = position_of(v);
    n.line_ = at.line;
    n.literal_ = literal_of(v);
    std::ostringstream type;
    type << v.type();
    n.type_name_ = type.str();
    if (v.is_string())
      n.kind_ = toml_node::kind::string, n.string_ = v.as_string().str;
    else if (v.is_integer())
      n.kind_ = toml_node::kind::integer, n.integer_ = v.as_integer();
    else if (v.is_floating())
      n.kind_ = toml_node::kind::floating, n.floating_ = v.as_floating();
    else if (v.is_boolean())
      n.kind_ = toml_node::kind::boolean, n.boolean_ = v.as_boolean();
    else if (v.is_array())
      n.kind_ = toml_node::kind::array, build_array(v, n);
    else if (v.is_table())
      n.kind_ = toml_node::kind::table, build_table(v, n);
    return n;
  }

 private:
  static void build_array(const toml::value& v, toml_node& n) {
    n.items_.reserve(v.as_array().size());
    for (const toml::value& item : v.as_array()) n.items_.push_back(build(item));
  }

  // The entries in the order they are written in the file (then by key, for values without one).
  static void build_table(const toml::value& v, toml_node& n) {
    std::vector<std::tuple<std::size_t, std::string, const toml::value*>> entries;
    for (const auto& [key, value] : v.as_table()) entries.emplace_back(position_of(value).offset, key, &value);
    std::sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) {
      if (std::get<0>(a) != std::get<0>(b)) return std::get<0>(a) < std::get<0>(b);
      return std::get<1>(a) < std::get<1>(b);
    });
    n.items_.reserve(entries.size());
    for (const auto& entry : entries) n.items_.push_back(build(*std::get<2>(entry)));
    for (std::size_t i = 0; i < entries.size(); ++i) n.entries_.emplace_back(std::get<1>(entries[i]), &n.items_[i]);
  }
};

bool toml_node::contains(const std::string& key) const {
  return std::any_of(entries_.begin(), entries_.end(), [&](const auto& e) { return e.first == key; });
}

const toml_node& toml_node::at(const std::string& key) const {
  for (const auto& [name, node] : entries_)
    if (name == key) return *node;
  throw std::out_of_range("no key '" + key + "'");
}

std::string toml_node::text() const {
  if (!value_) return "";
  std::ostringstream s;
  s << *static_cast<const toml::value*>(value_);
  return s.str();
}

struct toml_document::parsed {
  toml::value root;
};

toml_document::toml_document(const std::string& text, const std::string& file) : parsed_(new parsed) {
  check_utf8(text, file);
  check_nesting(text, file);
  try {
    std::istringstream in(text);
    parsed_->root = toml::parse(in, file);
  } catch (const toml::syntax_error& e) {
    throw model_error(file, static_cast<int>(e.location().line()), "TOML syntax error", first_line_of(e.what()));
  } catch (const toml::exception& e) {
    throw model_error(file, static_cast<int>(e.location().line()), "TOML error", first_line_of(e.what()));
  }
  root_ = toml_builder::build(parsed_->root);
}

toml_document::~toml_document() = default;

}  // namespace elgen
