#include "display.hpp"

#include <algorithm>
#include <map>
#include <utility>

#include "canonical.hpp"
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
  bool operator<(const factor_rank& o) const {
    return std::tie(group, index, key) < std::tie(o.group, o.index, o.key);
  }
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
      if (it == groups.end()) groups.emplace_back(motion, rest);
      else it->second += rest;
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
      return GiNaC::factor(polynomial, GiNaC::factor_options::all).subs(back);
    } catch (const std::exception&) {
      return combined;
    }
  }

  static void collect_atoms(const GiNaC::ex& e, std::vector<GiNaC::ex>& atoms) {
    if (is_kind<GiNaC::function>(e) || is_kind<GiNaC::constant>(e)) {
      if (std::none_of(atoms.begin(), atoms.end(), [&](const GiNaC::ex& a) { return a.is_equal(e); })) atoms.push_back(e);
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
      if (is_kind<GiNaC::add>(f) && mostly_negative(f)) {
        t.coefficient = -t.coefficient;
        t.factors.push_back(GiNaC::expand(-f));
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

  static bool mostly_negative(const GiNaC::ex& sum) {
    std::size_t negative = 0;
    for (std::size_t i = 0; i < sum.nops(); ++i) {
      GiNaC::ex c = sum.op(i);
      GiNaC::numeric n = 1;
      for (const GiNaC::ex& f : product_factors(c))
        if (is_kind<GiNaC::numeric>(f)) n *= GiNaC::ex_to<GiNaC::numeric>(f);
      if (n.is_negative()) ++negative;
    }
    return 2 * negative > sum.nops();
  }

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
        if (it == by_function.end()) by_function.emplace_back(functions, rest);
        else it->second += rest;
      }
      std::vector<display_term> parts;
      for (const auto& [functions, rest] : by_function) {
        const GiNaC::ex product = simplified(rest) * functions;
        if (!product.is_zero()) parts.push_back(term_of(product));
      }
      std::stable_sort(parts.begin(), parts.end(), [&](const display_term& a, const display_term& b) {
        return printed_key(a) < printed_key(b);
      });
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

std::string print_display(const display_form& f, dialect d) {
  if (f.terms.empty()) return "0";
  const expression_printer printer(d);
  const bool latex = d == dialect::latex;
  std::string out;
  for (std::size_t i = 0; i < f.terms.size(); ++i) {
    const display_term& t = f.terms[i];
    const bool negative = t.coefficient.is_negative();
    const GiNaC::numeric magnitude = GiNaC::abs(t.coefficient);
    std::vector<std::string> parts;
    // A leading number needs no parentheses: 1/2*m*l^2 reads back as (1/2)*m*l^2.
    if (magnitude != 1 || t.factors.empty()) parts.push_back(printer.print(magnitude));
    for (const auto& factor : t.factors) parts.push_back(printer.print_factor(factor));
    std::string product;
    for (std::size_t k = 0; k < parts.size(); ++k) {
      if (k > 0) product += latex ? "\\," : "*";
      product += parts[k];
    }
    if (i == 0) out = negative ? "-" + product : product;
    else out += (negative ? " - " : " + ") + product;
  }
  return out;
}

std::string display_text(const model& m, const GiNaC::ex& e) { return print_display(make_display(m, e), dialect::ginac); }

std::string display_latex(const model& m, const GiNaC::ex& e) { return print_display(make_display(m, e), dialect::latex); }

std::string display_quotient(const model& m, const GiNaC::ex& e, dialect d) {
  const GiNaC::ex nd = GiNaC::numer_denom(GiNaC::normal(e));
  const GiNaC::ex den = nd.op(1);
  if (is_kind<GiNaC::numeric>(den)) return print_display(make_display(m, e), d);
  display_form top = make_display(m, nd.op(0)), bottom = make_display(m, den);
  // The sign in front of the fraction rather than on every term of a numerator led by a minus.
  std::string sign;
  if (!top.terms.empty() && top.terms.front().coefficient.is_negative()) {
    for (auto& t : top.terms) t.coefficient = -t.coefficient;
    sign = "-";
  }
  const std::string n = print_display(top, d), b = print_display(bottom, d);
  if (d == dialect::latex) return sign + "\\frac{" + n + "}{" + b + "}";
  const auto wrap = [](const display_form& f, const std::string& text) {
    return f.terms.size() > 1 || (!f.terms.empty() && f.terms[0].factors.size() + (f.terms[0].coefficient != 1) > 1)
               ? "(" + text + ")"
               : text;
  };
  return sign + wrap(top, n) + "/" + wrap(bottom, b);
}

}  // namespace elgen
