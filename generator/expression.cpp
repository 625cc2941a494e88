#include "expression.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

namespace elgen {
namespace {

bool is_identifier_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_'; }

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
    if (magnitude > 309 || magnitude < -307)
      throw expression_error("'" + text + "' is out of the range of double precision");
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

int expression_depth(const std::string& text) {
  // One entry per open parenthesis: the signs read inside it so far. A sign where an operand is
  // expected (at the start, after an operator, '(' or ',') is unary: GiNaC parses it as the sign
  // of everything up to the closing parenthesis, one recursion deeper.
  std::vector<int> signs = {0};
  int depth = 0, deepest = 0;
  bool operand_expected = true;
  for (char c : text) {
    if (std::isspace(static_cast<unsigned char>(c))) continue;
    if (c == '(' || c == '[' || c == '{') {
      signs.push_back(0);
      ++depth;
      operand_expected = true;
    } else if (c == ')' || c == ']' || c == '}') {
      if (signs.size() > 1) {
        depth -= 1 + signs.back();
        signs.pop_back();
      }
      operand_expected = false;
    } else if (c == ',') {  // the signs of an argument end with it
      depth -= signs.back();
      signs.back() = 0;
      operand_expected = true;
    } else if ((c == '+' || c == '-') && operand_expected) {
      ++signs.back();
      ++depth;
    } else {
      operand_expected = std::string("+-*/^,=<>!&|").find(c) != std::string::npos;
    }
    deepest = std::max(deepest, depth);
  }
  return deepest;
}

void check_expression_text(const std::string& text) {
  // Nesting: GiNaC's recursive-descent parser (and ours for conditions) would run out of stack.
  if (const int deepest = expression_depth(text); deepest > max_nesting)
    throw expression_error("\"" + text.substr(0, 40) + "...\" is nested " + std::to_string(deepest) +
                           " levels deep; at most " + std::to_string(max_nesting) +
                           " are read (each parenthesis and each sign of an operand, as in -x, is a level)");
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
    while (j < text.size() &&
           (std::isspace(static_cast<unsigned char>(text[j])) || text[j] == '(' || text[j] == '-' || text[j] == '+'))
      ++j;
    std::size_t k = j;
    while (k < text.size() && std::isdigit(static_cast<unsigned char>(text[k]))) ++k;
    if (k > j && (k - j > 4 || std::stol(text.substr(j, k - j)) > max_power) &&
        !(k < text.size() && (text[k] == '.' || text[k] == 'e' || text[k] == 'E')))
      throw expression_error("\"" + text + "\": the power " + text.substr(j, std::min<std::size_t>(k - j, 30)) +
                             " is larger than " + std::to_string(max_power));
  }
}

const std::vector<std::string>& supported_functions() {
  static const std::vector<std::string> names = {"sin",  "cos",   "tan",   "exp",   "log",  "sqrt",
                                                 "asin", "acos",  "atan",  "atan2", "sinh", "cosh",
                                                 "tanh", "asinh", "acosh", "atanh", "abs"};
  return names;
}

namespace {

// What people write from other languages, and what it is here.
std::string spelled_elsewhere(const std::string& name) {
  static const std::map<std::string, std::string> usual = {
      {"pi", "Pi"},       {"PI", "Pi"},    {"M_PI", "Pi"}, {"ln", "log"},   {"arcsin", "asin"}, {"arccos", "acos"},
      {"arctan", "atan"}, {"fabs", "abs"}, {"Abs", "abs"}, {"e", "exp(1)"}, {"E", "exp(1)"}};
  const auto it = usual.find(name);
  return it == usual.end() ? "" : it->second;
}

std::string did_you_mean(const std::string& name, std::vector<std::string> candidates) {
  std::string nearest = spelled_elsewhere(name);
  const auto lower = [](std::string w) {
    for (char& c : w) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return w;
  };
  for (const auto& c : candidates)
    if (nearest.empty() && lower(c) == lower(name)) nearest = c;
  // One edit for short names, two for longer ones; a single letter is too short to guess from.
  if (nearest.empty() && name.size() > 1) nearest = nearest_name(name, candidates, name.size() <= 4 ? 1 : 2);
  return nearest.empty() ? "" : "; did you mean '" + nearest + "'?";
}

std::string unknown_symbol_message(const std::string& name, const std::string& text, const GiNaC::symtab& table) {
  std::vector<std::string> names;
  for (const auto& [n, value] : table) names.push_back(n);
  names.push_back("Pi");
  return "unknown symbol '" + name + "' in \"" + text + "\"" + did_you_mean(name, names);
}

std::string between_quotes(const std::string& what, const std::string& opening) {
  const auto pos = what.find(opening);
  if (pos == std::string::npos) return "";
  const auto start = pos + opening.size();
  const auto end = what.find('"', start);
  return end == std::string::npos ? "" : what.substr(start, end - start);
}

// What GiNaC's parser says, in the words of a model file.
std::string parse_failure_message(const std::string& what, const std::string& text, const GiNaC::symtab& table) {
  const std::string symbol = between_quotes(what, "symbol \"");
  if (what.find("not found") != std::string::npos && !symbol.empty())
    return unknown_symbol_message(symbol, text, table);
  const std::string function = between_quotes(what, "no function \"");
  if (!function.empty())
    return "\"" + text + "\": unknown function '" + function + "'" + did_you_mean(function, supported_functions());
  if (text.find("**") != std::string::npos) return "\"" + text + "\": '**' is not a power here; write x^2";
  // "2g": a number followed by a name (not an exponent: 2e3).
  for (std::size_t i = 0; i + 1 < text.size(); ++i) {
    const bool starts_number =
        std::isdigit(static_cast<unsigned char>(text[i])) && (i == 0 || !is_identifier_char(text[i - 1]));
    if (!starts_number) continue;
    std::size_t j = i;
    while (j < text.size() && (std::isdigit(static_cast<unsigned char>(text[j])) || text[j] == '.')) ++j;
    if (j < text.size() && (text[j] == 'e' || text[j] == 'E') && j + 1 < text.size() &&
        (std::isdigit(static_cast<unsigned char>(text[j + 1])) || text[j + 1] == '-' || text[j + 1] == '+'))
      continue;
    if (j < text.size() && (std::isalpha(static_cast<unsigned char>(text[j])) || text[j] == '_')) {
      std::size_t k = j;
      while (k < text.size() && is_identifier_char(text[k])) ++k;
      return "\"" + text + "\": a product is written with '*': " + text.substr(i, j - i) + "*" + text.substr(j, k - j);
    }
    i = j;
  }
  if (what.find("power should have exactly 2 operands") != std::string::npos)
    return "\"" + text + "\": a^b^c is ambiguous; write (a^b)^c or a^(b^c)";
  return "\"" + text + "\" does not parse: " + clean_parser_message(what);
}

std::string shortened(const GiNaC::ex& e) {
  std::ostringstream shown;
  shown << e;
  std::string s = shown.str();
  return s.size() > 40 ? s.substr(0, 37) + "..." : s;
}

// Functions the generated code has, and of constants Pi only (GiNaC's parser knows more: zeta,
// Euler, ... which no C++ counterpart would compute).
void check_functions(const GiNaC::ex& e, const std::string& text) {
  if (GiNaC::is_a<GiNaC::function>(e)) {
    const std::string name = GiNaC::ex_to<GiNaC::function>(e).get_name();
    const auto& known = supported_functions();
    if (std::find(known.begin(), known.end(), name) == known.end()) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw expression_error("\"" + text + "\": the function '" + name + "' is not supported (the functions are " +
                             list + ")");
    }
  }
  if (GiNaC::is_a<GiNaC::constant>(e) && !e.is_equal(GiNaC::Pi))
    throw expression_error("\"" + text + "\": the constant '" + shortened(e) + "' is not supported (Pi is)");
  for (std::size_t i = 0; i < e.nops(); ++i) check_functions(e.op(i), text);
}

bool is_real_double(const GiNaC::numeric& x) {
  if (!x.is_real()) return true;  // complex numbers have their own message
  const GiNaC::numeric magnitude = GiNaC::abs(x);
  return x.is_zero() || (magnitude <= GiNaC::numeric(std::numeric_limits<double>::max()) &&
                         magnitude >= GiNaC::numeric(std::numeric_limits<double>::min()));
}

// Every constant part (a number, or a function of numbers such as exp(1000)) must be a normal
// double: the generated code could not hold 10^400 or 10^-400, and CLN's floating point gives
// wrong values for such arguments (evalf(exp(10^300)) is 1), so constant functions are
// evaluated in double precision. Returns whether `e` is constant.
bool check_constants_in_range(const GiNaC::ex& e, const std::string& text) {
  const auto refuse = [&](const std::string& why) {
    throw expression_error("\"" + text + "\": the constant " + shortened(e) + " " + why);
  };
  if (GiNaC::is_a<GiNaC::symbol>(e)) return false;
  if (GiNaC::is_a<GiNaC::numeric>(e)) {
    if (!is_real_double(GiNaC::ex_to<GiNaC::numeric>(e)))
      refuse("is beyond double precision (normal doubles lie between 2.2e-308 and 1.8e308)");
    return true;
  }
  if (GiNaC::is_a<GiNaC::constant>(e)) return true;
  bool constant = true;
  for (std::size_t i = 0; i < e.nops(); ++i) constant = check_constants_in_range(e.op(i), text) && constant;
  if (!constant) return false;
  const GiNaC::ex exact = GiNaC::evalf(e);
  if (GiNaC::is_a<GiNaC::numeric>(exact) && !GiNaC::ex_to<GiNaC::numeric>(exact).is_real()) return true;
  const std::optional<double> value = evaluate(e, {});
  if (!value) refuse("is not a finite number in double precision");
  if (*value != 0 && std::fabs(*value) < std::numeric_limits<double>::min())
    refuse("is below double precision's normal range (2.2e-308)");
  return true;
}

}  // namespace

GiNaC::ex parse_expression(const std::string& text, const GiNaC::symtab& table) {
  bool blank = true;
  for (char c : text) blank = blank && std::isspace(static_cast<unsigned char>(c));
  if (blank) throw expression_error("the expression is empty");
  check_expression_text(text);
  GiNaC::parser reader(table, /*strict=*/true);
  GiNaC::ex e;
  try {
    e = reader(exact_decimals(text));
  } catch (const GiNaC::pole_error&) {
    throw expression_error("\"" + text + "\" divides by zero");
  } catch (const expression_error& number) {  // a decimal out of range
    throw expression_error("\"" + text + "\": " + number.what());
  } catch (const std::exception& failure) {
    throw expression_error(parse_failure_message(failure.what(), text, table));
  }
  check_functions(e, text);
  check_constants_in_range(e, text);
  return e;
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
