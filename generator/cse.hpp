#pragma once
// Common subexpression elimination over GiNaC expressions: every subexpression used more than
// once (and every function call or power of a compound base, so that the printer never repeats
// work) becomes a temporary symbol, listed in dependency order.

#include <ginac/ginac.h>

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace elgen {

struct cse_result {
  std::vector<std::pair<GiNaC::symbol, GiNaC::ex>> temporaries;  // in dependency order
  std::vector<GiNaC::ex> outputs;                                // the inputs, rewritten with the temporaries
};

// Sums are factored (Horner) before the elimination, and every sum left inside a product
// becomes a temporary named prefix + "f" + number. A factoring cache shared by several calls
// (the functions of one generated header) factors each expression once; its sums are then named
// "<cache prefix>f" + a number shared by the calls.
class factoring_cache {
 public:
  explicit factoring_cache(const std::string& prefix);
  ~factoring_cache();
  factoring_cache(const factoring_cache&) = delete;
  factoring_cache& operator=(const factoring_cache&) = delete;
  struct state;
  std::unique_ptr<state> state_;
};

// `prefix` names the temporaries: prefix0, prefix1, ...
cse_result eliminate_common_subexpressions(const std::vector<GiNaC::ex>& expressions, const std::string& prefix,
                                           factoring_cache* cache = nullptr);

}  // namespace elgen
