#include "canonical.hpp"

#include <algorithm>
#include <numeric>
#include <sstream>

namespace elgen {

int kind_rank(const GiNaC::ex& e) {
  if (GiNaC::is_a<GiNaC::symbol>(e)) return 1;
  if (GiNaC::is_a<GiNaC::constant>(e)) return 1;
  if (GiNaC::is_a<GiNaC::power>(e)) return 2;
  if (GiNaC::is_a<GiNaC::function>(e)) return 3;
  if (GiNaC::is_a<GiNaC::mul>(e)) return 4;
  if (GiNaC::is_a<GiNaC::add>(e)) return 5;
  if (GiNaC::is_a<GiNaC::numeric>(e)) return 9;
  return 8;
}

const std::string& canonical_order::key(const GiNaC::ex& e) {
  const auto found = memo_.find(e);
  if (found != memo_.end()) return found->second;
  std::string k = std::to_string(kind_rank(e));
  if (GiNaC::is_a<GiNaC::symbol>(e)) {
    k += GiNaC::ex_to<GiNaC::symbol>(e).get_name();
  } else if (GiNaC::is_a<GiNaC::numeric>(e) || GiNaC::is_a<GiNaC::constant>(e)) {
    std::ostringstream s;
    s << e;
    k += s.str();
  } else {
    if (GiNaC::is_a<GiNaC::function>(e)) k += GiNaC::ex_to<GiNaC::function>(e).get_name();
    std::vector<std::string> parts;
    for (std::size_t i = 0; i < e.nops(); ++i) parts.push_back(key(e.op(i)));
    // Sums and products are unordered; powers and function arguments are ordered.
    if (GiNaC::is_a<GiNaC::add>(e) || GiNaC::is_a<GiNaC::mul>(e)) std::sort(parts.begin(), parts.end());
    k += "(";
    for (std::size_t i = 0; i < parts.size(); ++i) k += (i ? "," : "") + parts[i];
    k += ")";
  }
  return memo_.emplace(e, std::move(k)).first->second;
}

std::vector<std::size_t> canonical_order::operand_order(const GiNaC::ex& e) {
  std::vector<std::size_t> order(e.nops());
  std::iota(order.begin(), order.end(), 0);
  if (GiNaC::is_a<GiNaC::add>(e) || GiNaC::is_a<GiNaC::mul>(e)) {
    std::vector<const std::string*> keys;
    for (std::size_t i = 0; i < e.nops(); ++i) keys.push_back(&key(e.op(i)));
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return *keys[a] < *keys[b]; });
  }
  return order;
}

namespace {

GiNaC::numeric coefficient_of(const GiNaC::ex& term) {
  if (GiNaC::is_a<GiNaC::numeric>(term)) return GiNaC::ex_to<GiNaC::numeric>(term);
  if (GiNaC::is_a<GiNaC::mul>(term) && GiNaC::is_a<GiNaC::numeric>(term.op(term.nops() - 1)))
    return GiNaC::ex_to<GiNaC::numeric>(term.op(term.nops() - 1));
  return GiNaC::numeric(1);
}

}  // namespace

bool leads_negative(const GiNaC::ex& sum, canonical_order& order) {
  std::string best;
  GiNaC::ex first;
  for (std::size_t i = 0; i < sum.nops(); ++i) {
    const GiNaC::ex term = sum.op(i);
    const std::string& k = order.key(term / coefficient_of(term));
    if (i == 0 || k < best) {
      best = k;
      first = term;
    }
  }
  return coefficient_of(first).is_negative();
}

factor_powers factors_of(const GiNaC::ex& term) {
  factor_powers out;
  auto add = [&](const GiNaC::ex& f) {
    if (GiNaC::is_a<GiNaC::numeric>(f)) return;
    if (GiNaC::is_a<GiNaC::power>(f)) {
      const GiNaC::ex x = f.op(1);
      if (GiNaC::is_a<GiNaC::numeric>(x) && GiNaC::ex_to<GiNaC::numeric>(x).is_pos_integer())
        out[f.op(0)] += GiNaC::ex_to<GiNaC::numeric>(x).to_long();
      return;
    }
    out[f] += 1;
  };
  if (GiNaC::is_a<GiNaC::mul>(term))
    for (std::size_t i = 0; i < term.nops(); ++i) add(term.op(i));
  else
    add(term);
  return out;
}

factor_powers common_factors(const std::vector<GiNaC::ex>& terms) {
  if (terms.empty()) return {};
  factor_powers common = factors_of(terms[0]);
  for (std::size_t i = 1; i < terms.size() && !common.empty(); ++i) {
    const factor_powers f = factors_of(terms[i]);
    for (auto it = common.begin(); it != common.end();) {
      const auto j = f.find(it->first);
      if (j == f.end()) {
        it = common.erase(it);
      } else {
        it->second = std::min(it->second, j->second);
        ++it;
      }
    }
  }
  return common;
}

}  // namespace elgen
