#include "cse.hpp"

#include <algorithm>
#include <map>
#include <set>

#include "canonical.hpp"
#include "polynomial.hpp"

namespace elgen {
namespace {

bool is_atom(const GiNaC::ex& e) {
  return is_kind<GiNaC::symbol>(e) || is_kind<GiNaC::numeric>(e) || is_kind<GiNaC::constant>(e);
}

// −x, 2*x, x/3: a numeric coefficient times an atom is no work worth naming.
bool is_trivial(const GiNaC::ex& e) {
  if (is_atom(e)) return true;
  if (is_kind<GiNaC::mul>(e) && e.nops() == 2)
    return (is_kind<GiNaC::numeric>(e.op(1)) && is_atom(e.op(0))) ||
           (is_kind<GiNaC::numeric>(e.op(0)) && is_atom(e.op(1)));
  return false;
}

using ex_count = std::map<GiNaC::ex, std::size_t, GiNaC::ex_is_less>;

// Sums rewritten to need fewer operations: a greedy multivariate Horner scheme (the factor in
// most terms goes out first, ties by canonical order), then the factors common to every term of
// a sum go out too, so a*c*S + b*d*S becomes S*(a*c + b*d).
// Every sum that ends up inside a product, power or function becomes a named temporary with
// its canonical sign (leads_negative): GiNaC would otherwise choose the sign and numeric content
// of a sum inside a product by its per-process term order. Decisions depend on the mathematics
// and the canonical order only, so the result is the same in every process.
class sum_factorer {
 public:
  sum_factorer(canonical_order& order, std::string prefix) : order_(order), prefix_(std::move(prefix)) {}

  GiNaC::ex operator()(const GiNaC::ex& e) {
    if (is_kind<GiNaC::add>(e)) return sum(e);  // a top-level sum stays a sum
    return factored(e);
  }

  // The temporaries standing for sums, in creation order (each uses only earlier ones).
  const std::vector<std::pair<GiNaC::symbol, GiNaC::ex>>& definitions() const { return definitions_; }

 private:
  std::vector<GiNaC::ex> operands(const GiNaC::ex& e) {
    std::vector<GiNaC::ex> out;
    for (std::size_t i : order_.operand_order(e)) out.push_back(e.op(i));
    return out;
  }

  // A sum, Horner-factored, as a sum (not named).
  GiNaC::ex sum(const GiNaC::ex& e) {
    const auto done = sums_.find(e);
    if (done != sums_.end()) return done->second;
    const GiNaC::ex out = horner(operands(e), 0);
    sums_.emplace(e, out);
    return out;
  }

  // ±t for a sum (t a named temporary), the expression itself otherwise.
  GiNaC::ex named(const GiNaC::ex& x) {
    if (!is_kind<GiNaC::add>(x)) return x;
    return temporary(x, leads_negative(x, order_));
  }

  // ±t for a product (a factored denominator), t a temporary with a positive numeric factor:
  // the sign GiNaC gave the sum the product came from must not show.
  GiNaC::ex named_product(const GiNaC::ex& x) {
    const GiNaC::ex last = x.op(x.nops() - 1);
    return temporary(x, is_kind<GiNaC::numeric>(last) && GiNaC::ex_to<GiNaC::numeric>(last).is_negative());
  }

  // t for x, or -t for -x when `flip`: one temporary per value.
  GiNaC::ex temporary(const GiNaC::ex& x, bool flip) {
    const GiNaC::ex value = flip ? GiNaC::ex(-x) : x;
    auto it = names_.find(value);
    if (it == names_.end()) {
      GiNaC::symbol t(prefix_ + std::to_string(definitions_.size()));
      definitions_.emplace_back(t, value);
      it = names_.emplace(value, t).first;
    }
    return flip ? GiNaC::ex(-it->second) : GiNaC::ex(it->second);
  }

  // Any expression inside a product, power or function: its sums factored and named.
  GiNaC::ex factored(const GiNaC::ex& e) {
    if (is_atom(e)) return e;
    const auto done = memo_.find(e);
    if (done != memo_.end()) return done->second;
    GiNaC::ex out;
    if (is_kind<GiNaC::add>(e)) {
      out = named(sum(e));
    } else if (is_kind<GiNaC::mul>(e)) {
      out = 1;
      for (const auto& f : operands(e)) out *= factored(f);
    } else if (is_kind<GiNaC::power>(e)) {
      const GiNaC::ex& base = e.op(0);
      const GiNaC::ex& exponent = e.op(1);
      if (is_kind<GiNaC::add>(base) && is_kind<GiNaC::numeric>(exponent) &&
          GiNaC::ex_to<GiNaC::numeric>(exponent).is_negative()) {
        // 1/(c x S): the factored denominator is one temporary, so that GiNaC does not spread
        // the power over its factors (one division instead of one per factor).
        const GiNaC::ex b = sum(base);
        out = GiNaC::pow(is_kind<GiNaC::mul>(b) ? named_product(b) : named(b), exponent);
      } else {
        out = GiNaC::pow(factored(base), exponent);
      }
    } else if (is_kind<GiNaC::function>(e)) {
      GiNaC::exvector args;
      for (std::size_t i = 0; i < e.nops(); ++i) args.push_back(e.op(i));
      GiNaC::exvector done_args(args.size());
      for (std::size_t i : order_.operand_order(e)) done_args[i] = factored(args[i]);
      struct replace : GiNaC::map_function {
        const GiNaC::exvector& ops;
        std::size_t next = 0;
        explicit replace(const GiNaC::exvector& o) : ops(o) {}
        GiNaC::ex operator()(const GiNaC::ex&) override { return ops[next++]; }
      } r(done_args);
      out = e.map(r);
    } else {
      out = e;
    }
    memo_.emplace(e, out);
    return out;
  }

  GiNaC::ex plain_sum(const std::vector<GiNaC::ex>& terms) {
    GiNaC::ex s = 0;
    for (const auto& t : terms) s += factored(t);
    return s;
  }

  // A term of a sum being factored: the factors with positive integer exponents, as indices into
  // the sum's atoms (sorted by index) with their exponents, and the rest (the numeric
  // coefficient and any other factor, x^(-1) or sqrt(x)). Factors going out only change the
  // exponents; GiNaC builds a term again at the leaves only.
  struct entry {
    GiNaC::ex rest;
    monomial factors;  // (atom index, exponent), sorted by index
  };

  // The atoms (factor bases) of the sum being factored.
  struct atoms {
    std::vector<GiNaC::ex> base;
    std::map<GiNaC::ex, std::uint32_t, GiNaC::ex_is_less> index;
    std::uint32_t of(const GiNaC::ex& b) {
      const auto [it, added] = index.emplace(b, static_cast<std::uint32_t>(base.size()));
      if (added) base.push_back(b);
      return it->second;
    }
  };

  GiNaC::ex horner(const std::vector<GiNaC::ex>& terms, int depth) {
    atoms a;
    std::vector<entry> entries;
    entries.reserve(terms.size());
    for (const auto& t : terms) {
      entry e{1, {}};
      auto add = [&](const GiNaC::ex& f) {
        if (is_kind<GiNaC::power>(f)) {
          const GiNaC::ex x = f.op(1);
          if (is_kind<GiNaC::numeric>(x) && GiNaC::ex_to<GiNaC::numeric>(x).is_pos_integer())
            e.factors.emplace_back(a.of(f.op(0)), GiNaC::ex_to<GiNaC::numeric>(x).to_int());
          else
            e.rest *= f;
        } else if (is_kind<GiNaC::numeric>(f)) {
          e.rest *= f;
        } else {
          e.factors.emplace_back(a.of(f), 1);
        }
      };
      if (is_kind<GiNaC::mul>(t))
        for (std::size_t i = 0; i < t.nops(); ++i) add(t.op(i));
      else
        add(t);
      std::sort(e.factors.begin(), e.factors.end());
      // GiNaC merges equal bases in a product; should one appear twice, its exponents add up.
      monomial merged;
      for (const auto& f : e.factors)
        if (!merged.empty() && merged.back().first == f.first)
          merged.back().second += f.second;
        else
          merged.push_back(f);
      e.factors = std::move(merged);
      entries.push_back(std::move(e));
    }
    return horner(a, std::move(entries), depth);
  }

  GiNaC::ex term(const atoms& a, const entry& e) {
    GiNaC::exvector f{e.rest};
    for (const auto& [i, power] : e.factors) f.push_back(GiNaC::pow(a.base[i], power));
    return GiNaC::mul(f);
  }

  GiNaC::ex plain_sum(const atoms& a, const std::vector<entry>& entries) {
    GiNaC::exvector terms;
    for (const auto& e : entries) terms.push_back(factored(term(a, e)));
    return GiNaC::add(terms);
  }

  GiNaC::ex horner(atoms& a, std::vector<entry> entries, int depth) {
    if (entries.size() < 2 || depth > 64) return plain_sum(a, entries);
    std::vector<std::size_t> count(a.base.size(), 0);
    for (const auto& e : entries)
      for (const auto& f : e.factors) ++count[f.first];
    std::size_t best = a.base.size(), best_count = 1;
    for (std::size_t i = 0; i < count.size(); ++i) {
      const std::size_t n = count[i];
      if (n < 2 || n < best_count) continue;
      if (n > best_count || best == a.base.size() || order_.less(a.base[i], a.base[best])) {
        best = i;
        best_count = n;
      }
    }
    if (best == a.base.size()) return plain_sum(a, entries);
    std::vector<entry> with, without;
    for (auto& e : entries) {
      const auto it =
          std::lower_bound(e.factors.begin(), e.factors.end(), std::make_pair(static_cast<std::uint32_t>(best), 0),
                           [](const auto& x, const auto& y) { return x.first < y.first; });
      if (it == e.factors.end() || it->first != best) {
        without.push_back(std::move(e));
        continue;
      }
      if (--it->second == 0) e.factors.erase(it);
      with.push_back(std::move(e));
    }
    // The terms with the factor: a common factor of all of them goes out as well.
    GiNaC::ex product = factored(a.base[best]) * factor_out_common(a, std::move(with), depth);
    if (without.empty()) return product;
    const GiNaC::ex rest = horner(a, std::move(without), depth + 1);
    // product + rest: when every term shares a factor (a named sum, typically), it goes out.
    const GiNaC::ex total = product + rest;
    if (!is_kind<GiNaC::add>(total)) return total;
    std::vector<GiNaC::ex> parts;
    for (std::size_t i : order_.operand_order(total)) parts.push_back(total.op(i));
    const factor_powers common = common_factors(parts);
    if (common.empty()) return total;
    GiNaC::ex factor = 1, inner = 0;
    for (const auto& [b, power] : common) factor *= GiNaC::pow(b, power);
    for (const auto& part : parts) inner += part / factor;
    return factor * named(inner);
  }

  // Σ terms as F * Σ (terms / F) with F the factors every term has, the inner sum named.
  GiNaC::ex factor_out_common(atoms& a, std::vector<entry> entries, int depth) {
    if (entries.size() < 2) return plain_sum(a, entries);
    monomial common = entries.front().factors;
    for (std::size_t k = 1; k < entries.size() && !common.empty(); ++k)
      common = common_factors(common, entries[k].factors);
    // Factors in canonical order: the order factored() meets them decides the numbering of
    // named sums.
    std::sort(common.begin(), common.end(),
              [&](const auto& x, const auto& y) { return order_.less(a.base[x.first], a.base[y.first]); });
    GiNaC::ex outside = 1;
    for (const auto& [i, power] : common) outside *= GiNaC::pow(factored(a.base[i]), power);
    for (auto& e : entries) {
      for (const auto& [i, power] : common) {
        const auto it = std::lower_bound(e.factors.begin(), e.factors.end(), std::make_pair(i, 0),
                                         [](const auto& x, const auto& y) { return x.first < y.first; });
        if ((it->second -= power) == 0) e.factors.erase(it);
      }
    }
    return outside * named(horner(a, std::move(entries), depth + 1));
  }

  canonical_order& order_;
  std::string prefix_;
  std::map<GiNaC::ex, GiNaC::ex, GiNaC::ex_is_less> memo_, sums_;
  std::map<GiNaC::ex, GiNaC::symbol, GiNaC::ex_is_less> names_;
  std::vector<std::pair<GiNaC::symbol, GiNaC::ex>> definitions_;
};

class eliminator {
 public:
  eliminator(std::string prefix, canonical_order& order) : prefix_(std::move(prefix)), order_(order) {}

  void count(const GiNaC::ex& e) {
    if (is_atom(e)) return;
    if (++counts_[e] > 1) return;                               // its children were counted on the first visit
    for (std::size_t i = 0; i < e.nops(); ++i) count(e.op(i));  // counts need no order
    // The printer writes x^2 as x*x: a compound base must be named.
    if (is_kind<GiNaC::power>(e) && !is_atom(e.op(0))) must_name_.insert({e.op(0), true});
    // A function's compound argument is named for readability.
    if (is_kind<GiNaC::function>(e))
      for (std::size_t i = 0; i < e.nops(); ++i)
        if (!is_trivial(e.op(i))) must_name_.insert({e.op(i), true});
  }

  GiNaC::ex rewrite(const GiNaC::ex& e) {
    if (is_atom(e)) return e;
    const auto done = named_.find(e);
    if (done != named_.end()) return done->second;
    GiNaC::ex rebuilt = e;
    if (e.nops() > 0) {
      // Operands are visited in canonical order, so temporaries are numbered the same way in
      // every process.
      GiNaC::exvector ops(e.nops());
      bool changed = false;
      for (std::size_t i : order_.operand_order(e)) {
        ops[i] = rewrite(e.op(i));
        changed = changed || !ops[i].is_equal(e.op(i));
      }
      if (changed) rebuilt = rebuild(e, ops);
    }
    const bool shared = counts_[e] > 1 || is_kind<GiNaC::function>(e) || must_name_.count(e);
    if (!shared || is_trivial(e)) return rebuilt;
    GiNaC::symbol s(prefix_ + std::to_string(result_.temporaries.size()));
    // A sum is named with its canonical sign (see leads_negative): s = −X and X -> −s.
    const bool flip = is_kind<GiNaC::add>(rebuilt) && leads_negative(rebuilt, order_);
    result_.temporaries.emplace_back(s, flip ? GiNaC::ex(-rebuilt) : rebuilt);
    const GiNaC::ex replacement = flip ? GiNaC::ex(-s) : GiNaC::ex(s);
    named_[e] = replacement;
    return replacement;
  }

  // A temporary defined outside (a named sum), placed after the temporaries its value uses.
  void define(const GiNaC::symbol& s, const GiNaC::ex& value) { result_.temporaries.emplace_back(s, value); }

  cse_result take(std::vector<GiNaC::ex> outputs) {
    result_.outputs = std::move(outputs);
    return std::move(result_);
  }

 private:
  static GiNaC::ex rebuild(const GiNaC::ex& e, const GiNaC::exvector& ops) {
    if (is_kind<GiNaC::add>(e)) {
      GiNaC::ex s = 0;
      for (const auto& o : ops) s += o;
      return s;
    }
    if (is_kind<GiNaC::mul>(e)) {
      GiNaC::ex p = 1;
      for (const auto& o : ops) p *= o;
      return p;
    }
    if (is_kind<GiNaC::power>(e)) return GiNaC::pow(ops[0], ops[1]);
    // Functions: GiNaC's map applies its argument to the operands in order.
    struct replace_operands : GiNaC::map_function {
      const GiNaC::exvector& ops;
      std::size_t next = 0;
      explicit replace_operands(const GiNaC::exvector& o) : ops(o) {}
      GiNaC::ex operator()(const GiNaC::ex&) override { return ops[next++]; }
    } replace(ops);
    return e.map(replace);
  }

  std::string prefix_;
  canonical_order& order_;
  ex_count counts_;
  std::map<GiNaC::ex, bool, GiNaC::ex_is_less> must_name_;
  std::map<GiNaC::ex, GiNaC::ex, GiNaC::ex_is_less> named_;  // node -> ±temporary
  cse_result result_;
};

}  // namespace

struct factoring_cache::state {
  canonical_order order{true};
  sum_factorer factorer;
  explicit state(const std::string& prefix) : factorer(order, prefix + "f") {}
};

factoring_cache::factoring_cache(const std::string& prefix) : state_(std::make_unique<state>(prefix)) {}
factoring_cache::~factoring_cache() = default;

namespace {

void collect_symbols(const GiNaC::ex& e, std::set<GiNaC::ex, GiNaC::ex_is_less>& out) {
  if (is_kind<GiNaC::symbol>(e)) {
    out.insert(e);
    return;
  }
  for (std::size_t i = 0; i < e.nops(); ++i) collect_symbols(e.op(i), out);
}

}  // namespace

cse_result eliminate_common_subexpressions(const std::vector<GiNaC::ex>& expressions, const std::string& prefix,
                                           factoring_cache* cache) {
  // With a cache, the canonical keys computed for one call serve the next ones too.
  canonical_order own_order(true);
  canonical_order& order = cache ? cache->state_->order : own_order;
  eliminator el(prefix, order);
  std::unique_ptr<sum_factorer> own;
  if (!cache) own = std::make_unique<sum_factorer>(order, prefix + "f");
  sum_factorer& factor = cache ? cache->state_->factorer : *own;
  std::vector<GiNaC::ex> factored;
  factored.reserve(expressions.size());
  for (const auto& e : expressions) factored.push_back(factor(e));
  // The named sums these expressions use, directly or through other named sums.
  const auto& definitions = factor.definitions();
  std::set<GiNaC::ex, GiNaC::ex_is_less> used;
  for (const auto& e : factored) collect_symbols(e, used);
  std::vector<bool> needed(definitions.size(), false);
  for (std::size_t i = definitions.size(); i-- > 0;) {
    if (!used.count(definitions[i].first)) continue;
    needed[i] = true;
    collect_symbols(definitions[i].second, used);  // definitions only use earlier ones
  }
  for (std::size_t i = 0; i < definitions.size(); ++i)
    if (needed[i]) el.count(definitions[i].second);
  for (const auto& e : factored) el.count(e);
  for (std::size_t i = 0; i < definitions.size(); ++i)
    if (needed[i]) el.define(definitions[i].first, el.rewrite(definitions[i].second));
  std::vector<GiNaC::ex> outputs;
  outputs.reserve(expressions.size());
  for (const auto& e : factored) outputs.push_back(el.rewrite(e));
  return el.take(std::move(outputs));
}

}  // namespace elgen
