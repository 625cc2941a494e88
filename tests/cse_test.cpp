#include "cse.hpp"

#include <gtest/gtest.h>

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
  for (std::size_t i = 0; i < in.size(); ++i) EXPECT_TRUE((expand_back(r, r.outputs[i]) - in[i]).is_zero()) << i;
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
