#include "expression.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

using namespace elgen;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

TEST(exact_decimals, decimal_literals_become_exact_rationals) {
  EXPECT_EQ(exact_decimals("0.659*x"), "(659/1000)*x");
  EXPECT_EQ(exact_decimals("2.5e-3 + 1E2"), "(1/400) + (100)");
  EXPECT_EQ(exact_decimals("x2*3 + theta1_dot"), "x2*3 + theta1_dot");
  EXPECT_EQ(exact_decimals(".5"), "(1/2)");
}

TEST(exact_decimal, reads_signs_and_exponents) {
  EXPECT_EQ(exact_decimal("-0.5"), GiNaC::numeric(-1, 2));
  EXPECT_EQ(exact_decimal("1.25e1"), GiNaC::numeric(25, 2));
  EXPECT_EQ(exact_decimal("7"), GiNaC::numeric(7));
}

TEST(parse_expression, uses_only_the_symbols_of_the_table) {
  GiNaC::realsymbol x("x");
  GiNaC::symtab table{{"x", x}, {"Pi", GiNaC::Pi}};
  const GiNaC::ex e = parse_expression("0.5*x^2 + Pi", table);
  EXPECT_TRUE((e - (GiNaC::numeric(1, 2) * GiNaC::pow(x, 2) + GiNaC::Pi)).is_zero());
  EXPECT_THAT([&] { parse_expression("x + y", table); },
              ThrowsMessage<expression_error>(HasSubstr("unknown symbol 'y'")));
  EXPECT_THAT([&] { parse_expression("x + * 2", table); },
              ThrowsMessage<expression_error>(HasSubstr("does not parse")));
  EXPECT_THAT([&] { parse_expression("foo(x)", table); },
              ThrowsMessage<expression_error>(HasSubstr("no function \"foo\"")));
  EXPECT_THAT([&] { parse_expression("  ", table); },
              ThrowsMessage<expression_error>(HasSubstr("empty")));
}

TEST(evaluate, agrees_with_substitution_and_evalf) {
  GiNaC::realsymbol x("x"), y("y"), m("m");
  const GiNaC::exmap point{{x, GiNaC::numeric(7, 10)}, {y, GiNaC::numeric(-3, 2)}, {m, 80}};
  const symbol_values values{{x, 0.7}, {y, -1.5}, {m, 80.0}};
  const std::vector<GiNaC::ex> cases = {
      m * GiNaC::pow(x, 2) * GiNaC::cos(x - y) + GiNaC::sin(y) / 3,
      GiNaC::sqrt(1 + x * x) * GiNaC::exp(y) - GiNaC::atan2(y, x) + GiNaC::abs(y) * GiNaC::Pi,
      GiNaC::pow(x + y, -2) + GiNaC::tanh(x) * GiNaC::log(m),
  };
  for (const auto& e : cases) {
    const auto v = evaluate(e, values);
    ASSERT_TRUE(v) << e;
    EXPECT_NEAR(*v, to_double(e.subs(point)), 1e-13 * std::max(1.0, std::abs(*v))) << e;
  }
}

TEST(evaluate, gives_nothing_it_cannot_compute) {
  GiNaC::realsymbol x("x"), z("z");
  const symbol_values values{{x, 0.0}};
  EXPECT_FALSE(evaluate(x + z, values));                     // z has no value
  EXPECT_FALSE(evaluate(GiNaC::zeta(x + 2), values));        // a function it does not know
  EXPECT_FALSE(evaluate(1 / x, values));                     // not finite
  EXPECT_FALSE(evaluate(GiNaC::sqrt(x - 1), values));        // not real
}
