#include "check.hpp"

#include <cctype>
#include <cmath>
#include <functional>
#include <map>
#include <random>
#include <sstream>

#include "constraints.hpp"
#include "equation_match.hpp"
#include "escape.hpp"
#include "expression.hpp"
#include "linearization.hpp"
#include "polynomial.hpp"
#include "printer.hpp"
#include "report.hpp"
#include "trig_forms.hpp"

namespace elgen {
namespace {

bool is_identifier_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_'; }

// Parses `text` with dt(...) replaced by the total time derivative of its argument.
GiNaC::ex parse_with_dt(const model& m, const std::string& input, const GiNaC::symtab& table) {
  std::string s = input;
  GiNaC::symtab local = table;
  GiNaC::exmap placeholders;
  int count = 0;
  while (true) {
    std::size_t pos = std::string::npos;
    for (std::size_t i = 0; i + 2 < s.size(); ++i)
      if (s.compare(i, 3, "dt(") == 0 && (i == 0 || !is_identifier_char(s[i - 1]))) pos = i;  // last
    if (pos == std::string::npos) break;
    int depth = 0;
    std::size_t end = pos + 2;
    for (; end < s.size(); ++end) {
      if (s[end] == '(') ++depth;
      if (s[end] == ')' && --depth == 0) break;
    }
    if (end >= s.size()) throw expression_error("unbalanced parentheses in dt(...) of \"" + input + "\"");
    const std::string inner = s.substr(pos + 3, end - pos - 3);
    const GiNaC::ex arg = parse_expression(inner, local).subs(placeholders);
    const std::string name = "dt_value_" + std::to_string(count++) + "_";
    GiNaC::realsymbol placeholder(name);
    local[name] = placeholder;
    placeholders[placeholder] = total_time_derivative(m, arg);
    s = s.substr(0, pos) + name + s.substr(end + 1);
  }
  return parse_expression(s, local).subs(placeholders);
}

GiNaC::exmap random_point(const model& m, std::mt19937_64& rng, bool control_rates) {
  std::uniform_int_distribution<long> d(1, 999999);
  auto uniform = [&](long lo, long hi) {
    return GiNaC::numeric(lo) + GiNaC::numeric(d(rng), 1000000) * GiNaC::numeric(hi - lo);
  };
  GiNaC::exmap p;
  for (const auto& q : m.parameters)
    p[q.symbol] = GiNaC::numeric(1, 2) + GiNaC::numeric(d(rng), 1000000) * GiNaC::numeric(3, 2);
  for (const auto& c : m.coordinates) {
    p[c.q] = uniform(-3, 3);
    p[c.q_dot] = uniform(-2, 2);
  }
  for (const auto& c : m.controls) {
    p[c.u] = uniform(-1, 1);
    p[c.u_dot] = control_rates ? uniform(-2, 2) : GiNaC::ex(0);
    p[c.u_ddot] = 0;
  }
  p[m.t] = uniform(0, 5);
  return p;
}

GiNaC::numeric evaluate(const GiNaC::ex& e, const GiNaC::exmap& at) {
  const GiNaC::ex v = GiNaC::evalf(e.subs(at));
  if (!GiNaC::is_a<GiNaC::numeric>(v)) throw expression_error("does not evaluate to a number: " + to_text(v));
  return GiNaC::ex_to<GiNaC::numeric>(v);
}

// The accelerations at a point, by solving M q_ddot = f in arbitrary precision.
GiNaC::exmap accelerations_at(const model& m, const derivation& d, const GiNaC::exmap& at) {
  const std::size_t n = m.n();
  GiNaC::matrix M(n, n), f(n, 1);
  for (std::size_t i = 0; i < n; ++i) {
    f(i, 0) = evaluate(d.forcing[i], at);
    for (std::size_t j = 0; j < n; ++j) M(i, j) = evaluate(d.mass_matrix(i, j), at);
  }
  const GiNaC::matrix a = M.inverse().mul(f);
  GiNaC::exmap out;
  for (std::size_t i = 0; i < n; ++i) out[m.coordinates[i].q_ddot] = a(i, 0);
  return out;
}

// The point's names that `shown` reads (all of them where `shown` is empty), 6 digits each.
std::string point_text(const model& m, const GiNaC::exmap& at, const GiNaC::ex& shown) {
  std::ostringstream s;
  s.precision(6);
  bool first = true;
  auto put = [&](const std::string& name, const GiNaC::ex& symbol) {
    const auto it = at.find(symbol);
    if (it == at.end() || (!shown.is_zero() && !shown.has(symbol))) return;
    s << (first ? "" : ", ") << name << " = " << GiNaC::ex_to<GiNaC::numeric>(it->second).to_double();
    first = false;
  };
  for (const auto& c : m.coordinates) put(c.name, c.q);
  for (const auto& c : m.coordinates) put(c.name + "_dot", c.q_dot);
  for (const auto& c : m.controls) put(c.name, c.u);
  for (const auto& p : m.parameters) put(p.name, p.symbol);
  put("t", m.t);
  return s.str();
}

// A value of a witness, to 8 significant digits (what tells two values apart on a page).
std::string number_text(const GiNaC::numeric& x) {
  std::ostringstream s;
  s.precision(8);
  if (x.is_real()) {
    s << x.to_double();
  } else {
    const GiNaC::numeric re = x.real(), im = x.imag();
    s << re.to_double() << (im < 0 ? " - " : " + ") << std::abs(im.to_double()) << "*I";
  }
  return s.str();
}

// " (did you mean 'x'?)" when one of `names` is near `given`.
template <class Items>
std::string suggestion(const std::string& given, const Items& items) {
  std::vector<std::string> names;
  for (const auto& item : items) names.push_back(item.name);
  const std::string nearest = nearest_name(given, names, given.size() <= 4 ? 1 : 2);
  return nearest.empty() ? "" : "; did you mean '" + nearest + "'?";
}

std::size_t index_of(const model& m, const std::string& token) {
  const long k = coordinate_index(m, token);
  if (k < 0)
    throw expression_error("'" + token + "' is not a coordinate (or an index from 1 to " + std::to_string(m.n()) + ")" +
                           suggestion(token, m.coordinates));
  return static_cast<std::size_t>(k);
}

// GiNaC factors polynomials in symbols: functions such as sin(theta) stand in as symbols.
GiNaC::ex factor_polynomial(const GiNaC::ex& e) {
  GiNaC::exmap to_symbols, back;
  int count = 0;
  std::function<void(const GiNaC::ex&)> collect = [&](const GiNaC::ex& x) {
    if (GiNaC::is_a<GiNaC::function>(x)) {
      if (!to_symbols.count(x)) {
        GiNaC::realsymbol s("f" + std::to_string(count++) + "_");
        to_symbols[x] = s;
        back[s] = x;
      }
      return;
    }
    for (std::size_t i = 0; i < x.nops(); ++i) collect(x.op(i));
  };
  collect(e);
  // Each factor expanded: GiNaC's grouping inside a factor follows its per-process term order,
  // an expanded sum prints canonically.
  std::function<GiNaC::ex(const GiNaC::ex&)> tidy = [&](const GiNaC::ex& x) -> GiNaC::ex {
    if (GiNaC::is_a<GiNaC::mul>(x)) {
      GiNaC::ex product = 1;
      for (std::size_t i = 0; i < x.nops(); ++i) product *= tidy(x.op(i));
      return product;
    }
    if (GiNaC::is_a<GiNaC::power>(x)) return GiNaC::pow(tidy(x.op(0)), x.op(1));
    if (GiNaC::is_a<GiNaC::add>(x)) return simplify_trigonometry(GiNaC::expand(x));
    return x;
  };
  return tidy(bounded_factor(e.subs(to_symbols)).subs(back));
}

// The position of the one '=' of an equation (not part of <=, >=, !=, ==).
std::size_t equals_sign(const std::string& value) {
  std::vector<std::size_t> eqs;
  int depth = 0;
  for (std::size_t i = 0; i < value.size(); ++i) {
    if (value[i] == '(' || value[i] == '[') ++depth;
    if (value[i] == ')' || value[i] == ']') --depth;
    if (depth == 0 && value[i] == '=' &&
        (i == 0 || (value[i - 1] != '<' && value[i - 1] != '>' && value[i - 1] != '!' && value[i - 1] != '=')) &&
        (i + 1 >= value.size() || value[i + 1] != '='))
      eqs.push_back(i);
  }
  if (eqs.size() != 1) throw expression_error("an equation needs exactly one '=': \"" + value + "\"");
  return eqs[0];
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t") - a + 1);
}

// Replaces each [expr] (the jump expr+ - expr- of an event) by a placeholder symbol whose value
// is expr evaluated after the event minus expr before it.
std::string replace_jump_brackets(const model& m, const std::string& input, GiNaC::symtab& table,
                                  const GiNaC::exmap& local, GiNaC::exmap& values, const GiNaC::exmap& after) {
  std::string s = input;
  int count = 0;
  while (true) {
    const std::size_t open = s.find('[');
    if (open == std::string::npos) break;
    const std::size_t close = s.find(']', open);
    if (close == std::string::npos) throw expression_error("unbalanced '[' in \"" + input + "\"");
    const GiNaC::ex inner = parse_with_dt(m, s.substr(open + 1, close - open - 1), table).subs(local);
    const std::string name = "jump_value_" + std::to_string(count++) + "_";
    GiNaC::realsymbol placeholder(name);
    table[name] = placeholder;
    values[placeholder] = inner.subs(after, GiNaC::subs_options::no_pattern) - inner;
    s = s.substr(0, open) + "(" + name + ")" + s.substr(close + 1);
  }
  if (s.find(']') != std::string::npos) throw expression_error("unbalanced ']' in \"" + input + "\"");
  return s;
}

// Gauss-Legendre nodes and weights on [-1, 1] at the current GiNaC::Digits (Newton on P_n).
std::vector<std::pair<GiNaC::numeric, GiNaC::numeric>> gauss_legendre(int n) {
  std::vector<std::pair<GiNaC::numeric, GiNaC::numeric>> out;
  const GiNaC::numeric pi = GiNaC::ex_to<GiNaC::numeric>(GiNaC::evalf(GiNaC::Pi));
  const GiNaC::numeric tolerance = GiNaC::pow(GiNaC::numeric(10), GiNaC::numeric(-GiNaC::Digits + 5));
  for (int i = 1; i <= n; ++i) {
    GiNaC::numeric x = GiNaC::cos(pi * GiNaC::numeric(4 * i - 1, 4 * n + 2));
    GiNaC::numeric derivative = 1;
    for (int it = 0; it < 100; ++it) {
      GiNaC::numeric p0 = 1, p1 = x;
      for (int k = 2; k <= n; ++k) {
        const GiNaC::numeric p2 = (GiNaC::numeric(2 * k - 1) * x * p1 - GiNaC::numeric(k - 1) * p0) / GiNaC::numeric(k);
        p0 = p1;
        p1 = p2;
      }
      derivative = GiNaC::numeric(n) * (x * p1 - p0) / (x * x - 1);
      const GiNaC::numeric step = p1 / derivative;
      x -= step;
      if (GiNaC::abs(step) < tolerance) break;
    }
    out.emplace_back(x, GiNaC::numeric(2) / ((1 - x * x) * derivative * derivative));
  }
  return out;
}

// The integral of f(u) from a to b (f analytic on the way): 8 panels of 24-point Gauss-Legendre.
GiNaC::numeric quadrature(const GiNaC::ex& f, const GiNaC::ex& u, const GiNaC::exmap& at, const GiNaC::numeric& a,
                          const GiNaC::numeric& b) {
  static thread_local std::map<long, std::vector<std::pair<GiNaC::numeric, GiNaC::numeric>>> rules;
  auto& rule = rules[GiNaC::Digits];
  if (rule.empty()) rule = gauss_legendre(24);
  const GiNaC::ex g = f.subs(at);
  const int panels = 8;
  GiNaC::numeric sum = 0;
  const GiNaC::numeric width = (b - a) / panels;
  for (int p = 0; p < panels; ++p) {
    const GiNaC::numeric mid = a + width * (GiNaC::numeric(p) + GiNaC::numeric(1, 2));
    for (const auto& [x, w] : rule) {
      GiNaC::exmap point;
      point[u] = mid + x * width / 2;
      sum += w * width / 2 * evaluate(g, point);
    }
  }
  return sum;
}

std::string kind_forms(const std::string& kind) {
  static const std::map<std::string, std::string> forms = {{"lagrangian", "lagrangian"},
                                                           {"acceleration", "acceleration.<q>"},
                                                           {"equation", "equation.<q>"},
                                                           {"momentum", "momentum.<q>"},
                                                           {"energy", "energy"},
                                                           {"conserved", "conserved"},
                                                           {"mass_matrix", "mass_matrix.<i>.<j>"},
                                                           {"output", "output.<name>"},
                                                           {"constraint", "constraint.<name>"},
                                                           {"jump", "jump.<event> or jump.<event>.<variable>"},
                                                           {"frequencies", "frequencies (with about = {...})"},
                                                           {"statement", "statement"}};
  const auto it = forms.find(kind);
  return it == forms.end() ? kind : it->second;
}

// Unknown kinds and wrong arities, before the value is parsed.
void check_kind(const std::vector<std::string>& parts) {
  const std::string& kind = parts[0];
  bool known = false, arity = false;
  for (const auto& [k, count] : expectation_kinds())
    if (k == kind) known = true, arity = arity || count == parts.size();
  if (!known) {
    std::vector<std::string> kinds;
    for (const auto& [k, count] : expectation_kinds()) kinds.push_back(k);
    const std::string nearest = nearest_name(kind, kinds);
    throw expression_error("unknown kind '" + kind + "'" +
                           (!nearest.empty() ? "; did you mean '" + nearest + "' (" + kind_forms(nearest) + ")?" : "") +
                           " Kinds: lagrangian, acceleration.<q>, equation.<q>, momentum.<q>, energy, conserved, "
                           "mass_matrix.<i>.<j>, jump.<event>, jump.<event>.<variable>, output.<name>, frequencies, "
                           "statement");
  }
  if (!arity) throw expression_error("'" + kind + "' is written " + kind_forms(kind));
}

std::string equation_names(const model& m, const std::vector<GiNaC::ex>& factors) {
  std::vector<std::string> names;
  for (std::size_t j = 0; j < factors.size(); ++j)
    if (!factors[j].is_zero()) names.push_back(m.coordinates[j].name);
  if (names.size() == 1) return "the " + names[0] + " equation";
  std::string s = "a combination of the ";
  for (std::size_t i = 0; i < names.size(); ++i) s += (i ? (i + 1 == names.size() ? " and " : ", ") : "") + names[i];
  s += " equations (factors ";
  bool first = true;
  for (const auto& f : factors)
    if (!f.is_zero()) s += (first ? "" : ", ") + to_text(f), first = false;
  return s + ")";
}

// Whether event `name` sets `variable` by an explicit reset (the jump restates the model file).
bool prescribed_by_reset(const model& m, const std::string& name, const std::string& variable) {
  for (const auto& ev : m.events) {
    if (ev.name != name) continue;
    for (const auto& [k, value] : ev.reset) {
      const std::string v = k < m.n() ? m.coordinates[k].name : m.coordinates[k - m.n()].name + "_dot";
      if (v == variable) return true;
    }
  }
  return false;
}

// A Lagrangian whose Euler-Lagrange expressions vanish identically: a total time derivative.
bool null_lagrangian(const model& m, const GiNaC::ex& delta) {
  if (vanishes_identically(delta)) return false;
  for (const auto& c : m.coordinates) {
    const GiNaC::ex el = total_time_derivative(m, delta.diff(c.q_dot)) - delta.diff(c.q);
    if (!vanishes_identically(el)) return false;
  }
  return true;
}

std::vector<std::pair<std::string, double>> witness_values(const model& m, const GiNaC::exmap& at,
                                                           const GiNaC::ex& shown) {
  std::vector<std::pair<std::string, double>> out;
  auto put = [&](const std::string& name, const GiNaC::ex& symbol) {
    const auto it = at.find(symbol);
    if (it != at.end() && (shown.is_zero() || shown.has(symbol)))
      out.emplace_back(name, GiNaC::ex_to<GiNaC::numeric>(it->second).to_double());
  };
  for (const auto& c : m.coordinates) put(c.name, c.q);
  for (const auto& c : m.coordinates) put(c.name + "_dot", c.q_dot);
  for (const auto& c : m.controls) put(c.name, c.u);
  for (const auto& p : m.parameters) put(p.name, p.symbol);
  put("t", m.t);
  return out;
}

// A differing verdict's witness: the point (the names `shown` reads: what the two sides read,
// and the equations' where accelerations were solved for) and both values there.
void set_witness(check_result& r, const model& m, const GiNaC::exmap& at, const GiNaC::numeric& hand,
                 const GiNaC::numeric& derived, const GiNaC::ex& shown = 0) {
  r.outcome = check_result::verdict::differs;
  r.point = point_text(m, at, shown);
  r.witness = witness_values(m, at, shown);
  r.hand_value = number_text(hand);
  r.derived_value = number_text(derived);
}

// jump.<event>.<q> of a configuration jump without a closed form: q+ = q- + the integral of
// dq/du from u- to u+ (quadrature in arbitrary precision) against the hand expression.
check_result check_jump_by_quadrature(const model& m, const event& ev, const event_derivation& ed, std::size_t q,
                                      const GiNaC::ex& hand, const check_options& options, check_result r) {
  const long saved = GiNaC::Digits;
  GiNaC::Digits = options.digits;
  std::mt19937_64 rng(20261212);
  const auto& control = m.controls[ed.moved_control];
  GiNaC::ex u_after = control.u;
  for (const auto& [k, value] : ev.set)
    if (k == ed.moved_control) u_after = value;
  const GiNaC::numeric tolerance = GiNaC::pow(GiNaC::numeric(10), GiNaC::numeric(-(options.digits / 2)));
  for (int i = 0; i < options.points; ++i) {
    GiNaC::exmap at = random_point(m, rng, false);
    const GiNaC::numeric u0 = evaluate(control.u, at), u1 = evaluate(u_after, at);
    GiNaC::exmap others = at;
    others.erase(control.u);
    const GiNaC::numeric derived =
        evaluate(m.coordinates[q].q, at) + quadrature(ed.dq_du[q], control.u, others, u0, u1);
    const GiNaC::numeric h = evaluate(hand, at);
    if (GiNaC::abs(h - derived) > tolerance * std::max(GiNaC::numeric(1), GiNaC::abs(derived))) {
      GiNaC::Digits = saved;
      r.detail = "differs (against a quadrature of dq/du: no closed form was derived)";
      set_witness(r, m, at, h, derived);
      r.difference = number_text(h - derived);
      return r;
    }
  }
  GiNaC::Digits = saved;
  r.outcome = check_result::verdict::agrees_numerically;
  r.detail = "agrees numerically (against a quadrature of dq/du, " + std::to_string(options.points) + " points, " +
             std::to_string(options.digits / 2) + " digits)";
  return r;
}

}  // namespace

const std::vector<std::pair<std::string, std::size_t>>& expectation_kinds() {
  static const std::vector<std::pair<std::string, std::size_t>> kinds = {
      {"lagrangian", 1}, {"acceleration", 2}, {"equation", 2},   {"momentum", 2},   {"energy", 1},
      {"conserved", 1},  {"mass_matrix", 3},  {"output", 2},     {"constraint", 2}, {"jump", 2},
      {"jump", 3},       {"statement", 1},    {"frequencies", 1}};
  return kinds;
}

const char* status_name(check_result::verdict v) {
  switch (v) {
    case check_result::verdict::agrees:
      return "agrees";
    case check_result::verdict::agrees_numerically:
      return "agrees_numerically";
    case check_result::verdict::agrees_up_to_factor:
      return "agrees_up_to_factor";
    case check_result::verdict::agrees_up_to_constant:
      return "agrees_up_to_constant";
    case check_result::verdict::differs:
      return "differs";
    case check_result::verdict::vacuous:
      return "vacuous";
    case check_result::verdict::trivial:
      return "trivial";
    case check_result::verdict::as_prescribed:
      return "as_prescribed";
    case check_result::verdict::not_checked:
      return "not_checked";
    case check_result::verdict::error:
      return "error";
  }
  return "error";
}

namespace {

// The hand derivation's names: the model's, its own local names (`where`, each substituted by
// its definition) and its assumptions (`given`: state variables as expressions of the others).
struct hand_context {
  GiNaC::symtab table;
  GiNaC::exmap local;
  std::vector<std::pair<GiNaC::ex, GiNaC::ex>> assumed;
  GiNaC::exmap assumptions;
  GiNaC::ex small;  // an asymptotic entry's eps (order = { eps = N }); 0 otherwise
};

hand_context make_hand_context(const model& m, const std::vector<std::pair<std::string, std::string>>& where,
                               const std::vector<std::pair<std::string, std::string>>& given,
                               const std::string& small = "") {
  hand_context h;
  h.table = check_table(m);
  h.small = 0;
  if (!small.empty()) {
    const GiNaC::realsymbol eps(small);
    h.table[small] = eps;
    h.small = eps;
  }
  for (const auto& [name, text] : where) {
    if (h.table.count(name)) throw expression_error("'where' name '" + name + "' is already a name of the model");
    const GiNaC::ex definition = parse_with_dt(m, text, h.table).subs(h.local);
    GiNaC::realsymbol symbol(name);
    h.table[name] = symbol;
    h.local[symbol] = definition;
  }
  for (const auto& [name, text] : given) {
    bool state = false;
    for (const auto& c : m.coordinates) state = state || name == c.name || name == c.name + "_dot";
    for (const auto& c : m.controls) state = state || name == c.name;
    for (const auto& p : m.parameters) state = state || (!small.empty() && name == p.name);  // (l1 = eps*l2)
    if (!state) throw expression_error("'given' names '" + name + "', which is not a coordinate, velocity or control");
    const GiNaC::ex value_given = parse_with_dt(m, text, h.table).subs(h.local);
    h.assumed.emplace_back(m.table.at(name), value_given);
    h.assumptions[m.table.at(name)] = value_given;
  }
  return h;
}

// What an entry compares: the hand side and the derived side (their difference must vanish on
// the derived dynamics), and how.
struct comparison {
  GiNaC::ex hand, derived;
  bool equation = false;                // the sides of an equation (scaled by its terms)
  bool keep_control_rates = false;      // the Lagrangian keeps u_dot
  std::optional<equation_match> match;  // an equation decided exactly, or undecided
};

// The entry's parsed parts and context.
struct entry {
  const model& m;
  const derivation& d;
  const events_derivation& e;
  std::string what, value;
  std::vector<std::string> parts;
  bool has_given = false;
  hand_context hand;
  int order = 0;  // an asymptotic entry: agrees when the difference is O(eps^order)
  // A jump entry's event: its points lie on the guard (solved for a variable it is linear in, as
  // an assumption, else by Newton's method), cross it in its direction and satisfy its 'if'.
  const event* on_guard = nullptr;
  bool guard_solved = false;
  GiNaC::ex parse(const std::string& text) const { return parse_with_dt(m, text, hand.table).subs(hand.local); }
};

// equation.<q>: decided exactly where the equation matcher can; else compared numerically.
std::optional<check_result> compare_equation(const entry& x, comparison& c, check_result& r) {
  const std::size_t q = index_of(x.m, x.parts[1]);
  const std::size_t eq = equals_sign(x.value);
  c.hand = x.parse(x.value.substr(0, eq)) - x.parse(x.value.substr(eq + 1));
  c.equation = true;
  if (x.has_given) return std::nullopt;
  c.match = match_equation(x.m, x.d, q, c.hand);
  switch (c.match->result) {
    case equation_match::kind::proportional:
      if (c.match->constant_factor) {
        r.outcome = check_result::verdict::agrees;
        r.detail = "agrees";
      } else {
        r.outcome = check_result::verdict::agrees_up_to_factor;
        r.factor = to_text(c.match->factors[q]);
        r.detail = "agrees up to the factor " + r.factor + ", which depends on the state: not the " +
                   x.m.coordinates[q].name + " equation itself";
      }
      return r;
    case equation_match::kind::combination:
      r.outcome = check_result::verdict::differs;
      r.detail = "differs: it is " + equation_names(x.m, c.match->factors) + ", not the " + x.m.coordinates[q].name +
                 " equation";
      return r;
    case equation_match::kind::vacuous:
      r.outcome = check_result::verdict::vacuous;
      r.detail = "vacuous: it holds identically, with or without the dynamics";
      return r;
    default:
      return std::nullopt;
  }
}

// conserved: "expr" or "expr = C" with C a new name; its total time derivative must vanish on motions.
std::optional<check_result> compare_conserved(const entry& x, comparison& c, check_result& r) {
  std::string text = x.value;
  if (x.value.find('=') != std::string::npos) {
    const std::size_t eq = equals_sign(x.value);
    std::string lhs = trim(x.value.substr(0, eq)), rhs = trim(x.value.substr(eq + 1));
    if (is_identifier(lhs) && !x.hand.table.count(lhs)) std::swap(lhs, rhs);
    if (!is_identifier(rhs) || x.hand.table.count(rhs))
      throw expression_error("a conservation law is \"expression = C\" with C a new name for the constant");
    text = lhs;
  }
  c.hand = total_time_derivative(x.m, x.parse(text));
  GiNaC::exmap between_events;
  for (const auto& u : x.m.controls) between_events[u.u_dot] = 0, between_events[u.u_ddot] = 0;
  if (vanishes_identically(c.hand.subs(between_events))) {
    r.outcome = check_result::verdict::trivial;
    r.detail = "trivial: its time derivative vanishes identically, without the dynamics (a constant)";
    return r;
  }
  c.derived = 0;
  c.equation = true;
  return std::nullopt;
}

// The event named by part 1 of the entry.
std::size_t event_of(const entry& x) {
  const auto it =
      std::find_if(x.m.events.begin(), x.m.events.end(), [&](const auto& ev) { return ev.name == x.parts[1]; });
  if (it == x.m.events.end())
    throw expression_error("'" + x.parts[1] + "' is not an event" + suggestion(x.parts[1], x.m.events));
  return static_cast<std::size_t>(it - x.m.events.begin());
}

// A jump map holds where its event fires: on the guard. Solved for the first coordinate (then
// velocity) the guard is linear in, as an assumption of the hand derivation (so that a hand jump
// written with the guard substituted, theta1 = -theta_star at a buffer, is compared there).
void place_on_the_guard(entry& x) {
  x.on_guard = &x.m.events[event_of(x)];
  const GiNaC::ex g = GiNaC::expand(x.on_guard->guard.subs(x.hand.assumptions));
  std::vector<GiNaC::ex> candidates;
  for (const auto& c : x.m.coordinates) candidates.push_back(c.q);
  for (const auto& c : x.m.coordinates) candidates.push_back(c.q_dot);
  candidates.push_back(x.m.t);  // (a guard of time alone: the event's instant)
  for (const GiNaC::ex& v : candidates) {
    if (x.hand.assumptions.count(v) || !g.has(v) || !g.is_polynomial(v) || g.degree(v) != 1) continue;
    const GiNaC::ex a = g.coeff(v, 1), b = g.coeff(v, 0);
    if (a.has(v) || GiNaC::normal(a).is_zero()) continue;
    const GiNaC::ex solved = GiNaC::normal(-b / a);
    x.hand.assumed.emplace_back(v, solved);
    x.hand.assumptions[v] = solved;
    x.guard_solved = true;
    return;
  }
}

// Whether condition c holds at the point.
bool holds_at(const condition& c, const GiNaC::exmap& at) {
  if (c.type == condition::kind::all)
    return std::all_of(c.parts.begin(), c.parts.end(), [&](const condition& p) { return holds_at(p, at); });
  if (c.type == condition::kind::any)
    return std::any_of(c.parts.begin(), c.parts.end(), [&](const condition& p) { return holds_at(p, at); });
  const GiNaC::numeric l = evaluate(c.lhs, at), r = evaluate(c.rhs, at);
  if (c.op == "<") return l < r;
  if (c.op == "<=") return l <= r;
  if (c.op == ">") return l > r;
  if (c.op == ">=") return l >= r;
  if (c.op == "==") return l == r;
  return l != r;
}

// Puts a random point of a jump entry on its event's guard (Newton's method in the first
// coordinate the guard reads, where it was not solved for one); false where the point is not
// one where the event fires (Newton failed, the crossing goes the other way, the 'if' fails).
bool place_point_on_the_guard(const entry& x, GiNaC::exmap& at) {
  const event& ev = *x.on_guard;
  if (!x.guard_solved) {
    const auto read = std::find_if(x.m.coordinates.begin(), x.m.coordinates.end(),
                                   [&](const coordinate& c) { return ev.guard.has(c.q); });
    GiNaC::ex v = x.m.t;  // the first coordinate the guard reads, else t
    if (read != x.m.coordinates.end())
      v = read->q;
    else if (!ev.guard.has(x.m.t))
      return false;
    const GiNaC::ex slope = ev.guard.diff(GiNaC::ex_to<GiNaC::symbol>(v));
    for (int i = 0; i < 60; ++i) {
      const GiNaC::numeric g = evaluate(ev.guard, at), dg = evaluate(slope, at);
      if (dg.is_zero()) return false;
      at[v] = GiNaC::ex_to<GiNaC::numeric>(at[v]) - g / dg;
    }
    const GiNaC::numeric tolerance = GiNaC::pow(GiNaC::numeric(10), GiNaC::numeric(-(GiNaC::Digits - 10)));
    if (GiNaC::abs(evaluate(ev.guard, at)) > tolerance) return false;
  }
  if (ev.direction != crossing::both) {
    const GiNaC::ex rate = total_time_derivative(x.m, ev.guard);
    GiNaC::exmap full = at;
    if (std::any_of(x.m.coordinates.begin(), x.m.coordinates.end(),
                    [&](const coordinate& c) { return rate.has(c.q_ddot); })) {
      const GiNaC::exmap acc = accelerations_at(x.m, x.d, at);
      full.insert(acc.begin(), acc.end());
    }
    const GiNaC::numeric r = evaluate(rate, full);
    if (ev.direction == crossing::falling ? r > 0 : r < 0) return false;
  }
  return !ev.has_condition || holds_at(ev.when, at);
}

// jump.<event>: an equation between jumps [x] = x+ - x- of the event, e.g. "[theta] = a^2/(l^2+a^2)*[phi]"
// (the brackets become names of the hand derivation, added to its table).
void compare_jump_equation(entry& x, comparison& c) {
  const auto& ed = x.e.events[event_of(x)];
  if (!ed.closed_form) throw expression_error("event '" + x.parts[1] + "' has no closed-form jump map");
  GiNaC::exmap after;
  for (const auto& [var, expr] : ed.jump) {
    const auto s = x.m.table.find(var);
    if (s != x.m.table.end()) after[s->second] = expr;
  }
  GiNaC::exmap values;
  const std::string text = replace_jump_brackets(x.m, x.value, x.hand.table, x.hand.local, values, after);
  const std::size_t eq = equals_sign(text);
  c.hand = (x.parse(text.substr(0, eq)) - x.parse(text.substr(eq + 1))).subs(values);
  c.derived = 0;
  c.equation = true;
}

// jump.<event>.<variable>: the derived closed-form jump, or (a configuration jump by quadrature)
// a check against a quadrature of dq/du.
std::optional<check_result> compare_jump_of(const entry& x, comparison& c, const check_options& options,
                                            check_result& r) {
  const std::size_t k = event_of(x);
  const auto& ed = x.e.events[k];
  const auto j = std::find_if(ed.jump.begin(), ed.jump.end(), [&](const auto& p) { return p.first == x.parts[2]; });
  const long qk = coordinate_index(x.m, x.parts[2]);
  if (j == ed.jump.end() && ed.configuration_jumps && !ed.closed_form && !ed.dq_du.empty() && qk >= 0 &&
      x.m.coordinates[static_cast<std::size_t>(qk)].name == x.parts[2])
    return check_jump_by_quadrature(x.m, x.m.events[k], ed, static_cast<std::size_t>(qk), c.hand, options, r);
  if (j == ed.jump.end())
    throw expression_error("event '" + x.parts[1] + "' has no derived closed-form jump of '" + x.parts[2] + "'");
  c.derived = j->second;
  return std::nullopt;
}

// A derived quantity (lagrangian, acceleration, momentum, energy, mass matrix, output, a jump).
std::optional<check_result> compare_quantity(const entry& x, comparison& c, const check_options& options,
                                             check_result& r) {
  const std::string& kind = x.parts[0];
  const std::size_t size = x.parts.size();
  c.hand = x.parse(x.value);
  if (kind == "lagrangian" && size == 1) {
    c.derived = x.d.lagrangian;
    c.keep_control_rates = true;
  } else if (kind == "acceleration" && size == 2) {
    const std::size_t k = index_of(x.m, x.parts[1]);
    // With closed-form accelerations the derived one; else q_ddot, replaced by the dynamics.
    c.derived = x.d.accelerations ? (*x.d.accelerations)[k] : GiNaC::ex(x.m.coordinates[k].q_ddot);
  } else if (kind == "momentum" && size == 2) {
    c.derived = x.d.momenta[index_of(x.m, x.parts[1])];
  } else if (kind == "energy" && size == 1) {
    c.derived = x.d.energy;
  } else if (kind == "mass_matrix" && size == 3) {
    c.derived = x.d.mass_matrix(index_of(x.m, x.parts[1]), index_of(x.m, x.parts[2]));
  } else if (kind == "output" && size == 2) {
    const auto it =
        std::find_if(x.m.outputs.begin(), x.m.outputs.end(), [&](const auto& o) { return o.name == x.parts[1]; });
    if (it == x.m.outputs.end())
      throw expression_error("'" + x.parts[1] + "' is not an output" + suggestion(x.parts[1], x.m.outputs));
    c.derived = it->value;
  } else if (kind == "constraint" && size == 2) {
    const auto it = std::find_if(x.m.constraints.begin(), x.m.constraints.end(),
                                 [&](const auto& k) { return k.name == x.parts[1]; });
    if (it == x.m.constraints.end())
      throw expression_error("'" + x.parts[1] + "' is not a constraint" + suggestion(x.parts[1], x.m.constraints));
    const std::optional<GiNaC::ex> force = constraint_force(x.m, x.d, it->relaxed);
    if (!force) throw expression_error("the force of '" + x.parts[1] + "' cannot be derived for this model");
    c.derived = *force;
  } else if (kind == "jump" && size == 3) {
    return compare_jump_of(x, c, options, r);
  } else {
    throw expression_error("'" + x.what +
                           "' is not something to check: use lagrangian, acceleration.<q>, "
                           "equation.<q>, momentum.<q>, energy, conserved, mass_matrix.<i>.<j>, "
                           "jump.<event>, jump.<event>.<variable>, output.<name>, constraint.<name> or "
                           "statement");
  }
  return std::nullopt;
}

// The comparison the entry's kind asks for, or its verdict when that decides it already.
std::optional<check_result> make_comparison(entry& x, comparison& c, const check_options& options, check_result& r) {
  const std::string& kind = x.parts[0];
  if (kind == "equation" && x.parts.size() == 2) return compare_equation(x, c, r);
  if (kind == "conserved" && x.parts.size() == 1) return compare_conserved(x, c, r);
  if (kind == "jump" && x.parts.size() == 2) {
    compare_jump_equation(x, c);
    return std::nullopt;
  }
  return compare_quantity(x, c, options, r);
}

// The substitutions of the derived dynamics: closed-form accelerations where there are any, and
// no control rates between events (unless the Lagrangian keeps them).
GiNaC::exmap dynamics_of(const entry& x, const comparison& c) {
  GiNaC::exmap dynamics;
  if (x.d.accelerations)
    for (std::size_t k = 0; k < x.m.n(); ++k) dynamics[x.m.coordinates[k].q_ddot] = (*x.d.accelerations)[k];
  if (!c.keep_control_rates)
    for (const auto& u : x.m.controls) {
      dynamics[u.u_dot] = 0;
      dynamics[u.u_ddot] = 0;
    }
  return dynamics;
}

// Whether the difference has accelerations (a numeric comparison solves M q_ddot = f for them).
bool has_accelerations(const entry& x, const GiNaC::ex& difference) {
  bool has = false;
  for (const auto& q : x.m.coordinates) has = has || difference.has(q.q_ddot);
  return has;
}

// Whether the difference can be decided on the dynamics symbolically: it has no accelerations,
// or the derivation has them in closed form.
bool symbolic_on_dynamics(const entry& x, const GiNaC::ex& difference) {
  return !has_accelerations(x, difference) || x.d.accelerations.has_value();
}

// A verdict decided symbolically: agrees (or as prescribed), agrees up to a constant (energy) or
// a total time derivative (Lagrangian).
std::optional<check_result> symbolic_verdict(const entry& x, const comparison& c, const GiNaC::ex& difference,
                                             check_result& r) {
  const std::string& kind = x.parts[0];
  if (symbolic_on_dynamics(x, difference)) {
    const GiNaC::ex on_dynamics = difference.subs(dynamics_of(x, c)).subs(x.hand.assumptions);
    if (GiNaC::normal(simplify_trigonometry(on_dynamics)).is_zero() || vanishes_identically(on_dynamics)) {
      r.outcome = check_result::verdict::agrees;
      r.detail = "agrees";
      if (kind == "jump" && x.parts.size() == 3 && prescribed_by_reset(x.m, x.parts[1], x.parts[2])) {
        r.outcome = check_result::verdict::as_prescribed;
        r.detail = "as prescribed (not derived): the model's own reset of " + x.parts[2];
      }
      return r;
    }
  }
  const auto up_to = [&](const char* what) {
    r.outcome = check_result::verdict::agrees_up_to_constant;
    r.factor = to_text(combine_angles(trig_canonical(difference)));
    r.detail = std::string("agrees up to ") + what + ": hand - derived = " + r.factor;
    return r;
  };
  if (!x.has_given && kind == "energy" && !depends_on_state(x.m, trig_canonical(difference)))
    return up_to("a constant");
  if (!x.has_given && kind == "lagrangian" && null_lagrangian(x.m, difference)) return up_to("a total time derivative");
  return std::nullopt;
}

// Where hand and derived values differ, and both values there.
struct witness_point {
  GiNaC::exmap at;
  GiNaC::numeric hand, derived;
};

// Hand and derived values at high precision at random points; the first point where they differ
// (relative to the sizes involved: the terms of an equation, or the two values), if any.
std::optional<witness_point> differing_point(const entry& x, const comparison& c, const check_options& options,
                                             bool solve) {
  const long saved = GiNaC::Digits;
  GiNaC::Digits = options.digits;
  std::mt19937_64 rng(20261212);
  std::optional<witness_point> witness;
  int accepted = 0;  // (a jump entry's points: where its event fires, among 50 times as many draws)
  for (int draw = 0; accepted < options.points && !witness && draw < 50 * options.points; ++draw) {
    GiNaC::exmap at = random_point(x.m, rng, c.keep_control_rates);
    for (const auto& [symbol, value_given] : x.hand.assumed) at[symbol] = evaluate(value_given, at);
    if (x.on_guard && !place_point_on_the_guard(x, at)) continue;
    ++accepted;
    GiNaC::exmap full = at;
    if (solve) {
      const GiNaC::exmap acc = accelerations_at(x.m, x.d, at);
      full.insert(acc.begin(), acc.end());
    }
    const GiNaC::numeric h = evaluate(c.hand, full), g = evaluate(c.derived, full);
    GiNaC::numeric scale = std::max(GiNaC::abs(h), GiNaC::abs(g));
    if (c.equation && GiNaC::is_a<GiNaC::add>(GiNaC::expand(c.hand))) {
      const GiNaC::ex terms = GiNaC::expand(c.hand);
      scale = 0;
      for (std::size_t t = 0; t < terms.nops(); ++t) scale = std::max(scale, GiNaC::abs(evaluate(terms.op(t), full)));
    }
    const GiNaC::numeric diff = GiNaC::abs(h - g);
    const GiNaC::numeric tolerance = GiNaC::pow(GiNaC::numeric(10), GiNaC::numeric(-(options.digits - 15)));
    if (diff > tolerance * scale && diff > tolerance) witness = witness_point{full, h, g};
  }
  GiNaC::Digits = saved;
  if (!witness && accepted < options.points)
    throw expression_error("found " + std::to_string(accepted) + " of " + std::to_string(options.points) +
                           " random points where event '" + x.on_guard->name +
                           "' fires (on its guard, crossing in its direction, where its 'if' holds); give the "
                           "hand derivation's assumptions with 'given'");
  return witness;
}

// A sum with a common factor shows as the product: -(m1 + m2)*g*l1*sin(theta1).
GiNaC::ex factored_if_product(const GiNaC::ex& e) {
  try {
    const GiNaC::ex factored = factor_polynomial(e);
    if (GiNaC::is_a<GiNaC::add>(e) && !GiNaC::is_a<GiNaC::add>(factored)) return factored;
  } catch (const std::exception&) {
  }
  return e;
}

// The difference on the dynamics in its simplest form: numerator and denominator rewritten
// (cos^2 -> 1 - sin^2) and factored separately, or products of sines and cosines combined
// (cos(a)cos(b) + sin(a)sin(b) -> cos(a - b)), whichever is smallest.
GiNaC::ex simplest_difference(const entry& x, const comparison& c, const GiNaC::ex& difference) {
  const GiNaC::ex on = difference.subs(dynamics_of(x, c)).subs(x.hand.assumptions);
  const GiNaC::ex a = GiNaC::normal(simplify_trigonometry(on));
  const GiNaC::ex nd = GiNaC::numer_denom(a);
  GiNaC::ex num = simplify_trigonometry(nd.op(0)), den = simplify_trigonometry(nd.op(1));
  try {
    num = factor_polynomial(num);
    den = factor_polynomial(den);
  } catch (const std::exception&) {
  }
  const GiNaC::ex b = num / den;
  GiNaC::ex simplest = expression_size(b) <= expression_size(a) ? b : a;
  try {
    const GiNaC::ex nd2 = GiNaC::numer_denom(a);
    const GiNaC::ex combined = factored_if_product(combine_angles(trig_canonical(nd2.op(0))));
    const GiNaC::ex shown = combined / combine_angles(trig_canonical(nd2.op(1)));
    if (expression_size(shown) < expression_size(simplest)) simplest = shown;
  } catch (const std::exception&) {
  }
  return simplest;
}

// A difference the equation matcher measured exactly, or what it found the entry is not.
void explain_match(const equation_match& match, check_result& r) {
  switch (match.result) {
    case equation_match::kind::differs:
      r.difference = to_text(factored_if_product(match.difference));
      r.factor = to_text(match.factor);
      break;
    case equation_match::kind::no_acceleration:
      r.detail = "differs: it contains no acceleration (not an equation of motion)";
      break;
    case equation_match::kind::not_linear:
      r.detail = "differs: it is not linear in the accelerations";
      break;
    default:
      break;
  }
}

// What a comparison reads: both sides, and where they have accelerations (solved for at the
// point), the equations of motion; as one expression whose symbols are those names.
GiNaC::ex names_read(const entry& x, const comparison& c, const GiNaC::ex& difference) {
  GiNaC::lst all{c.hand, c.derived};
  if (has_accelerations(x, difference))
    for (std::size_t i = 0; i < x.m.n(); ++i) {
      all.append(x.d.forcing[i]);
      for (std::size_t j = 0; j < x.m.n(); ++j) all.append(x.d.mass_matrix(i, j));
    }
  GiNaC::ex sum = 0;
  for (const GiNaC::ex& e : all) sum += GiNaC::pow(e, 2) + 1;  // (1: never empty, never zero)
  return sum;
}

// Whether a coefficient of an asymptotic difference vanishes: simplified, or at random points in
// high precision where simplification cannot tell.
bool coefficient_vanishes(const entry& x, const GiNaC::ex& coefficient, const check_options& options) {
  if (simplify_trigonometry(GiNaC::normal(coefficient)).is_zero()) return true;
  const long saved = GiNaC::Digits;
  GiNaC::Digits = options.digits;
  std::mt19937_64 rng(20261225);
  bool zero = true;
  for (int i = 0; i < options.points && zero; ++i) {
    const GiNaC::exmap at = random_point(x.m, rng, false);
    const GiNaC::numeric v = evaluate(coefficient, at);
    zero = GiNaC::abs(v) < GiNaC::pow(GiNaC::numeric(10), GiNaC::numeric(-(options.digits - 15)));
  }
  GiNaC::Digits = saved;
  return zero;
}

// order = { eps = N }: the difference on the derived motion (with the entry's `given`, l1 =
// eps*l2), as a series in eps, must start at eps^N or later.
check_result asymptotic_verdict(const entry& x, const comparison& c, const GiNaC::ex& difference,
                                const check_options& options, check_result& r) {
  if (has_accelerations(x, difference) && !x.d.accelerations)
    throw expression_error("an asymptotic check of an expression with accelerations needs them in closed form");
  const GiNaC::symbol& eps = GiNaC::ex_to<GiNaC::symbol>(x.hand.small);
  const std::string name = eps.get_name(), order = name + "^" + std::to_string(x.order);
  const GiNaC::ex on = difference.subs(dynamics_of(x, c)).subs(x.hand.assumptions);
  GiNaC::ex polynomial;
  try {
    polynomial = GiNaC::series_to_poly(on.series(eps == 0, x.order));
  } catch (const std::exception& e) {
    throw expression_error("the difference has no series in " + name + " at 0 (" + e.what() + ")");
  }
  polynomial = GiNaC::expand(polynomial);
  for (int k = std::min(polynomial.ldegree(eps), 0); k < x.order; ++k) {
    const GiNaC::ex coefficient = polynomial.coeff(eps, k);
    if (coefficient_vanishes(x, coefficient, options)) continue;
    const GiNaC::ex term = simplify_trigonometry(GiNaC::normal(coefficient)) * GiNaC::pow(eps, k);
    r.outcome = check_result::verdict::differs;
    r.detail = "differs: the difference is of order " + name + "^" + std::to_string(k) + ", not " + order +
               " (its leading term is shown)";
    r.difference = to_text(factored_if_product(term));
    return r;
  }
  r.outcome = check_result::verdict::agrees;
  r.detail = "agrees to order " + order + " (the difference is O(" + order + "))";
  return r;
}

// The verdict of a comparison that no kind decided by itself.
check_result decide(const entry& x, const comparison& c, const check_options& options, check_result& r) {
  const GiNaC::ex difference = c.hand - c.derived;
  if (x.order > 0) return asymptotic_verdict(x, c, difference, options, r);
  if (const auto v = symbolic_verdict(x, c, difference, r)) return *v;
  const std::optional<witness_point> witness = differing_point(x, c, options, has_accelerations(x, difference));
  if (!witness) {
    r.outcome = check_result::verdict::agrees_numerically;
    r.detail = "agrees numerically (" + std::to_string(options.points) + " points, " + std::to_string(options.digits) +
               " digits)";
    return r;
  }
  r.detail = "differs";
  r.equation = c.equation;
  set_witness(r, x.m, witness->at, witness->hand, witness->derived, names_read(x, c, difference));
  const bool matched = c.match && c.match->result != equation_match::kind::undecided;
  r.difference =
      to_text(!matched && symbolic_on_dynamics(x, difference) ? simplest_difference(x, c, difference) : difference);
  if (c.match) explain_match(*c.match, r);
  return r;
}

// ---- frequencies: the normal modes about an equilibrium ----------------------------------------

// The model with other parameter values (its defaults are where linearize evaluates).
model with_parameters(const model& m, const GiNaC::exmap& at) {
  model out = m;
  for (auto& p : out.parameters) p.value = GiNaC::ex_to<GiNaC::numeric>(at.at(p.symbol)).to_double();
  return out;
}

// Whether the hand list is the modes' frequencies at these parameters, as sets: omega = sqrt(w)
// for w = omega^2 >= 0 (positive), omega^2 = w for an unstable mode.
bool frequencies_agree(const std::vector<GiNaC::ex>& hand, const small_oscillations& s, const GiNaC::exmap& at,
                       std::string& hand_text, std::string& derived_text) {
  std::vector<GiNaC::numeric> h;
  for (const auto& e : hand) h.push_back(evaluate(e, at));
  std::vector<bool> used(h.size(), false);
  bool all = true;
  std::ostringstream ht, dt;
  dt.precision(8);
  for (std::size_t k = 0; k < s.modes.size(); ++k) {
    const double w = s.modes[k].omega_squared;
    dt << (k ? ", " : "[") << (w >= 0 ? std::sqrt(w) : w);
    bool found = false;
    for (std::size_t i = 0; i < h.size() && !found; ++i) {
      if (used[i]) continue;
      const double re = h[i].real().to_double(), im = h[i].imag().to_double();
      const double square = re * re - im * im;
      const bool match =
          w >= 0 ? std::abs(im) <= 1e-12 && std::abs(re - std::sqrt(w)) <= 1e-9 * std::max(1.0, std::sqrt(w))
                 : std::abs(square - w) <= 1e-9 * std::max(1.0, std::abs(w));
      if (match) used[i] = found = true;
    }
    all = all && found;
  }
  for (std::size_t i = 0; i < h.size(); ++i) ht << (i ? ", " : "[") << number_text(h[i]);
  hand_text = ht.str() + "]";
  derived_text = dt.str() + "]";
  return all;
}

check_result check_frequencies(const model& m, const derivation& d, const std::string& value,
                               const std::vector<std::pair<std::string, std::string>>& where,
                               const std::vector<std::pair<std::string, std::string>>& about,
                               const check_options& options, check_result r) {
  std::vector<std::string> point;
  std::string about_text;
  for (const auto& [name, v] : about) {
    point.push_back(name + "=" + v);
    about_text += (about_text.empty() ? "" : ", ") + name + " = " + v;
  }
  const hand_context hand = make_hand_context(m, where, {});
  std::vector<GiNaC::ex> entries;
  for (const std::string& text : list_entries(value))
    entries.push_back(parse_with_dt(m, text, hand.table).subs(hand.local));
  const small_oscillations s = linearize(m, d, point);
  if (entries.size() != s.modes.size()) {
    r.outcome = check_result::verdict::differs;
    r.detail = "differs: it lists " + std::to_string(entries.size()) + " frequencies; the small oscillations about " +
               about_text + " have " + std::to_string(s.modes.size());
    return r;
  }
  // Exactly: each mode's closed form is one of the entries.
  std::vector<bool> used(entries.size(), false);
  bool exact = true;
  for (const normal_mode& mode : s.modes) {
    bool found = false;
    for (std::size_t i = 0; i < entries.size() && !found && mode.omega; ++i)
      if (!used[i] && simplify_trigonometry(GiNaC::normal(entries[i] - *mode.omega)).is_zero()) used[i] = found = true;
    exact = exact && found;
  }
  if (exact) {
    r.outcome = check_result::verdict::agrees;
    r.detail = "agrees: the normal-mode frequencies about " + about_text;
    return r;
  }
  // Else at the defaults and at random parameters (each a linearization of its own).
  std::mt19937_64 rng(20261224);
  const long saved = GiNaC::Digits;
  GiNaC::Digits = options.digits;
  for (int i = 0; i <= options.points; ++i) {
    GiNaC::exmap at;
    for (const auto& p : m.parameters) at[p.symbol] = GiNaC::numeric(p.value);
    if (i > 0) at = random_point(m, rng, false);
    const small_oscillations here = i == 0 ? s : linearize(with_parameters(m, at), d, point);
    std::string hand_text, derived_text;
    if (!frequencies_agree(entries, here, at, hand_text, derived_text)) {
      GiNaC::Digits = saved;
      GiNaC::exmap parameters;
      for (const auto& p : m.parameters) parameters[p.symbol] = at[p.symbol];
      r.outcome = check_result::verdict::differs;
      r.detail = "differs";
      r.point = point_text(m, parameters, 0);
      r.witness = witness_values(m, parameters, 0);
      r.hand_value = hand_text;
      r.derived_value = derived_text;
      r.difference = "the frequencies about " + about_text + " are " + derived_text;
      return r;
    }
  }
  GiNaC::Digits = saved;
  r.outcome = check_result::verdict::agrees_numerically;
  r.detail = "agrees numerically: the normal-mode frequencies about " + about_text + " at " +
             std::to_string(options.points + 1) + " parameter points";
  return r;
}

}  // namespace

check_result check_one(const model& m, const derivation& d, const events_derivation& e, const std::string& what,
                       const std::string& value, const check_options& options,
                       const std::vector<std::pair<std::string, std::string>>& where,
                       const std::vector<std::pair<std::string, std::string>>& given,
                       const std::vector<std::pair<std::string, std::string>>& about, const std::string& order_name,
                       int order) {
  check_result r;
  r.what = what;
  r.value = value;
  if (what == "frequencies") {
    try {
      return check_frequencies(m, d, value, where, about, options, r);
    } catch (const std::exception& ex) {
      r.outcome = check_result::verdict::error;
      r.detail = std::string("cannot check: ") + ex.what();
      return r;
    }
  }
  if (what == "statement") {
    r.outcome = check_result::verdict::not_checked;
    r.detail = "not checked (a statement of a kind elgen does not derive)";
    return r;
  }
  try {
    check_kind(split_what(what));
    entry x{m,
            d,
            e,
            what,
            value,
            split_what(what),
            !given.empty() || order > 0,
            make_hand_context(m, where, given, order > 0 ? order_name : "")};
    x.order = order;
    if (x.parts[0] == "jump" && x.parts.size() >= 2) place_on_the_guard(x);
    comparison c;
    if (const auto decided = make_comparison(x, c, options, r)) return *decided;
    return decide(x, c, options, r);
  } catch (const std::exception& ex) {
    r.outcome = check_result::verdict::error;
    r.detail = std::string("cannot check: ") + ex.what();
  }
  return r;
}

long coordinate_index(const model& m, const std::string& token) {
  for (std::size_t k = 0; k < m.n(); ++k)
    if (m.coordinates[k].name == token) return static_cast<long>(k);
  try {
    std::size_t used = 0;
    const long i = std::stol(token, &used);
    if (used == token.size() && i >= 1 && static_cast<std::size_t>(i) <= m.n()) return i - 1;
  } catch (const std::exception&) {
  }
  return -1;
}

std::vector<std::string> split_what(const std::string& what) {
  std::vector<std::string> parts(1);
  for (char ch : what) {
    if (ch == '.')
      parts.emplace_back();
    else
      parts.back() += ch;
  }
  return parts;
}

std::vector<check_result> check_expectations(const model& m, const derivation& d, const events_derivation& e,
                                             const check_options& options) {
  std::vector<check_result> out;
  for (const auto& x : m.expectations) {
    check_result r = check_one(m, d, e, x.what, x.value, options, x.where, x.given, x.about, x.order_name, x.order);
    r.source = x.source;
    r.location = m.file + ":" + std::to_string(x.line);
    r.note = x.note;
    r.expected_differs = x.expected_differs;
    out.push_back(std::move(r));
  }
  return out;
}

std::string check_report(const std::vector<check_result>& results, bool json) {
  std::ostringstream o;
  if (json) {
    o << "[";
    for (std::size_t i = 0; i < results.size(); ++i) {
      const auto& r = results[i];
      o << (i ? ",\n " : "\n ") << "{\"source\": " << json_string(r.source) << ", \"what\": " << json_string(r.what)
        << ", \"value\": " << json_string(r.value) << ", \"status\": " << json_string(status_name(r.outcome))
        << ", \"verdict\": " << json_string(r.detail)
        << ", \"expected_differs\": " << (r.expected_differs ? "true" : "false")
        << ", \"unexpected\": " << (r.unexpected() ? "true" : "false");
      if (!r.location.empty()) o << ", \"location\": " << json_string(r.location);
      if (!r.note.empty()) o << ", \"note\": " << json_string(r.note);
      if (!r.factor.empty()) o << ", \"factor\": " << json_string(r.factor);
      if (r.outcome == check_result::verdict::differs && !r.witness.empty()) {
        o << ", \"witness\": {\"point\": {";
        for (std::size_t k = 0; k < r.witness.size(); ++k) {
          std::ostringstream v;
          v.precision(17);
          v << r.witness[k].second;
          o << (k ? ", " : "") << json_string(r.witness[k].first) << ": " << v.str();
        }
        o << "}, \"hand\": " << json_string(r.hand_value) << ", \"derived\": " << json_string(r.derived_value)
          << ", \"difference\": " << json_string(r.difference) << "}";
      } else if (r.outcome == check_result::verdict::differs && !r.difference.empty()) {
        o << ", \"difference\": " << json_string(r.difference);  // (an asymptotic entry's leading term)
      }
      o << "}";
    }
    o << (results.empty() ? "]\n" : "\n]\n");
    return o.str();
  }
  for (const auto& r : results) {
    // An entry that cannot be checked is a mistake in the file: say where it is.
    if (r.outcome == check_result::verdict::error && !r.location.empty()) o << r.location << ": ";
    o << plain_line(r.source) << ": " << plain_line(r.what) << ": " << plain_line(r.detail);
    if (r.outcome == check_result::verdict::differs && r.expected_differs) o << " (as expected)";
    o << "\n";
    if (r.outcome == check_result::verdict::differs && !r.point.empty()) {
      o << "  at " << r.point << ":\n";
      if (r.equation)  // (the derived equation holds there: its residual is 0)
        o << "    hand-derived left - right side = " << r.hand_value << " on the derived motion (must be 0)\n";
      else
        o << "    hand-derived = " << r.hand_value << "\n    generated    = " << r.derived_value << "\n";
      if (r.factor.empty() || r.factor == "1")
        o << "    difference (hand - generated) = " << r.difference << "\n";
      else
        o << "    difference (hand - c * generated, c = " << r.factor << ") = " << r.difference << "\n";
    } else if (r.outcome == check_result::verdict::differs && !r.difference.empty()) {
      o << "  leading term of the difference (hand - generated) = " << r.difference << "\n";
    }
  }
  return o.str();
}

GiNaC::symtab check_table(const model& m) {
  GiNaC::symtab t = m.table;
  for (const auto& c : m.coordinates) t[c.name + "_ddot"] = c.q_ddot;
  for (const auto& c : m.controls) t[c.name + "_ddot"] = c.u_ddot;
  return t;
}

std::vector<std::string> list_entries(const std::string& value) {
  std::string v = value;
  while (!v.empty() && std::isspace(static_cast<unsigned char>(v.front()))) v.erase(v.begin());
  while (!v.empty() && std::isspace(static_cast<unsigned char>(v.back()))) v.pop_back();
  if (v.size() < 2 || v.front() != '[' || v.back() != ']')
    throw expression_error("frequencies are a list: \"[sqrt(g/l1), sqrt(g/l2)]\"");
  std::vector<std::string> out(1);
  int depth = 0;
  for (char c : v.substr(1, v.size() - 2)) {
    depth += (c == '(' || c == '[') ? 1 : (c == ')' || c == ']') ? -1 : 0;
    if (c == ',' && depth == 0)
      out.emplace_back();
    else
      out.back() += c;
  }
  return out;
}

}  // namespace elgen
