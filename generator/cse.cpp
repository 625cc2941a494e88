#include "cse.hpp"

#include <map>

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

class eliminator {
 public:
  explicit eliminator(std::string prefix) : prefix_(std::move(prefix)) {}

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

cse_result eliminate_common_subexpressions(const std::vector<GiNaC::ex>& expressions,
                                           const std::string& prefix) {
  eliminator el(prefix);
  for (const auto& e : expressions) el.count(e);
  std::vector<GiNaC::ex> outputs;
  outputs.reserve(expressions.size());
  for (const auto& e : expressions) outputs.push_back(el.rewrite(e));
  return el.take(std::move(outputs));
}

}  // namespace elgen
