// The canonical order and node kinds: the same in every process, whatever GiNaC's term order.
#include "canonical.hpp"

#include <gtest/gtest.h>

#include <vector>

using namespace elgen;

TEST(canonical_order, hashed_order_ignores_the_sign_of_sums_and_numeric_factors) {
  GiNaC::realsymbol a("a"), b("b"), x("x");
  canonical_order order(true);
  EXPECT_EQ(order.hash(a - 2 * b), order.hash(2 * b - a));
  EXPECT_EQ(order.hash(3 * x * (a - b)), order.hash(x * (b - a)));
  EXPECT_NE(order.hash(a - b), order.hash(a + b));
  EXPECT_NE(order.hash(GiNaC::sin(a)), order.hash(GiNaC::cos(a)));
  EXPECT_NE(order.hash(GiNaC::pow(a, b)), order.hash(GiNaC::pow(b, a)));
  // Different expressions of equal hash are still ordered, by key.
  EXPECT_TRUE(order.less(a - b, b - a) != order.less(b - a, a - b));
}

TEST(kind_of, agrees_with_is_a) {
  GiNaC::realsymbol x("x"), y("y");
  GiNaC::symbol s("s");
  GiNaC::possymbol p("p");
  // D[0](sin)(x): an fderivative, a subclass of function the type table does not list.
  const GiNaC::ex derivative =
      GiNaC::fderivative(GiNaC::function::find_function("sin", 1), 0, GiNaC::exvector{x}).hold();
  const std::vector<std::pair<GiNaC::ex, node_kind>> cases = {
      {GiNaC::numeric(3, 4), node_kind::numeric},
      {x, node_kind::symbol},
      {s, node_kind::symbol},
      {p, node_kind::symbol},
      {GiNaC::Pi, node_kind::constant},
      {x + y, node_kind::add},
      {x * y, node_kind::mul},
      {GiNaC::pow(x, y), node_kind::power},
      {GiNaC::sin(x), node_kind::function},
      {derivative, node_kind::function},
      {x == y, node_kind::other},
  };
  for (const auto& [e, kind] : cases) EXPECT_EQ(kind_of(e), kind) << e;
  ASSERT_TRUE(GiNaC::is_exactly_a<GiNaC::fderivative>(derivative));
  EXPECT_FALSE(is_kind<GiNaC::mul>(x + y));
  EXPECT_TRUE(is_kind<GiNaC::symbol>(p));
}
