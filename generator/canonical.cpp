#include "canonical.hpp"

#include <algorithm>
#include <numeric>
#include <sstream>
#include <typeinfo>

namespace elgen {

node_kind kind_of(const GiNaC::ex& e) {
  const std::type_info* t = &typeid(GiNaC::ex_to<GiNaC::basic>(e));
  if (t == &typeid(GiNaC::mul)) return node_kind::mul;
  if (t == &typeid(GiNaC::add)) return node_kind::add;
  if (t == &typeid(GiNaC::power)) return node_kind::power;
  if (t == &typeid(GiNaC::numeric)) return node_kind::numeric;
  if (t == &typeid(GiNaC::realsymbol) || t == &typeid(GiNaC::symbol) || t == &typeid(GiNaC::possymbol))
    return node_kind::symbol;
  if (t == &typeid(GiNaC::function)) return node_kind::function;
  if (t == &typeid(GiNaC::constant)) return node_kind::constant;
  if (GiNaC::is_a<GiNaC::numeric>(e)) return node_kind::numeric;
  if (GiNaC::is_a<GiNaC::symbol>(e)) return node_kind::symbol;
  if (GiNaC::is_a<GiNaC::constant>(e)) return node_kind::constant;
  if (GiNaC::is_a<GiNaC::add>(e)) return node_kind::add;
  if (GiNaC::is_a<GiNaC::mul>(e)) return node_kind::mul;
  if (GiNaC::is_a<GiNaC::power>(e)) return node_kind::power;
  if (GiNaC::is_a<GiNaC::function>(e)) return node_kind::function;
  return node_kind::other;
}

int kind_rank(const GiNaC::ex& e) {
  switch (kind_of(e)) {
    case node_kind::symbol:
    case node_kind::constant:
      return 1;
    case node_kind::power:
      return 2;
    case node_kind::function:
      return 3;
    case node_kind::mul:
      return 4;
    case node_kind::add:
      return 5;
    case node_kind::numeric:
      return 9;
    case node_kind::other:
      break;
  }
  return 8;
}

const std::string& canonical_order::key(const GiNaC::ex& e) {
  const auto found = memo_.find(e);
  if (found != memo_.end()) return found->second;
  std::string k = std::to_string(kind_rank(e));
  if (is_kind<GiNaC::symbol>(e)) {
    k += GiNaC::ex_to<GiNaC::symbol>(e).get_name();
  } else if (is_kind<GiNaC::numeric>(e) || is_kind<GiNaC::constant>(e)) {
    std::ostringstream s;
    s << e;
    k += s.str();
  } else {
    if (is_kind<GiNaC::function>(e)) k += GiNaC::ex_to<GiNaC::function>(e).get_name();
    std::vector<std::string> parts;
    for (std::size_t i = 0; i < e.nops(); ++i) parts.push_back(key(e.op(i)));
    // Sums and products are unordered; powers and function arguments are ordered.
    if (is_kind<GiNaC::add>(e) || is_kind<GiNaC::mul>(e)) std::sort(parts.begin(), parts.end());
    k += "(";
    for (std::size_t i = 0; i < parts.size(); ++i) k += (i ? "," : "") + parts[i];
    k += ")";
  }
  return memo_.emplace(e, std::move(k)).first->second;
}

namespace {

std::uint64_t mix(std::uint64_t h, std::uint64_t v) {
  // splitmix64 of the combination: order-dependent, well spread.
  std::uint64_t z = h ^ (v + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2));
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::uint64_t text_hash(const std::string& s) {
  std::uint64_t h = 0xcbf29ce484222325ULL;  // FNV-1a
  for (const unsigned char c : s) h = (h ^ c) * 0x100000001b3ULL;
  return h;
}

}  // namespace

std::uint64_t canonical_order::hash(const GiNaC::ex& e) {
  const auto found = hashes_.find(e);
  if (found != hashes_.end()) return found->second;
  std::uint64_t h = static_cast<std::uint64_t>(kind_rank(e));
  if (is_kind<GiNaC::symbol>(e)) {
    h = mix(h, text_hash(GiNaC::ex_to<GiNaC::symbol>(e).get_name()));
  } else if (is_kind<GiNaC::numeric>(e) || is_kind<GiNaC::constant>(e) || e.nops() == 0) {
    h = mix(h, text_hash(key(e)));
  } else if (is_kind<GiNaC::mul>(e)) {
    // Numeric factors left out: GiNaC writes c*x*(a - b) as -c*x*(b - a) or c*x*(a - b) as
    // its per-process order has it, and the order must not depend on that.
    std::vector<std::uint64_t> parts;
    for (std::size_t i = 0; i < e.nops(); ++i)
      if (!is_kind<GiNaC::numeric>(e.op(i))) parts.push_back(hash(e.op(i)));
    std::sort(parts.begin(), parts.end());
    if (parts.size() == 1) {
      h = parts.front();  // c*x hashes as x
    } else {
      for (const std::uint64_t p : parts) h = mix(h, p);
    }
  } else if (is_kind<GiNaC::add>(e)) {
    // The same for the sign of a sum: S and -S hash alike. Each term is (the hash of its
    // magnitude, its coefficient), the coefficients' signs chosen so that the term of least hash
    // is positive.
    std::vector<std::pair<std::uint64_t, GiNaC::numeric>> terms;
    for (std::size_t i = 0; i < e.nops(); ++i) {
      const GiNaC::ex t = e.op(i);
      GiNaC::numeric c = 1;
      if (is_kind<GiNaC::numeric>(t))
        c = GiNaC::ex_to<GiNaC::numeric>(t);
      else if (is_kind<GiNaC::mul>(t) && is_kind<GiNaC::numeric>(t.op(t.nops() - 1)))
        c = GiNaC::ex_to<GiNaC::numeric>(t.op(t.nops() - 1));
      terms.emplace_back(is_kind<GiNaC::numeric>(t) ? 0 : hash(t), c);  // hash(t) ignores c
    }
    std::sort(terms.begin(), terms.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    const bool flip = !terms.empty() && terms.front().second.is_negative();
    for (const auto& [th, c] : terms) h = mix(mix(h, th), hash(flip ? GiNaC::ex(-c) : GiNaC::ex(c)));
  } else {
    if (is_kind<GiNaC::function>(e)) h = mix(h, text_hash(GiNaC::ex_to<GiNaC::function>(e).get_name()));
    for (std::size_t i = 0; i < e.nops(); ++i) h = mix(h, hash(e.op(i)));  // powers, arguments: ordered
  }
  hashes_.emplace(e, h);
  return h;
}

bool canonical_order::less(const GiNaC::ex& a, const GiNaC::ex& b) {
  if (hashed_) {
    const std::uint64_t ha = hash(a), hb = hash(b);
    if (ha != hb) return ha < hb;
    if (a.is_equal(b)) return false;
  }
  return key(a) < key(b);
}

std::vector<std::size_t> canonical_order::operand_order(const GiNaC::ex& e) {
  std::vector<std::size_t> order(e.nops());
  std::iota(order.begin(), order.end(), 0);
  if (is_kind<GiNaC::add>(e) || is_kind<GiNaC::mul>(e)) {
    if (hashed_) {
      const auto known = operand_orders_.find(e);
      if (known != operand_orders_.end()) return known->second;
      std::vector<GiNaC::ex> ops;
      std::vector<std::uint64_t> hashes;
      for (std::size_t i = 0; i < e.nops(); ++i) ops.push_back(e.op(i)), hashes.push_back(hash(ops.back()));
      std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        if (hashes[a] != hashes[b]) return hashes[a] < hashes[b];
        return !ops[a].is_equal(ops[b]) && key(ops[a]) < key(ops[b]);
      });
      operand_orders_.emplace(e, order);
    } else {
      std::vector<const std::string*> keys;
      for (std::size_t i = 0; i < e.nops(); ++i) keys.push_back(&key(e.op(i)));
      std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return *keys[a] < *keys[b]; });
    }
  }
  return order;
}

namespace {

GiNaC::numeric coefficient_of(const GiNaC::ex& term) {
  if (is_kind<GiNaC::numeric>(term)) return GiNaC::ex_to<GiNaC::numeric>(term);
  if (is_kind<GiNaC::mul>(term) && is_kind<GiNaC::numeric>(term.op(term.nops() - 1)))
    return GiNaC::ex_to<GiNaC::numeric>(term.op(term.nops() - 1));
  return GiNaC::numeric(1);
}

}  // namespace

bool leads_negative(const GiNaC::ex& sum, canonical_order& order) {
  if (order.hashed()) {
    // A term's hash is its magnitude's (numeric factors do not count): no magnitude to build,
    // unless two terms hash alike.
    const auto magnitude_hash = [&](const GiNaC::ex& t) {
      return order.hash(is_kind<GiNaC::numeric>(t) ? GiNaC::ex(1) : t);
    };
    std::size_t first = 0;
    std::uint64_t best = magnitude_hash(sum.op(0));
    bool tie = false;
    for (std::size_t i = 1; i < sum.nops(); ++i) {
      const std::uint64_t h = magnitude_hash(sum.op(i));
      if (h < best) {
        first = i, best = h, tie = false;
      } else if (h == best) {
        tie = true;
      }
    }
    if (!tie) return coefficient_of(sum.op(first)).is_negative();
  }
  GiNaC::ex best, first;
  for (std::size_t i = 0; i < sum.nops(); ++i) {
    const GiNaC::ex term = sum.op(i);
    const GiNaC::ex magnitude = term / coefficient_of(term);
    if (i == 0 || order.less(magnitude, best)) {
      best = magnitude;
      first = term;
    }
  }
  return coefficient_of(first).is_negative();
}

factor_powers factors_of(const GiNaC::ex& term) {
  factor_powers out;
  auto add = [&](const GiNaC::ex& f) {
    if (is_kind<GiNaC::numeric>(f)) return;
    if (is_kind<GiNaC::power>(f)) {
      const GiNaC::ex x = f.op(1);
      if (is_kind<GiNaC::numeric>(x) && GiNaC::ex_to<GiNaC::numeric>(x).is_pos_integer())
        out[f.op(0)] += GiNaC::ex_to<GiNaC::numeric>(x).to_long();
      return;
    }
    out[f] += 1;
  };
  if (is_kind<GiNaC::mul>(term))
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

std::size_t expression_size(const GiNaC::ex& e) {
  // Numbers do not count, so that a size does not depend on the sign GiNaC gives a sum.
  if (is_kind<GiNaC::numeric>(e)) return 0;
  std::size_t n = 1;
  for (std::size_t i = 0; i < e.nops(); ++i) n += expression_size(e.op(i));
  return n;
}

}  // namespace elgen
