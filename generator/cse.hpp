#pragma once
// Common subexpression elimination over GiNaC expressions: every subexpression used more than
// once (and every function call or power of a compound base, so that the printer never repeats
// work) becomes a temporary symbol, listed in dependency order.

#include <ginac/ginac.h>

#include <string>
#include <utility>
#include <vector>

namespace elgen {

struct cse_result {
  std::vector<std::pair<GiNaC::symbol, GiNaC::ex>> temporaries;  // in dependency order
  std::vector<GiNaC::ex> outputs;  // the inputs, rewritten with the temporaries
};

// `prefix` names the temporaries: prefix0, prefix1, ...
cse_result eliminate_common_subexpressions(const std::vector<GiNaC::ex>& expressions,
                                           const std::string& prefix);

}  // namespace elgen
