#include "expression.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>

namespace elgen {
namespace {

bool is_identifier_char(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_';
}

// Removes GiNaC's location decorations ("GiNaC: parse error at line 0, column 0: ",
// the trailing "[function(file:line)]") so the message speaks of the expression only.
std::string clean_parser_message(const std::string& what) {
  std::string m = what;
  const auto bracket = m.find("\n[");
  if (bracket != std::string::npos) m = m.substr(0, bracket);
  const std::string marker = "column ";
  const auto col = m.find(marker);
  if (col != std::string::npos) {
    const auto colon = m.find(": ", col);
    if (colon != std::string::npos) m = m.substr(colon + 2);
  }
  while (!m.empty() && std::isspace(static_cast<unsigned char>(m.back()))) m.pop_back();
  return m;
}

}  // namespace

GiNaC::numeric exact_decimal(const std::string& text) {
  std::string s = text;
  bool negative = false;
  std::size_t i = 0;
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) {
    negative = s[i] == '-';
    ++i;
  }
  std::string digits;
  long exponent = 0;
  bool seen_point = false;
  for (; i < s.size(); ++i) {
    const char c = s[i];
    if (std::isdigit(static_cast<unsigned char>(c))) {
      digits += c;
      if (seen_point) --exponent;
    } else if (c == '.' && !seen_point) {
      seen_point = true;
    } else if (c == '_') {
      continue;  // TOML digit separators
    } else if (c == 'e' || c == 'E') {
      const std::string e = s.substr(i + 1);
      std::size_t at = e.size() > 0 && (e[0] == '+' || e[0] == '-') ? 1 : 0;
      if (e.size() - at > 6) throw expression_error("'" + text + "' is out of the range of double precision");
      exponent += std::stol(e);
      break;
    } else {
      throw expression_error("'" + text + "' is not a decimal number");
    }
  }
  if (digits.empty()) throw expression_error("'" + text + "' is not a decimal number");
  GiNaC::numeric value(digits.c_str());
  const GiNaC::numeric ten(10);
  // Beyond double precision's range (about 1e308, or a nonzero value below 1e-308) the
  // generated code could not hold the number.
  std::size_t leading = digits.find_first_not_of('0');
  if (leading != std::string::npos) {
    const long magnitude = static_cast<long>(digits.size() - leading) + exponent;  // value < 10^magnitude
    if (magnitude > 309 || magnitude < -307) throw expression_error("'" + text + "' is out of the range of double precision");
  }
  value *= GiNaC::pow(ten, GiNaC::numeric(exponent));
  return negative ? -value : value;
}

std::string exact_decimals(const std::string& text) {
  std::string out;
  std::size_t i = 0;
  while (i < text.size()) {
    const char c = text[i];
    const bool starts_number =
        (std::isdigit(static_cast<unsigned char>(c)) ||
         (c == '.' && i + 1 < text.size() && std::isdigit(static_cast<unsigned char>(text[i + 1])))) &&
        (i == 0 || !is_identifier_char(text[i - 1]));
    if (!starts_number) {
      out += c;
      ++i;
      continue;
    }
    std::size_t j = i;
    bool decimal = false;
    while (j < text.size() && std::isdigit(static_cast<unsigned char>(text[j]))) ++j;
    if (j < text.size() && text[j] == '.') {
      decimal = true;
      ++j;
      while (j < text.size() && std::isdigit(static_cast<unsigned char>(text[j]))) ++j;
    }
    if (j < text.size() && (text[j] == 'e' || text[j] == 'E')) {
      std::size_t k = j + 1;
      if (k < text.size() && (text[k] == '+' || text[k] == '-')) ++k;
      if (k < text.size() && std::isdigit(static_cast<unsigned char>(text[k]))) {
        decimal = true;
        j = k;
        while (j < text.size() && std::isdigit(static_cast<unsigned char>(text[j]))) ++j;
      }
    }
    const std::string literal = text.substr(i, j - i);
    if (decimal) {
      std::ostringstream s;
      s << "(" << exact_decimal(literal) << ")";
      out += s.str();
    } else {
      out += literal;
    }
    i = j;
  }
  return out;
}

void check_expression_text(const std::string& text) {
  // Nesting: GiNaC's recursive-descent parser (and ours for conditions) would run out of stack.
  int depth = 0, deepest = 0;
  for (char c : text) {
    if (c == '(' || c == '[' || c == '{') deepest = std::max(deepest, ++depth);
    if (c == ')' || c == ']' || c == '}') --depth;
  }
  if (deepest > max_nesting)
    throw expression_error("\"" + text.substr(0, 40) + "...\" is nested " + std::to_string(deepest) +
                           " levels deep; at most " + std::to_string(max_nesting) + " are read");
  for (std::size_t i = 0; i < text.size(); ++i) {
    // An empty call, f() or f( ): GiNaC's parser crashes on it (a GiNaC bug), so it never sees one.
    if (text[i] != '(') continue;
    std::size_t j = i + 1;
    while (j < text.size() && std::isspace(static_cast<unsigned char>(text[j]))) ++j;
    if (j < text.size() && text[j] == ')') {
      std::size_t k = i;
      while (k > 0 && std::isspace(static_cast<unsigned char>(text[k - 1]))) --k;
      std::size_t start = k;
      while (start > 0 && is_identifier_char(text[start - 1])) --start;
      const std::string name = text.substr(start, k - start);
      throw expression_error(name.empty() ? "\"" + text + "\" has empty parentheses '()'"
                                          : "\"" + text + "\": '" + name + "()' has no argument; a function needs one");
    }
  }
  // Integer powers: x^n is computed by repeated multiplication, and exponents are 32-bit.
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '^') continue;
    std::size_t j = i + 1;
    while (j < text.size() && (std::isspace(static_cast<unsigned char>(text[j])) || text[j] == '(' || text[j] == '-' ||
                               text[j] == '+'))
      ++j;
    std::size_t k = j;
    while (k < text.size() && std::isdigit(static_cast<unsigned char>(text[k]))) ++k;
    if (k > j && (k - j > 4 || std::stol(text.substr(j, k - j)) > max_power) &&
        !(k < text.size() && (text[k] == '.' || text[k] == 'e' || text[k] == 'E')))
      throw expression_error("\"" + text + "\": the power " + text.substr(j, std::min<std::size_t>(k - j, 30)) +
                             " is larger than " + std::to_string(max_power));
  }
}

GiNaC::ex parse_expression(const std::string& text, const GiNaC::symtab& table) {
  bool blank = true;
  for (char c : text) blank = blank && std::isspace(static_cast<unsigned char>(c));
  if (blank) throw expression_error("the expression is empty");
  check_expression_text(text);
  GiNaC::parser reader(table, /*strict=*/true);
  try {
    return reader(exact_decimals(text));
  } catch (const std::exception& e) {
    const std::string what = e.what();
    const std::string unknown = "symbol \"";
    const auto pos = what.find(unknown);
    if (what.find("not found") != std::string::npos && pos != std::string::npos) {
      const auto end = what.find('"', pos + unknown.size());
      throw expression_error("unknown symbol '" +
                             what.substr(pos + unknown.size(), end - pos - unknown.size()) +
                             "' in \"" + text + "\"");
    }
    throw expression_error("\"" + text + "\" does not parse: " + clean_parser_message(what));
  }
}

double to_double(const GiNaC::ex& value) {
  const GiNaC::ex v = GiNaC::evalf(value);
  if (!GiNaC::is_a<GiNaC::numeric>(v) || !GiNaC::ex_to<GiNaC::numeric>(v).is_real())
    throw expression_error("is not a real number");
  return GiNaC::ex_to<GiNaC::numeric>(v).to_double();
}

std::optional<double> evaluate(const GiNaC::ex& e, const symbol_values& values) {
  if (GiNaC::is_a<GiNaC::numeric>(e)) {
    const GiNaC::numeric& x = GiNaC::ex_to<GiNaC::numeric>(e);
    if (!x.is_real()) return std::nullopt;
    return x.to_double();
  }
  if (GiNaC::is_a<GiNaC::symbol>(e)) {
    const auto it = values.find(e);
    if (it == values.end()) return std::nullopt;
    return it->second;
  }
  if (GiNaC::is_a<GiNaC::constant>(e)) return GiNaC::ex_to<GiNaC::numeric>(GiNaC::evalf(e)).to_double();
  std::vector<double> ops;
  ops.reserve(e.nops());
  for (std::size_t i = 0; i < e.nops(); ++i) {
    const auto v = evaluate(e.op(i), values);
    if (!v) return std::nullopt;
    ops.push_back(*v);
  }
  double r = 0;
  if (GiNaC::is_a<GiNaC::add>(e)) {
    for (const double v : ops) r += v;
  } else if (GiNaC::is_a<GiNaC::mul>(e)) {
    r = 1;
    for (const double v : ops) r *= v;
  } else if (GiNaC::is_a<GiNaC::power>(e)) {
    r = std::pow(ops[0], ops[1]);
  } else if (GiNaC::is_a<GiNaC::function>(e)) {
    static const std::map<std::string, double (*)(double)> unary = {
        {"sin", [](double x) { return std::sin(x); }},   {"cos", [](double x) { return std::cos(x); }},
        {"tan", [](double x) { return std::tan(x); }},   {"exp", [](double x) { return std::exp(x); }},
        {"log", [](double x) { return std::log(x); }},   {"abs", [](double x) { return std::fabs(x); }},
        {"asin", [](double x) { return std::asin(x); }}, {"acos", [](double x) { return std::acos(x); }},
        {"atan", [](double x) { return std::atan(x); }}, {"sinh", [](double x) { return std::sinh(x); }},
        {"cosh", [](double x) { return std::cosh(x); }}, {"tanh", [](double x) { return std::tanh(x); }},
    };
    const std::string& name = GiNaC::ex_to<GiNaC::function>(e).get_name();
    const auto f = unary.find(name);
    if (f != unary.end() && ops.size() == 1) {
      r = f->second(ops[0]);
    } else if (name == "atan2" && ops.size() == 2) {
      r = std::atan2(ops[0], ops[1]);
    } else {
      return std::nullopt;
    }
  } else {
    return std::nullopt;
  }
  if (!std::isfinite(r)) return std::nullopt;
  return r;
}

}  // namespace elgen
