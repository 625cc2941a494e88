#include "cse.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <sstream>

#include "canonical.hpp"
#include "printer.hpp"

using namespace elgen;
using GiNaC::ex;

namespace {

// Substitutes the temporaries back, last first.
ex expand_back(const cse_result& r, ex e) {
  for (auto it = r.temporaries.rbegin(); it != r.temporaries.rend(); ++it) e = e.subs(it->first == it->second);
  return e;
}

}  // namespace

TEST(cse, shared_subexpressions_are_computed_once) {
  GiNaC::realsymbol a("a"), b("b");
  const ex s = GiNaC::sin(a + b);
  const std::vector<ex> in{s * a + GiNaC::pow(s, 2), s * b, GiNaC::cos(a)};
  const cse_result r = eliminate_common_subexpressions(in, "s");
  // sin(a+b) is one temporary, its argument a+b another, cos(a) a third, sin(a+b)^2 …
  int sin_temporaries = 0;
  for (const auto& [sym, value] : r.temporaries)
    if (GiNaC::is_a<GiNaC::function>(value) && value.has(GiNaC::sin(GiNaC::wild()))) ++sin_temporaries;
  EXPECT_EQ(sin_temporaries, 1);
  ASSERT_EQ(r.outputs.size(), in.size());
  for (std::size_t i = 0; i < in.size(); ++i)
    EXPECT_TRUE(GiNaC::expand(expand_back(r, r.outputs[i]) - in[i]).is_zero()) << i;
}

TEST(cse, sums_are_factored_before_they_are_shared) {
  GiNaC::realsymbol a("a"), b("b"), c("c"), d("d"), m2("m2"), m3("m3");
  // a*c*(m2+m3) + b*d*(m2+m3), expanded: factored back, with m2 + m3 computed once.
  const ex in = GiNaC::expand(a * c * (m2 + m3) + b * d * (m2 + m3));
  const ex other = GiNaC::expand(a * (m2 + m3));
  const cse_result r = eliminate_common_subexpressions({in, other}, "s");
  int sums = 0;
  for (const auto& [sym, value] : r.temporaries)
    if (value.is_equal(m2 + m3)) ++sums;
  EXPECT_EQ(sums, 1);
  EXPECT_TRUE(GiNaC::expand(expand_back(r, r.outputs[0]) - in).is_zero());
  EXPECT_TRUE(GiNaC::expand(expand_back(r, r.outputs[1]) - other).is_zero());
  // Multiplications left: fewer than the expanded form's 4 products of 3 factors (8).
  std::function<int(const ex&)> products = [&](const ex& e) {
    int n = GiNaC::is_a<GiNaC::mul>(e) ? static_cast<int>(e.nops()) - 1 : 0;
    for (std::size_t i = 0; i < e.nops(); ++i) n += products(e.op(i));
    return n;
  };
  int total = products(r.outputs[0]);
  for (const auto& [sym, value] : r.temporaries) total += products(value);
  EXPECT_LE(total, 4);
}

TEST(cse, temporaries_come_in_dependency_order) {
  GiNaC::realsymbol a("a"), b("b");
  const ex inner = GiNaC::cos(a * b);
  const ex outer = GiNaC::sin(inner + a);
  const cse_result r = eliminate_common_subexpressions({outer * inner, outer + inner}, "s");
  // Every temporary uses only temporaries defined before it.
  for (std::size_t i = 0; i < r.temporaries.size(); ++i)
    for (std::size_t j = i; j < r.temporaries.size(); ++j)
      EXPECT_FALSE(r.temporaries[i].second.has(r.temporaries[j].first)) << i << " uses " << j;
}

TEST(cse, atoms_and_trivial_products_are_not_named) {
  GiNaC::realsymbol a("a"), b("b");
  const cse_result r = eliminate_common_subexpressions({a + b, 2 * a, -a, a * b + 3}, "s");
  EXPECT_TRUE(r.temporaries.empty());
}

TEST(cse, the_sign_ginac_gives_a_sum_in_a_product_changes_nothing) {
  // GiNaC writes x (a - b) / (c - d) as that or as x (b - a) / (d - c), depending on its
  // per-process term order; the factored, eliminated code must be the same for both.
  GiNaC::realsymbol a("a"), b("b"), c("c"), d("d"), x("x");
  const auto printed = [&](const ex& e) {
    const cse_result r = eliminate_common_subexpressions({e, GiNaC::expand(e * e)}, "s");
    std::map<ex, std::string, GiNaC::ex_is_less> spelling{{a, "a"}, {b, "b"}, {c, "c"}, {d, "d"}, {x, "x"}};
    for (const auto& [sym, value] : r.temporaries) spelling[sym] = sym.get_name();
    const expression_printer p(dialect::cpp, spelling);
    std::string s;
    for (const auto& [sym, value] : r.temporaries) s += sym.get_name() + " = " + p.print(value) + "; ";
    for (const auto& o : r.outputs) s += p.print(o) + "; ";
    return s;
  };
  const ex one = GiNaC::mul(GiNaC::exvector{x, a - b, GiNaC::pow(c - d, -1)});
  const ex other = GiNaC::mul(GiNaC::exvector{x, b - a, GiNaC::pow(d - c, -1)});
  ASSERT_TRUE(GiNaC::normal(one - other).is_zero());
  EXPECT_EQ(printed(one), printed(other));
}

TEST(cse, a_factored_denominator_is_one_temporary) {
  // x/(a b^2 (c + d)) - y/(a b^2 (c + d)): the sum a b^2 c + a b^2 d, factored, is one temporary
  // and the only division, whatever sign GiNaC gives it.
  GiNaC::realsymbol a("a"), b("b"), c("c"), d("d"), x("x"), y("y");
  for (const ex& denominator : {GiNaC::expand(a * b * b * (c + d)), GiNaC::expand(-a * b * b * (c + d))}) {
    const ex e = (x - y) * GiNaC::pow(denominator, -1);
    const cse_result r = eliminate_common_subexpressions({e}, "s");
    std::function<int(const ex&)> divisions = [&](const ex& v) {
      int k = GiNaC::is_a<GiNaC::power>(v) && GiNaC::ex_to<GiNaC::numeric>(v.op(1)).is_negative() ? 1 : 0;
      for (std::size_t i = 0; i < v.nops(); ++i) k += divisions(v.op(i));
      return k;
    };
    int total = divisions(r.outputs[0]);
    for (const auto& [sym, value] : r.temporaries) total += divisions(value);
    EXPECT_EQ(total, 1) << denominator;
    EXPECT_TRUE(GiNaC::normal(expand_back(r, r.outputs[0]) - e).is_zero());
  }
}
