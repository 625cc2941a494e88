#include "cse.hpp"

#include <map>
#include <set>

#include "canonical.hpp"

namespace elgen {
namespace {

bool is_atom(const GiNaC::ex& e) {
  return GiNaC::is_a<GiNaC::symbol>(e) || GiNaC::is_a<GiNaC::numeric>(e) ||
         GiNaC::is_a<GiNaC::constant>(e);
}

// −x, 2*x, x/3: a numeric coefficient times an atom is no work worth naming.
bool is_trivial(const GiNaC::ex& e) {
  if (is_atom(e)) return true;
  if (GiNaC::is_a<GiNaC::mul>(e) && e.nops() == 2)
    return (GiNaC::is_a<GiNaC::numeric>(e.op(1)) && is_atom(e.op(0))) ||
           (GiNaC::is_a<GiNaC::numeric>(e.op(0)) && is_atom(e.op(1)));
  return false;
}

using ex_count = std::map<GiNaC::ex, std::size_t, GiNaC::ex_is_less>;

// Sums rewritten to need fewer operations: a greedy multivariate Horner scheme (the factor in
// most terms goes out first, ties by canonical key), then the factors common to every term of
// a sum go out too, so a*c*S + b*d*S becomes S*(a*c + b*d).
// Every sum that ends up inside a product, power or function becomes a named temporary with
// its canonical sign (leads_negative): GiNaC would otherwise choose the sign and numeric content
// of a sum inside a product by its per-process term order. Decisions depend on the mathematics
// and the canonical order only, so the result is the same in every process.
class sum_factorer {
 public:
  sum_factorer(canonical_order& order, std::string prefix) : order_(order), prefix_(std::move(prefix)) {}

  GiNaC::ex operator()(const GiNaC::ex& e) {
    if (GiNaC::is_a<GiNaC::add>(e)) return sum(e);  // a top-level sum stays a sum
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
    if (!GiNaC::is_a<GiNaC::add>(x)) return x;
    const bool flip = leads_negative(x, order_);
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
    if (GiNaC::is_a<GiNaC::add>(e)) {
      out = named(sum(e));
    } else if (GiNaC::is_a<GiNaC::mul>(e)) {
      out = 1;
      for (const auto& f : operands(e)) out *= factored(f);
    } else if (GiNaC::is_a<GiNaC::power>(e)) {
      out = GiNaC::pow(factored(e.op(0)), e.op(1));
    } else if (GiNaC::is_a<GiNaC::function>(e)) {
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

  // A term with its factors (base -> exponent), kept up to date as factors go out.
  struct entry {
    GiNaC::ex term;
    factor_powers factors;
  };

  GiNaC::ex horner(const std::vector<GiNaC::ex>& terms, int depth) {
    std::vector<entry> entries;
    entries.reserve(terms.size());
    for (const auto& t : terms) entries.push_back({t, factors_of(t)});
    return horner(std::move(entries), depth);
  }

  GiNaC::ex plain_sum(const std::vector<entry>& entries) {
    GiNaC::exvector terms;
    for (const auto& e : entries) terms.push_back(factored(e.term));
    return GiNaC::add(terms);
  }

  GiNaC::ex horner(std::vector<entry> entries, int depth) {
    if (entries.size() < 2 || depth > 64) return plain_sum(entries);
    ex_count count;
    for (const auto& e : entries)
      for (const auto& [base, power] : e.factors) ++count[base];
    const GiNaC::ex* best = nullptr;
    std::size_t best_count = 1;
    for (const auto& [base, n] : count) {
      if (n < 2 || n < best_count) continue;
      if (n > best_count || !best || order_.key(base) < order_.key(*best)) {
        best = &base;
        best_count = n;
      }
    }
    if (!best) return plain_sum(entries);
    const GiNaC::ex base = *best;
    std::vector<entry> with, without;
    std::vector<GiNaC::ex> with_terms;
    for (auto& e : entries) {
      const auto it = e.factors.find(base);
      if (it == e.factors.end()) {
        without.push_back(std::move(e));
        continue;
      }
      e.term = e.term / base;
      if (--it->second == 0) e.factors.erase(it);
      with_terms.push_back(e.term);
      with.push_back(std::move(e));
    }
    // The terms with the factor: a common factor of all of them goes out as well.
    GiNaC::ex product = factored(base) * factor_out_common(with_terms, depth);
    if (without.empty()) return product;
    const GiNaC::ex rest = horner(std::move(without), depth + 1);
    // product + rest: when every term shares a factor (a named sum, typically), it goes out.
    const GiNaC::ex total = product + rest;
    if (!GiNaC::is_a<GiNaC::add>(total)) return total;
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
  GiNaC::ex factor_out_common(const std::vector<GiNaC::ex>& terms, int depth) {
    if (terms.size() < 2) return plain_sum(terms);
    const factor_powers common = common_factors(terms);
    GiNaC::ex factor = 1, outside = 1;
    for (const auto& [base, power] : common) {
      factor *= GiNaC::pow(base, power);
      outside *= GiNaC::pow(factored(base), power);
    }
    std::vector<GiNaC::ex> rest;
    for (const auto& t : terms) rest.push_back(t / factor);
    return outside * named(horner(rest, depth + 1));
  }

  canonical_order& order_;
  std::string prefix_;
  std::map<GiNaC::ex, GiNaC::ex, GiNaC::ex_is_less> memo_, sums_;
  std::map<GiNaC::ex, GiNaC::symbol, GiNaC::ex_is_less> names_;
  std::vector<std::pair<GiNaC::symbol, GiNaC::ex>> definitions_;
};

class eliminator {
 public:
  explicit eliminator(std::string prefix) : prefix_(std::move(prefix)) {}

  canonical_order& order() { return order_; }

  void count(const GiNaC::ex& e) {
    if (is_atom(e)) return;
    if (++counts_[e] > 1) return;  // its children were counted on the first visit
    for (std::size_t i : order_.operand_order(e)) count(e.op(i));
    // The printer writes x^2 as x*x: a compound base must be named.
    if (GiNaC::is_a<GiNaC::power>(e) && !is_atom(e.op(0))) must_name_.insert({e.op(0), true});
    // A function's compound argument is named for readability.
    if (GiNaC::is_a<GiNaC::function>(e))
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
    const bool shared = counts_[e] > 1 || GiNaC::is_a<GiNaC::function>(e) || must_name_.count(e);
    if (!shared || is_trivial(e)) return rebuilt;
    GiNaC::symbol s(prefix_ + std::to_string(result_.temporaries.size()));
    // A sum is named with its canonical sign (see leads_negative): s = −X and X -> −s.
    const bool flip = GiNaC::is_a<GiNaC::add>(rebuilt) && leads_negative(rebuilt, order_);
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
    if (GiNaC::is_a<GiNaC::add>(e)) {
      GiNaC::ex s = 0;
      for (const auto& o : ops) s += o;
      return s;
    }
    if (GiNaC::is_a<GiNaC::mul>(e)) {
      GiNaC::ex p = 1;
      for (const auto& o : ops) p *= o;
      return p;
    }
    if (GiNaC::is_a<GiNaC::power>(e)) return GiNaC::pow(ops[0], ops[1]);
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
  canonical_order order_;
  ex_count counts_;
  std::map<GiNaC::ex, bool, GiNaC::ex_is_less> must_name_;
  std::map<GiNaC::ex, GiNaC::ex, GiNaC::ex_is_less> named_;  // node -> ±temporary
  cse_result result_;
};

}  // namespace

struct factoring_cache::state {
  canonical_order order;
  sum_factorer factorer;
  explicit state(const std::string& prefix) : factorer(order, prefix + "f") {}
};

factoring_cache::factoring_cache(const std::string& prefix) : state_(std::make_unique<state>(prefix)) {}
factoring_cache::~factoring_cache() = default;

namespace {

void collect_symbols(const GiNaC::ex& e, std::set<GiNaC::ex, GiNaC::ex_is_less>& out) {
  if (GiNaC::is_a<GiNaC::symbol>(e)) {
    out.insert(e);
    return;
  }
  for (std::size_t i = 0; i < e.nops(); ++i) collect_symbols(e.op(i), out);
}

}  // namespace

cse_result eliminate_common_subexpressions(const std::vector<GiNaC::ex>& expressions,
                                           const std::string& prefix, factoring_cache* cache) {
  eliminator el(prefix);
  std::unique_ptr<sum_factorer> own;
  if (!cache) own = std::make_unique<sum_factorer>(el.order(), prefix + "f");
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
