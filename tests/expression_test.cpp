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
