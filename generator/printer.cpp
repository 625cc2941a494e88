#include "printer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <sstream>
#include <vector>

#include "canonical.hpp"

namespace elgen {
namespace {

std::string text(const GiNaC::ex& e) {
  std::ostringstream s;
  s << e;
  return s.str();
}

std::string parenthesize(const std::string& s, bool yes) { return yes ? "(" + s + ")" : s; }

bool is_negative_term(const GiNaC::ex& e) {
  if (is_kind<GiNaC::numeric>(e)) return GiNaC::ex_to<GiNaC::numeric>(e).is_negative();
  if (is_kind<GiNaC::mul>(e)) {
    const GiNaC::ex c = e.op(e.nops() - 1);
    return is_kind<GiNaC::numeric>(c) && GiNaC::ex_to<GiNaC::numeric>(c).is_negative();
  }
  return false;
}

bool is_compound(const std::string& s) { return s.find_first_of("*/ ") != std::string::npos; }

}  // namespace

std::optional<GiNaC::ex> denominator_of(const GiNaC::ex& f) {
  if (!is_kind<GiNaC::power>(f) || !is_kind<GiNaC::numeric>(f.op(1)) ||
      !GiNaC::ex_to<GiNaC::numeric>(f.op(1)).is_negative())
    return std::nullopt;
  const GiNaC::numeric exponent = -GiNaC::ex_to<GiNaC::numeric>(f.op(1));
  return exponent == 1 ? f.op(0) : GiNaC::ex(GiNaC::power(f.op(0), exponent).hold());
}

std::string expression_printer::literal(double value) {
  if (value == std::floor(value) && std::fabs(value) < 1e15) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.1f", value);
    return buf;
  }
  for (int digits = 15; digits <= 17; ++digits) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*g", digits, value);
    if (std::strtod(buf, nullptr) == value) {
      std::string s = buf;
      if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
      return s;
    }
  }
  return "0.0";  // not reached: 17 significant digits always round-trip
}

std::string expression_printer::latex_name(const std::string& name) {
  static const std::set<std::string> greek = {
      "alpha", "beta",  "gamma",  "delta", "epsilon", "zeta",  "eta",     "theta", "iota", "kappa", "lambda", "mu",
      "nu",    "xi",    "pi",     "rho",   "sigma",   "tau",   "upsilon", "phi",   "chi",  "psi",   "omega",  "Gamma",
      "Delta", "Theta", "Lambda", "Xi",    "Pi",      "Sigma", "Upsilon", "Phi",   "Psi",  "Omega"};
  std::string base = name, accent;
  for (const std::string suffix : {"_ddot", "_dot"}) {
    if (base.size() > suffix.size() && base.compare(base.size() - suffix.size(), suffix.size(), suffix) == 0) {
      accent = suffix == "_dot" ? "\\dot" : "\\ddot";
      base = base.substr(0, base.size() - suffix.size());
      break;
    }
  }
  std::string subscript;
  const auto underscore = base.find('_');
  if (underscore != std::string::npos) {
    subscript = "\\mathrm{" + base.substr(underscore + 1) + "}";
    base = base.substr(0, underscore);
  } else {
    std::size_t digits = base.size();
    while (digits > 0 && std::isdigit(static_cast<unsigned char>(base[digits - 1]))) --digits;
    if (digits > 0 && digits < base.size()) {
      subscript = base.substr(digits);
      base = base.substr(0, digits);
    }
  }
  std::string s = greek.count(base) ? "\\" + base : base.size() > 1 ? "\\mathrm{" + base + "}" : base;
  if (!accent.empty()) s = accent + "{" + s + "}";
  if (!subscript.empty()) s += "_{" + subscript + "}";
  return s;
}

std::string expression_printer::integer(const GiNaC::numeric& n) const {
  std::ostringstream s;
  s << n;
  return dialect_ == dialect::cpp ? s.str() + ".0" : s.str();
}

std::string expression_printer::product(const std::vector<std::string>& factors) const {
  std::string s;
  for (std::size_t i = 0; i < factors.size(); ++i)
    s += (i ? (dialect_ == dialect::latex ? " " : "*") : "") + factors[i];
  return s;
}

std::string expression_printer::print_numeric(const GiNaC::numeric& x, int context) const {
  if (!x.is_real()) throw print_error("cannot print the complex number " + text(x));
  std::string s;
  bool compound = false;
  if (x.is_integer()) {
    s = integer(x);
  } else if (x.is_rational()) {
    if (dialect_ == dialect::latex) {
      s = std::string(x.is_negative() ? "-" : "") + "\\frac{" + integer(GiNaC::abs(x.numer())) + "}{" +
          integer(x.denom()) + "}";
    } else {
      s = integer(x.numer()) + "/" + integer(x.denom());
      compound = true;
    }
  } else {
    s = literal(x.to_double());
  }
  const bool negative = x.is_negative();
  // -2 in a product or as a factor, 1/3 as a factor: parenthesise.
  return parenthesize(s, (negative && context >= 1) || (compound && context >= 2));
}

std::string expression_printer::print(const GiNaC::ex& e, int context) const {
  if (is_kind<GiNaC::numeric>(e)) return print_numeric(GiNaC::ex_to<GiNaC::numeric>(e), context);
  if (is_kind<GiNaC::symbol>(e)) {
    const auto it = names_.find(e);
    if (it != names_.end()) return it->second;
    if (dialect_ == dialect::cpp) throw print_error("no C++ name for the symbol '" + text(e) + "'");
    const std::string name = GiNaC::ex_to<GiNaC::symbol>(e).get_name();
    return dialect_ == dialect::latex ? latex_name(name) : name;
  }
  if (is_kind<GiNaC::constant>(e)) {
    if (e.is_equal(GiNaC::Pi))
      return dialect_ == dialect::cpp ? literal(M_PI) : dialect_ == dialect::latex ? "\\pi" : "Pi";
    if (dialect_ != dialect::cpp) return text(e);
    throw print_error("cannot print the constant '" + text(e) + "'");
  }
  if (is_kind<GiNaC::add>(e)) {
    // Terms in a canonical order (by kind, then by their printed magnitude), numbers last.
    struct term {
      std::string key, magnitude;
      bool negative;
    };
    std::vector<term> terms;
    for (std::size_t i = 0; i < e.nops(); ++i) {
      const GiNaC::ex t = e.op(i);
      const bool negative = is_negative_term(t);
      const std::string magnitude = print(negative ? -t : t, negative ? 2 : 1);
      terms.push_back({std::to_string(kind_rank(t)) + magnitude, magnitude, negative});
    }
    std::sort(terms.begin(), terms.end(), [](const term& a, const term& b) { return a.key < b.key; });
    std::string s;
    for (std::size_t i = 0; i < terms.size(); ++i) {
      if (i == 0)
        s = terms[i].negative ? "-" + terms[i].magnitude : terms[i].magnitude;
      else
        s += (terms[i].negative ? " - " : " + ") + terms[i].magnitude;
    }
    if (dialect_ == dialect::latex && context >= 2) return "\\left(" + s + "\\right)";
    return parenthesize(s, context >= 2);
  }
  if (is_kind<GiNaC::mul>(e)) return print_mul(e, context);
  if (is_kind<GiNaC::power>(e)) {
    if (!is_kind<GiNaC::numeric>(e.op(1))) {
      if (dialect_ == dialect::cpp) return "std::pow(" + print(e.op(0), 0) + ", " + print(e.op(1), 0) + ")";
      if (dialect_ == dialect::latex) return print(e.op(0), 3) + "^{" + print(e.op(1), 0) + "}";
      return print(e.op(0), 3) + "^(" + print(e.op(1), 0) + ")";
    }
    const GiNaC::numeric& exponent = GiNaC::ex_to<GiNaC::numeric>(e.op(1));
    // An even power of a sum with the sum's canonical sign: (l - h)^2, not (h - l)^2 in some
    // processes (GiNaC orients it by its own term order). Generated code keeps GiNaC's.
    if (dialect_ != dialect::cpp && is_kind<GiNaC::add>(e.op(0)) && exponent.is_even() &&
        leads_negative(e.op(0), order_))
      return print_power(GiNaC::expand(-e.op(0)), exponent, context);
    return print_power(e.op(0), exponent, context);
  }
  if (is_kind<GiNaC::function>(e)) return print_function(e);
  throw print_error("cannot print '" + text(e) + "'");
}

std::string expression_printer::print_mul(const GiNaC::ex& e, int context) const {
  GiNaC::numeric coefficient = 1;
  std::vector<GiNaC::ex> numerator, denominator;
  for (std::size_t i = 0; i < e.nops(); ++i) {
    GiNaC::ex f = e.op(i);
    // A sum factor is printed with its canonical sign, the sign moving to the coefficient.
    if (is_kind<GiNaC::add>(f) && leads_negative(f, order_)) {
      f = -f;
      coefficient = -coefficient;
    } else if (is_kind<GiNaC::power>(f) && is_kind<GiNaC::add>(f.op(0)) && is_kind<GiNaC::numeric>(f.op(1)) &&
               GiNaC::ex_to<GiNaC::numeric>(f.op(1)).is_integer() && leads_negative(f.op(0), order_)) {
      if (GiNaC::ex_to<GiNaC::numeric>(f.op(1)).is_odd()) coefficient = -coefficient;
      f = GiNaC::power(-f.op(0), f.op(1)).hold();
    }
    if (is_kind<GiNaC::numeric>(f)) {
      coefficient *= GiNaC::ex_to<GiNaC::numeric>(f);
    } else if (const std::optional<GiNaC::ex> d = denominator_of(f)) {
      denominator.push_back(*d);
    } else {
      numerator.push_back(f);
    }
  }
  const bool negative = coefficient.is_negative();
  const GiNaC::numeric magnitude = GiNaC::abs(coefficient);
  std::vector<std::string> top, bottom;
  if (magnitude.is_rational() && !magnitude.is_integer()) {
    if (magnitude.numer() != 1) top.push_back(integer(magnitude.numer()));
    bottom.push_back(integer(magnitude.denom()));
  } else if (magnitude != 1) {
    top.push_back(print_numeric(magnitude, 2));
  }
  // Factors in a canonical order: by kind, then by their printed form.
  const bool latex = dialect_ == dialect::latex;
  auto sorted = [&](const std::vector<GiNaC::ex>& factors, int ctx) {
    std::vector<std::pair<std::string, std::string>> keyed;
    for (const auto& f : factors) {
      const std::string p = print(f, ctx);
      keyed.emplace_back(std::to_string(kind_rank(f)) + p, p);
    }
    std::sort(keyed.begin(), keyed.end());
    std::vector<std::string> out;
    for (auto& k : keyed) out.push_back(std::move(k.second));
    return out;
  };
  for (auto& f : sorted(numerator, 2)) top.push_back(std::move(f));
  // A lone denominator is printed as a factor (sums and products in parentheses); several are
  // multiplied and the product parenthesised below.
  const int bottom_context = denominator.size() == 1 ? (latex ? 0 : 3) : 2;
  for (auto& f : sorted(denominator, bottom_context)) bottom.push_back(std::move(f));
  std::string s;
  if (latex && !bottom.empty()) {
    s = "\\frac{" + (top.empty() ? std::string("1") : product(top)) + "}{" + product(bottom) + "}";
  } else {
    s = top.empty() ? (dialect_ == dialect::cpp ? "1.0" : "1") : product(top);
    if (!bottom.empty()) {
      const std::string b = product(bottom);
      const bool lone_factor = bottom.size() == 1 && denominator.size() <= 1;
      s += "/" + parenthesize(b, !lone_factor);
    }
  }
  if (negative) return parenthesize("-" + s, context >= 1 && !(latex && context == 1));
  return parenthesize(s, !latex && context >= 3 && (top.size() + bottom.size() > 1));
}

std::string expression_printer::print_power(const GiNaC::ex& base, const GiNaC::numeric& exponent, int context) const {
  const std::string b = print(base, 3);
  if (dialect_ == dialect::latex) {
    if (exponent == GiNaC::numeric(1, 2)) return "\\sqrt{" + print(base, 0) + "}";
    if (exponent.is_negative())
      return "\\frac{1}{" + (exponent == -1 ? print(base, 0) : print_power(base, -exponent, 0)) + "}";
    // sin^2(theta), as printed in books, for the functions LaTeX has operators for.
    if (is_kind<GiNaC::function>(base) && exponent.is_pos_integer()) {
      const std::string f = print_function(base);
      const auto paren = f.find("\\left(");
      if (f.rfind("\\", 0) == 0 && f.rfind("\\operatorname", 0) != 0 && f.rfind("\\left|", 0) != 0 &&
          paren != std::string::npos)
        return f.substr(0, paren) + "^{" + print_numeric(exponent, 0) + "}" + f.substr(paren);
    }
    return b + "^{" + print_numeric(exponent, 0) + "}";
  }
  if (dialect_ == dialect::ginac) {
    if (exponent == GiNaC::numeric(1, 2)) return "sqrt(" + print(base, 0) + ")";
    if (exponent.is_integer() && !exponent.is_negative()) return b + "^" + integer(exponent);
    return b + "^(" + print_numeric(exponent, 0) + ")";
  }
  if (exponent.is_negative()) {
    const std::string positive = print_power(base, -exponent, 2);
    return parenthesize("1.0/" + parenthesize(positive, is_compound(positive)), context >= 2);
  }
  if (exponent.is_integer()) {
    const int n = exponent.to_int();
    if (n == 1) return b;
    if (n <= 4) {
      std::string s = b;
      for (int i = 1; i < n; ++i) s += "*" + b;
      return parenthesize(s, context >= 3);
    }
    return "std::pow(" + print(base, 0) + ", " + std::to_string(n) + ")";
  }
  if (exponent == GiNaC::numeric(1, 2)) return "std::sqrt(" + print(base, 0) + ")";
  if (exponent.is_rational() && exponent.denom() == 2 && exponent.numer() <= 7) {
    // x^(3/2) = x*sqrt(x)
    const int whole = (exponent.numer().to_int() - 1) / 2;
    std::string s;
    for (int i = 0; i < whole; ++i) s += b + "*";
    return parenthesize(s + "std::sqrt(" + print(base, 0) + ")", context >= 3);
  }
  if (exponent == GiNaC::numeric(1, 3)) return "std::cbrt(" + print(base, 0) + ")";
  return "std::pow(" + print(base, 0) + ", " + literal(exponent.to_double()) + ")";
}

std::string expression_printer::print_function(const GiNaC::ex& e) const {
  static const std::map<std::string, std::string> cpp_names = {{"sin", "elgen::generated::sin"},
                                                               {"cos", "elgen::generated::cos"},
                                                               {"tan", "std::tan"},
                                                               {"exp", "std::exp"},
                                                               {"log", "std::log"},
                                                               {"asin", "std::asin"},
                                                               {"acos", "std::acos"},
                                                               {"atan", "std::atan"},
                                                               {"atan2", "std::atan2"},
                                                               {"sinh", "std::sinh"},
                                                               {"cosh", "std::cosh"},
                                                               {"tanh", "std::tanh"},
                                                               {"asinh", "std::asinh"},
                                                               {"acosh", "std::acosh"},
                                                               {"atanh", "std::atanh"},
                                                               {"abs", "std::fabs"}};
  static const std::set<std::string> latex_operators = {"sin", "cos", "tan", "exp", "log", "sinh", "cosh", "tanh"};
  const std::string name = GiNaC::ex_to<GiNaC::function>(e).get_name();
  std::string head = name;
  if (dialect_ == dialect::cpp) {
    const auto it = cpp_names.find(name);
    if (it == cpp_names.end())
      throw print_error("the function '" + name + "' has no C++ counterpart in generated code");
    head = it->second;
  } else if (dialect_ == dialect::latex) {
    if (name == "abs") return "\\left|" + print(e.op(0), 0) + "\\right|";
    head = latex_operators.count(name) ? "\\" + name : "\\operatorname{" + name + "}";
  }
  std::string args;
  for (std::size_t i = 0; i < e.nops(); ++i) args += (i ? ", " : "") + print(e.op(i), 0);
  if (dialect_ == dialect::latex) return head + "\\left(" + args + "\\right)";
  return head + "(" + args + ")";
}

std::string to_latex(const GiNaC::ex& e) { return expression_printer(dialect::latex).print(e); }

std::string latex_number(const std::string& stream_text) {
  const std::size_t e = stream_text.find_first_of("eE");
  if (e == std::string::npos) return stream_text;
  return stream_text.substr(0, e) + " \\times 10^{" + std::to_string(std::stoi(stream_text.substr(e + 1))) + "}";
}

std::string to_text(const GiNaC::ex& e) { return expression_printer(dialect::ginac).print(e); }

}  // namespace elgen
