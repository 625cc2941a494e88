#include "display.hpp"

#include <algorithm>
#include <cctype>
#include <map>
#include <set>
#include <utility>

#include "canonical.hpp"
#include "polynomial.hpp"
#include "trig_forms.hpp"

namespace elgen {
namespace {

// The motion symbols in display order: accelerations, then velocities (coordinates, then
// controls' rates).
std::vector<GiNaC::ex> motion_symbols(const model& m) {
  std::vector<GiNaC::ex> s;
  for (const auto& c : m.coordinates) s.push_back(c.q_ddot);
  for (const auto& c : m.controls) s.push_back(c.u_ddot);
  for (const auto& c : m.coordinates) s.push_back(c.q_dot);
  for (const auto& c : m.controls) s.push_back(c.u_dot);
  return s;
}

std::vector<GiNaC::ex> terms_of(const GiNaC::ex& e) {
  std::vector<GiNaC::ex> t;
  if (is_kind<GiNaC::add>(e))
    for (std::size_t i = 0; i < e.nops(); ++i) t.push_back(e.op(i));
  else if (!e.is_zero())
    t.push_back(e);
  return t;
}

// The position of `f`'s base among the motion symbols, or -1.
int motion_index(const std::vector<GiNaC::ex>& motion, const GiNaC::ex& f) {
  const GiNaC::ex base = is_kind<GiNaC::power>(f) ? f.op(0) : f;
  for (std::size_t i = 0; i < motion.size(); ++i)
    if (base.is_equal(motion[i])) return static_cast<int>(i);
  return -1;
}

// Where a factor goes in a product: sums, parameters (model order), other symbols, functions
// and their powers, then motion symbols (their order).
struct factor_rank {
  int group;
  int index;
  std::string key;
  bool operator<(const factor_rank& o) const { return std::tie(group, index, key) < std::tie(o.group, o.index, o.key); }
};

class display_builder {
 public:
  explicit display_builder(const model& m) : motion_(motion_symbols(m)) {
    for (std::size_t i = 0; i < m.parameters.size(); ++i) parameter_index_[m.parameters[i].name] = static_cast<int>(i);
  }

  display_form build(const GiNaC::ex& e) {
    // One group per monomial in the motion symbols.
    std::vector<std::pair<GiNaC::ex, GiNaC::ex>> groups;  // (motion monomial, coefficient)
    for (const GiNaC::ex& t : terms_of(GiNaC::expand(e))) {
      GiNaC::ex motion = 1, rest = 1;
      for (const GiNaC::ex& f : product_factors(t)) (motion_index(motion_, f) >= 0 ? motion : rest) *= f;
      auto it = std::find_if(groups.begin(), groups.end(), [&](const auto& g) { return g.first.is_equal(motion); });
      if (it == groups.end())
        groups.emplace_back(motion, rest);
      else
        it->second += rest;
    }
    std::stable_sort(groups.begin(), groups.end(),
                     [&](const auto& a, const auto& b) { return monomial_rank(a.first) < monomial_rank(b.first); });
    display_form out;
    for (const auto& [motion, coefficient] : groups) add_group(out, motion, coefficient);
    return out;
  }

 private:
  // Accelerations first (by coordinate), then velocities, then terms without motion symbols.
  std::pair<int, std::string> monomial_rank(const GiNaC::ex& motion) {
    int first = static_cast<int>(motion_.size());
    for (const GiNaC::ex& f : product_factors(motion))
      if (const int i = motion_index(motion_, f); i >= 0) first = std::min(first, i);
    return {first, order_.key(motion)};
  }

  // A coefficient as a product: angles combined, common factors out. GiNaC's factor() works on
  // polynomials in symbols only, so functions stand in as symbols while it runs.
  GiNaC::ex simplified(const GiNaC::ex& c) {
    const GiNaC::ex combined = combine_angles(c);
    // The stand-in symbols are made in the atoms' canonical order: GiNaC orders symbols by
    // when they were made, and factor()'s form depends on that order (same model, same text).
    std::vector<GiNaC::ex> atoms;
    collect_atoms(combined, atoms);
    std::sort(atoms.begin(), atoms.end(),
              [&](const GiNaC::ex& a, const GiNaC::ex& b) { return order_.key(a) < order_.key(b); });
    GiNaC::exmap to_symbols, back;
    for (const GiNaC::ex& a : atoms) {
      const GiNaC::symbol s("display_atom_" + std::to_string(to_symbols.size()));
      to_symbols[a] = s;
      back[s] = a;
    }
    const GiNaC::ex polynomial = functions_as_symbols(combined, to_symbols, back);
    try {
      // Each factor expanded: factor() leaves an irreducible factor in a nested form that depends
      // on the process's term order; expanded, it is unique up to its sign (term_of fixes that).
      GiNaC::ex product = 1;
      for (const GiNaC::ex& f : product_factors(bounded_factor(polynomial, GiNaC::factor_options::all))) {
        if (is_kind<GiNaC::power>(f))
          product *= GiNaC::pow(GiNaC::expand(f.op(0)), f.op(1));
        else
          product *= GiNaC::expand(f);
      }
      return product.subs(back);
    } catch (const std::exception&) {
      return combined;
    }
  }

  static void collect_atoms(const GiNaC::ex& e, std::vector<GiNaC::ex>& atoms) {
    if (is_kind<GiNaC::function>(e) || is_kind<GiNaC::constant>(e)) {
      if (std::none_of(atoms.begin(), atoms.end(), [&](const GiNaC::ex& a) { return a.is_equal(e); }))
        atoms.push_back(e);
      return;
    }
    for (std::size_t i = 0; i < e.nops(); ++i) collect_atoms(e.op(i), atoms);
  }

  GiNaC::ex functions_as_symbols(const GiNaC::ex& e, GiNaC::exmap& to_symbols, GiNaC::exmap& back) {
    struct replacer : GiNaC::map_function {
      GiNaC::exmap& to;
      GiNaC::exmap& from;
      replacer(GiNaC::exmap& t, GiNaC::exmap& f) : to(t), from(f) {}
      GiNaC::ex operator()(const GiNaC::ex& x) override {
        if (!is_kind<GiNaC::function>(x) && !is_kind<GiNaC::constant>(x)) return x.map(*this);
        const auto it = to.find(x);
        if (it != to.end()) return it->second;
        const GiNaC::symbol s("display_atom_" + std::to_string(to.size()));
        to[x] = s;
        from[s] = x;
        return s;
      }
    } replace(to_symbols, back);
    return replace(e);
  }

  factor_rank rank(const GiNaC::ex& f) {
    const std::string key = order_.key(f);
    if (const int i = motion_index(motion_, f); i >= 0) return {5, i, key};
    if (is_kind<GiNaC::add>(f)) return {0, 0, key};
    const GiNaC::ex base = is_kind<GiNaC::power>(f) ? f.op(0) : f;
    if (is_kind<GiNaC::symbol>(base)) {
      const auto it = parameter_index_.find(GiNaC::ex_to<GiNaC::symbol>(base).get_name());
      if (it != parameter_index_.end()) return {1, it->second, key};
      return {2, 0, key};
    }
    if (is_kind<GiNaC::constant>(base)) return {1, -1, key};
    return {3, 0, key};
  }

  // A product split into its number and its other factors, a negative-looking sum turned over
  // (-m1 - m2 -> -(m1 + m2)), the factors in display order.
  display_term term_of(const GiNaC::ex& product) {
    display_term t;
    for (const GiNaC::ex& f : product_factors(product)) {
      if (is_kind<GiNaC::numeric>(f)) {
        t.coefficient *= GiNaC::ex_to<GiNaC::numeric>(f);
        continue;
      }
      // A sum with most terms negative, or as many negative as positive and its canonical first
      // term negative, is written with the sign in front.
      if (is_kind<GiNaC::add>(f) && (mostly_negative(f) || (!mostly_positive(f) && leads_negative(f, order_)))) {
        t.coefficient = -t.coefficient;
        t.factors.push_back(GiNaC::expand(-f));
        continue;
      }
      // An odd power of a sum with the sum's canonical sign (GiNaC picks one by its own term
      // order, which varies between processes); even powers the printer orients.
      if (is_kind<GiNaC::power>(f) && is_kind<GiNaC::add>(f.op(0)) && is_kind<GiNaC::numeric>(f.op(1)) &&
          GiNaC::ex_to<GiNaC::numeric>(f.op(1)).is_odd() && leads_negative(f.op(0), order_)) {
        t.coefficient = -t.coefficient;
        t.factors.push_back(GiNaC::power(GiNaC::expand(-f.op(0)), f.op(1)).hold());
        continue;
      }
      t.factors.push_back(f);
    }
    std::stable_sort(t.factors.begin(), t.factors.end(),
                     [&](const GiNaC::ex& a, const GiNaC::ex& b) { return rank(a) < rank(b); });
    return t;
  }

  // A number, a parameter or a power of one.
  bool is_parameter_factor(const GiNaC::ex& f) const {
    if (is_kind<GiNaC::numeric>(f)) return true;
    const GiNaC::ex base = is_kind<GiNaC::power>(f) ? f.op(0) : f;
    return is_kind<GiNaC::symbol>(base) && parameter_index_.count(GiNaC::ex_to<GiNaC::symbol>(base).get_name()) > 0;
  }

  static std::size_t negative_terms(const GiNaC::ex& sum) {
    std::size_t negative = 0;
    for (std::size_t i = 0; i < sum.nops(); ++i) {
      GiNaC::numeric n = 1;
      for (const GiNaC::ex& f : product_factors(sum.op(i)))
        if (is_kind<GiNaC::numeric>(f)) n *= GiNaC::ex_to<GiNaC::numeric>(f);
      if (n.is_negative()) ++negative;
    }
    return negative;
  }
  static bool mostly_negative(const GiNaC::ex& sum) { return 2 * negative_terms(sum) > sum.nops(); }
  static bool mostly_positive(const GiNaC::ex& sum) { return 2 * negative_terms(sum) < sum.nops(); }

  void add_group(display_form& out, const GiNaC::ex& motion, const GiNaC::ex& coefficient) {
    const GiNaC::ex c = simplified(coefficient);
    if (c.is_zero()) return;
    // Without motion symbols a sum is written out term by term, grouped by its functions
    // (g l1 m1 cos theta1 + g l1 m2 cos theta1 -> (m1 + m2) g l1 cos theta1); with them it
    // stays one factor.
    if (motion.is_equal(1) && term_count(coefficient) > 1) {
      std::vector<std::pair<GiNaC::ex, GiNaC::ex>> by_function;  // (functions, their coefficient)
      for (const GiNaC::ex& t : terms_of(GiNaC::expand(combine_angles(coefficient)))) {
        GiNaC::ex functions = 1, rest = 1;
        for (const GiNaC::ex& f : product_factors(t)) (is_parameter_factor(f) ? rest : functions) *= f;
        auto it = std::find_if(by_function.begin(), by_function.end(),
                               [&](const auto& g) { return g.first.is_equal(functions); });
        if (it == by_function.end())
          by_function.emplace_back(functions, rest);
        else
          it->second += rest;
      }
      std::vector<display_term> parts;
      for (const auto& [functions, rest] : by_function) {
        const GiNaC::ex product = simplified(rest) * functions;
        if (!product.is_zero()) parts.push_back(term_of(product));
      }
      std::stable_sort(parts.begin(), parts.end(),
                       [&](const display_term& a, const display_term& b) { return printed_key(a) < printed_key(b); });
      for (auto& p : parts) out.terms.push_back(std::move(p));
      return;
    }
    out.terms.push_back(term_of(c * motion));
  }

  std::string printed_key(const display_term& t) {
    std::string k;
    for (const auto& f : t.factors) k += order_.key(f) + "|";
    return k;
  }

  std::vector<GiNaC::ex> motion_;
  std::map<std::string, int> parameter_index_;
  canonical_order order_;
};

}  // namespace

GiNaC::ex display_form::value() const {
  GiNaC::ex sum = 0;
  for (const auto& t : terms) {
    GiNaC::ex product = t.coefficient;
    for (const auto& f : t.factors) product *= f;
    sum += product;
  }
  return sum;
}

display_form make_display(const model& m, const GiNaC::ex& e) { return display_builder(m).build(e); }

namespace {

// A term's product in LaTeX, as books write it: where factors have negative powers, they go under
// one fraction bar with the number's denominator: -\frac{l_2\,\Omega}{l_1\,(m_1 + m_2)}.
std::string latex_term(const expression_printer& printer, const GiNaC::numeric& magnitude,
                       const std::vector<GiNaC::ex>& factors) {
  const auto product = [](const std::vector<std::string>& parts) {
    std::string out;
    for (std::size_t k = 0; k < parts.size(); ++k) out += (k > 0 ? "\\," : "") + parts[k];
    return out;
  };
  std::vector<std::string> top, bottom;
  std::vector<GiNaC::ex> denominators;
  for (const auto& f : factors) {
    if (const std::optional<GiNaC::ex> d = denominator_of(f))
      denominators.push_back(*d);
    else
      top.push_back(printer.print_factor(f));
  }
  // A leading number needs no parentheses: 1/2*m*l^2 reads back as (1/2)*m*l^2.
  if (denominators.empty() || !magnitude.is_rational()) {
    if (magnitude != 1 || factors.empty()) top.insert(top.begin(), printer.print(magnitude));
    if (denominators.empty()) return product(top);
  } else {
    if (magnitude.numer() != 1) top.insert(top.begin(), printer.print(GiNaC::numeric(magnitude.numer())));
    if (magnitude.denom() != 1) bottom.push_back(printer.print(GiNaC::numeric(magnitude.denom())));
  }
  // A lone denominator needs no parentheses under the bar; several are factors of a product.
  const bool lone = denominators.size() == 1 && bottom.empty();
  for (const auto& f : denominators) bottom.push_back(lone ? printer.print(f) : printer.print_factor(f));
  return "\\frac{" + (top.empty() ? std::string("1") : product(top)) + "}{" + product(bottom) + "}";
}

}  // namespace

std::string print_display(const display_form& f, dialect d) {
  if (f.terms.empty()) return "0";
  const expression_printer printer(d);
  // A lone sum needs no parentheses: length+ = l - h.
  if (f.terms.size() == 1 && f.terms[0].coefficient == 1 && f.terms[0].factors.size() == 1 &&
      is_kind<GiNaC::add>(f.terms[0].factors[0]))
    return printer.print(f.terms[0].factors[0]);
  const bool latex = d == dialect::latex;
  std::string out;
  for (std::size_t i = 0; i < f.terms.size(); ++i) {
    const display_term& t = f.terms[i];
    const bool negative = t.coefficient.is_negative();
    const GiNaC::numeric magnitude = GiNaC::abs(t.coefficient);
    std::string product = latex ? latex_term(printer, magnitude, t.factors) : "";
    if (!latex) {
      std::vector<std::string> parts;
      // A leading number needs no parentheses: 1/2*m*l^2 reads back as (1/2)*m*l^2.
      if (magnitude != 1 || t.factors.empty()) parts.push_back(printer.print(magnitude));
      for (const auto& factor : t.factors) parts.push_back(printer.print_factor(factor));
      for (std::size_t k = 0; k < parts.size(); ++k) product += (k > 0 ? "*" : "") + parts[k];
    }
    if (i == 0)
      out = negative ? "-" + product : product;
    else
      out += (negative ? " - " : " + ") + product;
  }
  return out;
}

std::string display_text(const model& m, const GiNaC::ex& e) {
  return print_display(make_display(m, e), dialect::ginac);
}

std::string display_latex(const model& m, const GiNaC::ex& e) {
  return print_display(make_display(m, e), dialect::latex);
}

namespace {

// Numerator and denominator of a quotient in display form, the sign taken out (true: negative);
// the denominator as common factors times a sum (l1 (m1 + m2 - m2 sin^2 theta1 sin^2 theta2)).
struct quotient_forms {
  display_form top, bottom;
  std::vector<GiNaC::ex> bottom_common;  // factors of every term of the denominator, taken out
  bool negative = false;
  bool is_quotient = false;
};

void negate(display_form& f) {
  for (auto& t : f.terms) t.coefficient = -t.coefficient;
}

// Takes the factors every term shares out of the form (only when it has several terms).
std::vector<GiNaC::ex> take_common_factors(display_form& f) {
  std::vector<GiNaC::ex> common;
  if (f.terms.size() < 2) return common;
  for (const GiNaC::ex& candidate : std::vector<GiNaC::ex>(f.terms[0].factors)) {
    const bool everywhere = std::all_of(f.terms.begin(), f.terms.end(), [&](const display_term& t) {
      return std::any_of(t.factors.begin(), t.factors.end(), [&](const GiNaC::ex& x) { return x.is_equal(candidate); });
    });
    if (!everywhere) continue;
    common.push_back(candidate);
    for (auto& t : f.terms) {
      const auto it =
          std::find_if(t.factors.begin(), t.factors.end(), [&](const GiNaC::ex& x) { return x.is_equal(candidate); });
      t.factors.erase(it);
    }
  }
  return common;
}

// How many factors of a term read the state (coordinates, velocities, controls, time).
std::size_t state_factors(const model& m, const display_term& t) {
  std::size_t n = 0;
  for (const GiNaC::ex& f : t.factors) {
    bool state = f.has(m.t);
    for (const auto& c : m.coordinates) state = state || f.has(c.q) || f.has(c.q_dot);
    for (const auto& c : m.controls) state = state || f.has(c.u) || f.has(c.u_dot);
    n += state ? 1 : 0;
  }
  return n;
}

// The least common multiple of the denominators of the numbers in front of e's terms.
GiNaC::numeric denominators_lcm(const GiNaC::ex& e) {
  GiNaC::numeric l = 1;
  const GiNaC::ex x = GiNaC::expand(e);
  for (const GiNaC::ex& t : terms_of(x))
    for (const GiNaC::ex& f : product_factors(t))
      if (is_kind<GiNaC::numeric>(f)) l = GiNaC::lcm(l, GiNaC::ex_to<GiNaC::numeric>(f).denom());
  return l;
}

// Numerator and denominator as they are, or with products of sines and cosines linearized
// (m1 + m2 sin^2(theta1 - theta2) -> (2 m1 + m2 - m2 cos(2 theta1 - 2 theta2))/2, the 2 then
// cleared from both): whichever prints shorter.
std::pair<GiNaC::ex, GiNaC::ex> shortest_quotient(const model& m, const GiNaC::ex& top, const GiNaC::ex& bottom) {
  GiNaC::ex lin_top = linearize_angles(top), lin_bottom = linearize_angles(bottom);
  const GiNaC::numeric clear = GiNaC::lcm(denominators_lcm(lin_top), denominators_lcm(lin_bottom));
  lin_top = GiNaC::expand(clear * lin_top);
  lin_bottom = GiNaC::expand(clear * lin_bottom);
  const auto length = [&](const GiNaC::ex& a, const GiNaC::ex& b) {
    return print_display(make_display(m, a), dialect::ginac).size() +
           print_display(make_display(m, b), dialect::ginac).size();
  };
  if (length(lin_top, lin_bottom) < length(top, bottom)) return {lin_top, lin_bottom};
  return {top, bottom};
}

quotient_forms quotient_of(const model& m, const GiNaC::ex& e) {
  quotient_forms q;
  const GiNaC::ex nd = GiNaC::numer_denom(GiNaC::normal(e));
  if (is_kind<GiNaC::numeric>(nd.op(1))) {
    q.top = make_display(m, e);
    return q;
  }
  q.is_quotient = true;
  const auto [top, bottom] = shortest_quotient(m, nd.op(0), nd.op(1));
  q.top = make_display(m, top);
  q.bottom = make_display(m, bottom);
  q.bottom_common = take_common_factors(q.bottom);
  // normal() orients the pair by its own term order, which varies between processes: fix it by
  // the display instead. The denominator's terms with the fewest state factors go first and the
  // first is positive ((m1 + m2) l1 - m2 l1 sin^2 ..., as a book writes it); the sign in front.
  std::stable_sort(q.bottom.terms.begin(), q.bottom.terms.end(), [&](const display_term& a, const display_term& b) {
    return state_factors(m, a) < state_factors(m, b);
  });
  if (!q.bottom.terms.empty() && q.bottom.terms.front().coefficient.is_negative()) {
    negate(q.bottom);
    negate(q.top);
  }
  if (!q.top.terms.empty() && q.top.terms.front().coefficient.is_negative()) {
    negate(q.top);
    q.negative = true;
  }
  return q;
}

// The denominator printed: its common factors, then its sum in parentheses.
std::string print_bottom(const quotient_forms& q, dialect d) {
  if (q.bottom_common.empty()) return print_display(q.bottom, d);
  const expression_printer printer(d);
  const bool latex = d == dialect::latex;
  std::string out;
  for (const GiNaC::ex& f : q.bottom_common) out += (out.empty() ? "" : latex ? "\\," : "*") + printer.print_factor(f);
  const std::string sum = print_display(q.bottom, d);
  if (q.bottom.terms.size() == 1 && q.bottom.terms[0].factors.empty() && q.bottom.terms[0].coefficient == 1) return out;
  return out + (latex ? "\\left(" + sum + "\\right)" : "*(" + sum + ")");
}

bool needs_parentheses(const display_form& f) {
  return f.terms.size() > 1 || (!f.terms.empty() && f.terms[0].factors.size() + (f.terms[0].coefficient != 1) > 1) ||
         (f.terms.size() == 1 && f.terms[0].factors.size() == 1 && is_kind<GiNaC::add>(f.terms[0].factors[0]));
}

// A term wider than `width`: its widest sum factor over aligned lines of its own.
std::string broken_term(const model& m, const display_term& t, std::size_t width) {
  const expression_printer printer(dialect::latex);
  std::size_t widest = t.factors.size(), best = 0;
  for (std::size_t k = 0; k < t.factors.size(); ++k) {
    if (!is_kind<GiNaC::add>(t.factors[k])) continue;
    const std::size_t w = latex_width(printer.print(t.factors[k]));
    if (w > best) best = w, widest = k;
  }
  std::string out;
  const GiNaC::numeric magnitude = GiNaC::abs(t.coefficient);
  if (magnitude != 1 || t.factors.empty()) out = printer.print(magnitude);
  for (std::size_t k = 0; k < t.factors.size(); ++k) {
    const std::string f = k == widest
                              ? "\\left(" + display_block(m, t.factors[k], width > 24 ? width - 16 : 8) + "\\right)"
                              : printer.print_factor(t.factors[k]);
    out += (out.empty() ? "" : "\\,") + f;
  }
  return out;
}

// The terms of a form in LaTeX, each after the first with its sign: {"a", "+ b", "- c"}; with a
// model and a width, a term wider than the width has its widest sum broken inside it.
std::vector<std::string> latex_terms(const display_form& f, const model* m = nullptr, std::size_t width = 0) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < f.terms.size(); ++i) {
    display_form one;
    one.terms.push_back(f.terms[i]);
    const bool negative = f.terms[i].coefficient.is_negative();
    if (negative) one.terms[0].coefficient = -one.terms[0].coefficient;
    std::string body = print_display(one, dialect::latex);
    if (m && width > 0 && latex_width(body) > width) body = broken_term(*m, one.terms[0], width);
    out.push_back(i == 0 ? (negative ? "-" : "") + body : (negative ? "- " : "+ ") + body);
  }
  if (out.empty()) out.push_back("0");
  return out;
}

// Lines of at most `width` typeset characters from the terms (a term wider than that is a line).
std::vector<std::string> fill_lines(const std::vector<std::string>& terms, std::size_t first_width, std::size_t width) {
  std::vector<std::string> lines;
  std::string line;
  for (const auto& t : terms) {
    const std::size_t budget = lines.empty() ? first_width : width;
    if (!line.empty() && latex_width(line) + 1 + latex_width(t) > budget) {
      lines.push_back(line);
      line.clear();
    }
    line += (line.empty() ? "" : " ") + t;
  }
  lines.push_back(line);
  return lines;
}

// The lines as an aligned environment: the first after `lead` (e.g. "L ={}"), the others indented.
std::string aligned(const std::string& lead, const std::vector<std::string>& lines, const std::string& tail) {
  std::string out = "\\begin{aligned}" + lead + "& " + lines[0];
  for (std::size_t i = 1; i < lines.size(); ++i) out += " \\\\\n  &\\quad " + lines[i];
  return out + tail + "\\end{aligned}";
}

}  // namespace

std::string display_quotient(const model& m, const GiNaC::ex& e, dialect d) {
  const quotient_forms q = quotient_of(m, e);
  if (!q.is_quotient) return print_display(q.top, d);
  const std::string sign = q.negative ? "-" : "";
  const std::string n = print_display(q.top, d), b = print_bottom(q, d);
  if (d == dialect::latex) return sign + "\\frac{" + n + "}{" + b + "}";
  const bool wrap_bottom = needs_parentheses(q.bottom) || !q.bottom_common.empty();
  return sign + (needs_parentheses(q.top) ? "(" + n + ")" : n) + "/" + (wrap_bottom ? "(" + b + ")" : b);
}

std::size_t latex_width(const std::string& latex) {
  static const std::set<std::string> silent = {"frac", "tfrac", "dot",   "ddot", "mathrm", "left",   "right",
                                               "Bigl", "Bigr",  "begin", "end",  "quad",   "aligned"};
  std::size_t width = 0;
  for (std::size_t i = 0; i < latex.size();) {
    const char c = latex[i];
    if (c == '\\') {
      std::size_t j = i + 1;
      while (j < latex.size() && std::isalpha(static_cast<unsigned char>(latex[j]))) ++j;
      const std::string name = latex.substr(i + 1, j - i - 1);
      if (name.empty()) {
        j = std::min(j + 1, latex.size());  // \, \; \\ and the like
      } else if (name == "begin" || name == "end") {
        const std::size_t close = latex.find('}', j);
        j = close == std::string::npos ? latex.size() : close + 1;  // the environment's name
      } else if (!silent.count(name)) {
        width += (name.size() >= 3 && std::islower(static_cast<unsigned char>(name[0])) &&
                  std::string("sin cos tan exp log sinh cosh tanh").find(name) != std::string::npos)
                     ? name.size()
                     : 1;
      }
      i = j;
      continue;
    }
    if (c != '{' && c != '}' && c != '^' && c != '_' && c != '&' &&
        !(static_cast<unsigned char>(c) & 0x80 && (static_cast<unsigned char>(c) & 0x40) == 0))
      ++width;
    ++i;
  }
  return width;
}

std::string display_equation(const model& m, const std::string& lhs, const GiNaC::ex& e, std::size_t width) {
  const display_form f = make_display(m, e);
  const std::vector<std::string> terms = latex_terms(f, &m, width - 4);
  std::string one_line;
  for (const auto& t : terms) one_line += (one_line.empty() ? "" : " ") + t;
  const std::string whole = lhs.empty() ? one_line + " = 0" : lhs + " = " + one_line;
  if (latex_width(whole) <= width || terms.size() == 1) return whole;
  if (lhs.empty()) return aligned("", fill_lines(terms, width, width - 4), " = 0");
  return aligned(lhs + " ={}", fill_lines(terms, width - latex_width(lhs) - 2, width - 4), "");
}

std::string display_block(const model& m, const GiNaC::ex& e, std::size_t width) {
  const std::vector<std::string> terms = latex_terms(make_display(m, e), &m, width);
  std::string one_line;
  for (const auto& t : terms) one_line += (one_line.empty() ? "" : " ") + t;
  if (latex_width(one_line) <= width || terms.size() == 1) return one_line;
  return aligned("", fill_lines(terms, width, width - 4), "");
}

std::string display_quotient_equation(const model& m, const std::string& lhs, const GiNaC::ex& e, std::size_t width) {
  const quotient_forms q = quotient_of(m, e);
  if (!q.is_quotient) return display_equation(m, lhs, e, width);
  const std::string whole = lhs + " = " + display_quotient(m, e, dialect::latex);
  if (latex_width(whole) <= width) return whole;
  // 1/denominator in front, then the numerator's terms over as many lines as they need.
  const std::string front =
      std::string(q.negative ? "-" : "") + "\\frac{1}{" + print_bottom(q, dialect::latex) + "}\\Bigl[";
  const std::vector<std::string> terms = latex_terms(q.top, &m, width - 4);
  const std::size_t used = latex_width(lhs + front) + 2;
  std::vector<std::string> lines;
  if (used + 20 > width || used + latex_width(terms.front()) > width) {
    // 1/denominator on a line of its own: no room for a term beside it.
    lines = fill_lines(terms, width - 4, width - 4);
    lines.insert(lines.begin(), front);
  } else {
    lines = fill_lines(terms, width - used, width - 4);
    lines[0] = front + lines[0];
  }
  return aligned(lhs + " ={}", lines, "\\Bigr]");
}

}  // namespace elgen
