#include "expression.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

using namespace elgen;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;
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
              ThrowsMessage<expression_error>(HasSubstr("unknown function 'foo'")));
  EXPECT_THAT([&] { parse_expression("  ", table); }, ThrowsMessage<expression_error>(HasSubstr("empty")));
}

// What a user from another language writes, and what the reader says about it.
TEST(parse_expression, names_the_rule_and_suggests_the_spelling) {
  GiNaC::realsymbol x("x"), length("length");
  GiNaC::symtab table{{"x", x}, {"length", length}, {"Pi", GiNaC::Pi}};
  const auto message = [&](const std::string& text) {
    try {
      parse_expression(text, table);
    } catch (const expression_error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_THAT(message("pi*x"), HasSubstr("unknown symbol 'pi' in \"pi*x\"; did you mean 'Pi'?"));
  EXPECT_THAT(message("lenght*x"), HasSubstr("did you mean 'length'?"));
  EXPECT_THAT(message("y*x"), AllOf(HasSubstr("unknown symbol 'y'"), Not(HasSubstr("did you mean"))));
  EXPECT_THAT(message("Sin(x)"), HasSubstr("unknown function 'Sin'; did you mean 'sin'?"));
  EXPECT_THAT(message("ln(x)"), HasSubstr("did you mean 'log'?"));
  EXPECT_THAT(message("x**2"), HasSubstr("'**' is not a power here; write x^2"));
  EXPECT_THAT(message("x^2^3"), HasSubstr("a^b^c is ambiguous"));
  EXPECT_THAT(message("x/0"), HasSubstr("\"x/0\" divides by zero"));
  EXPECT_THAT(message("x/(length - length)"), HasSubstr("divides by zero"));
  EXPECT_THAT(message("log(0)*x"), HasSubstr("divides by zero"));
  EXPECT_THAT(message("zeta(x)"), HasSubstr("the function 'zeta' is not supported"));
  EXPECT_THAT(message("lgamma(x)"), HasSubstr("the function 'lgamma' is not supported"));
  EXPECT_THAT(message("Euler*x"), HasSubstr("the constant 'Euler' is not supported"));
  // Constants beyond double precision, exact or computed (CLN's evalf(exp(10^300)) is 1).
  EXPECT_THAT(message("10^400*x"), HasSubstr("is beyond double precision"));
  EXPECT_THAT(message("x/10^400"), HasSubstr("is beyond double precision"));
  EXPECT_THAT(message("exp(1000)*x"), HasSubstr("is not a finite number in double precision"));
  EXPECT_THAT(message("exp(10^300)*x"), HasSubstr("is not a finite number in double precision"));
  EXPECT_THAT(message("exp(-720)*x"), HasSubstr("below double precision's normal range"));
  EXPECT_THAT(message("x + 1e-310*x"), HasSubstr("\"x + 1e-310*x\": '1e-310' is out of the range of double precision"));
  // And what is fine stays fine.
  EXPECT_EQ(message("exp(700)*x + sqrt(2)*atan2(1, 2)*Pi*x + 1e300*x"), "accepted");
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
  EXPECT_FALSE(evaluate(x + z, values));               // z has no value
  EXPECT_FALSE(evaluate(GiNaC::zeta(x + 2), values));  // a function it does not know
  EXPECT_FALSE(evaluate(1 / x, values));               // not finite
  EXPECT_FALSE(evaluate(GiNaC::sqrt(x - 1), values));  // not real
}

// The parser's depth: each open parenthesis, and each sign where an operand is expected (GiNaC
// parses "-x..." as the sign of all the rest up to the closing parenthesis, one level deeper).
TEST(expression_depth, counts_parentheses_and_signs_of_operands) {
  using elgen::expression_depth;
  EXPECT_EQ(expression_depth("x - y*z"), 0);
  EXPECT_EQ(expression_depth("-x"), 1);
  EXPECT_EQ(expression_depth("a*-b"), 1);
  EXPECT_EQ(expression_depth("-a - b - c"), 1);    // only the first sign is of an operand
  EXPECT_EQ(expression_depth("-a - -b - -c"), 3);  // nested: each sign takes the rest
  EXPECT_EQ(expression_depth("z+-z+-z"), 2);
  EXPECT_EQ(expression_depth("(a)+(b)"), 1);
  EXPECT_EQ(expression_depth("((a))"), 2);
  EXPECT_EQ(expression_depth("-(-(x))"), 4);
  EXPECT_EQ(expression_depth("f(-x, -y) + 1"), 2);  // each argument's sign ends with its argument
  EXPECT_EQ(expression_depth("x^-2"), 1);
}

TEST(expression_depth, long_sign_chains_are_refused_before_they_reach_the_parser) {
  GiNaC::symtab table;
  table["z"] = GiNaC::realsymbol("z");
  std::string chain(10000, '-');
  EXPECT_THROW(elgen::parse_expression(chain + "z", table), elgen::expression_error);
  std::string flat = "z";
  for (int i = 0; i < 8000; ++i) flat += "+-z";
  EXPECT_THROW(elgen::parse_expression(flat, table), elgen::expression_error);
  // Up to the limit it is read.
  EXPECT_TRUE((elgen::parse_expression(std::string(elgen::max_nesting, '-') + "z", table) - table["z"]).is_zero());
  std::string flat_ok = "z";
  for (int i = 0; i < 100000; ++i) flat_ok += "+z";  // a long flat sum has no depth
  EXPECT_NO_THROW(elgen::parse_expression(flat_ok, table));
}
