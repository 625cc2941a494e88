// Golden strings, one per printed construct and dialect.
#include "printer.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>

using namespace elgen;
using GiNaC::ex;
using GiNaC::numeric;

class printer_test : public ::testing::Test {
 protected:
  GiNaC::realsymbol x{"x"}, y{"y"}, z{"z"};
  expression_printer printer{dialect::cpp, {{x, "x"}, {y, "y"}, {z, "s3_"}}};
  expression_printer ginac{dialect::ginac};
  expression_printer latex{dialect::latex};
  std::string print(const ex& e) const { return printer.print(e); }
};

TEST_F(printer_test, numbers) {
  EXPECT_EQ(print(numeric(2)), "2.0");
  EXPECT_EQ(print(numeric(-3)), "-3.0");
  EXPECT_EQ(print(numeric(1, 3)), "1.0/3.0");
  EXPECT_EQ(print(numeric(0.1)), "0.1");
  EXPECT_EQ(expression_printer::literal(0.5), "0.5");
  EXPECT_EQ(expression_printer::literal(1e-300), "1e-300");
  EXPECT_EQ(expression_printer::literal(0.1 + 0.2), "0.30000000000000004");
  for (double v : {0.1, 1.0 / 3.0, M_PI, 6.02214076e23, -2.5e-17})
    EXPECT_EQ(std::strtod(expression_printer::literal(v).c_str(), nullptr), v) << v;
}

TEST_F(printer_test, small_integer_powers_are_products) {
  EXPECT_EQ(print(GiNaC::pow(x, 2)), "x*x");
  EXPECT_EQ(print(GiNaC::pow(x, 3)), "x*x*x");
  EXPECT_EQ(print(GiNaC::pow(x, 4)), "x*x*x*x");
  EXPECT_EQ(print(GiNaC::pow(x, 7)), "std::pow(x, 7)");
  EXPECT_EQ(print(GiNaC::pow(x, -2)), "1.0/(x*x)");
  EXPECT_EQ(print(GiNaC::pow(x, -1)), "1.0/x");
}

TEST_F(printer_test, fractional_powers) {
  EXPECT_EQ(print(GiNaC::sqrt(x)), "std::sqrt(x)");
  EXPECT_EQ(print(GiNaC::pow(x, numeric(3, 2))), "x*std::sqrt(x)");
  EXPECT_EQ(print(GiNaC::pow(x, numeric(-1, 2))), "1.0/std::sqrt(x)");
  EXPECT_EQ(print(GiNaC::pow(x, numeric(1, 3))), "std::cbrt(x)");
  EXPECT_EQ(print(GiNaC::pow(x, numeric(2, 3))), "std::pow(x, 0.6666666666666666)");
  EXPECT_EQ(print(GiNaC::pow(x, y)), "std::pow(x, y)");
}

TEST_F(printer_test, products_and_quotients) {
  EXPECT_EQ(print(2 * x * y), "2.0*x*y");
  EXPECT_EQ(print(-x * y), "-x*y");
  EXPECT_EQ(print(x / y), "x/y");
  EXPECT_EQ(print(x / (y * z)), "x/(s3_*y)");
  EXPECT_EQ(print(x / 3), "x/3.0");
  EXPECT_EQ(print(2 * x / 3), "2.0*x/3.0");
  EXPECT_EQ(print(1 / x), "1.0/x");
}

TEST_F(printer_test, sums_and_signs) {
  EXPECT_EQ(print(x - y), "x - y");
  EXPECT_EQ(print(-x - y), "-x - y");
  EXPECT_EQ(print(x * (y + z)), "x*(s3_ + y)");
  EXPECT_EQ(print(x - 2 * y), "x - 2.0*y");
  EXPECT_EQ(print(x + numeric(1, 2)), "x + 1.0/2.0");
}

TEST_F(printer_test, functions_and_constants) {
  EXPECT_EQ(print(GiNaC::sin(x)), "elgen::generated::sin(x)");
  EXPECT_EQ(print(GiNaC::cos(x + y)), "elgen::generated::cos(x + y)");
  EXPECT_EQ(print(GiNaC::atan2(x, y)), "std::atan2(x, y)");
  EXPECT_EQ(print(GiNaC::abs(x)), "std::fabs(x)");
  EXPECT_EQ(print(GiNaC::exp(-x)), "std::exp(-x)");
  EXPECT_EQ(print(GiNaC::Pi * x), "3.141592653589793*x");
}

TEST_F(printer_test, refuses_what_has_no_cpp_counterpart) {
  using ::testing::HasSubstr;
  using ::testing::ThrowsMessage;
  GiNaC::realsymbol w("w");
  EXPECT_THAT([&] { print(x + w); }, ThrowsMessage<print_error>(HasSubstr("no C++ name")));
  EXPECT_THAT([&] { print(GiNaC::tgamma(x)); },
              ThrowsMessage<print_error>(HasSubstr("'tgamma' has no C++ counterpart")));
  EXPECT_THAT([&] { print(GiNaC::Euler * x); },
              ThrowsMessage<print_error>(HasSubstr("cannot print the constant 'Euler'")));
}

TEST_F(printer_test, canonical_order_does_not_depend_on_ginac_order) {
  // y + x and x + y are the same expression; the printed order is by name, not by hash.
  EXPECT_EQ(print(y + x), "x + y");
  EXPECT_EQ(print(y * x * 3), "3.0*x*y");
  // −(a − b)·c and (b − a)·c print alike.
  EXPECT_EQ(print(-(x - y) * z), print((y - x) * z));
  EXPECT_EQ(print((x - y) / (y - x * z)), print((y - x) / (x * z - y)));
}

TEST_F(printer_test, ginac_dialect_reads_back) {
  EXPECT_EQ(ginac.print(GiNaC::pow(x, 2) / 2 - 3 * GiNaC::sin(y)), "-3*sin(y) + x^2/2");
  EXPECT_EQ(ginac.print(x / (y * z)), "x/(y*z)");
  EXPECT_EQ(ginac.print(GiNaC::sqrt(x) + GiNaC::pow(y, -2) + GiNaC::Pi), "Pi + sqrt(x) + y^(-2)");
  // What it prints parses back to the same expression.
  GiNaC::symtab table{{"x", x}, {"y", y}, {"Pi", GiNaC::Pi}};
  GiNaC::parser reader(table, true);
  for (const ex& e :
       {ex(GiNaC::pow(x, 2) / 2 - 3 * GiNaC::sin(y)), ex(x / (y * (x - y)) - GiNaC::pow(y, numeric(-3, 2))),
        ex(-GiNaC::cos(x + y) * GiNaC::pow(x, -3) + numeric(7, 3))})
    EXPECT_TRUE((reader(ginac.print(e)) - e).is_zero()) << ginac.print(e);
  EXPECT_EQ(ginac.print(GiNaC::pow(x, numeric(3, 2))), "x^(3/2)");
}

TEST_F(printer_test, latex_dialect) {
  GiNaC::realsymbol theta1("theta1"), theta1_dot("theta1_dot"), l("l"), theta_star("theta_star");
  EXPECT_EQ(latex.print(l * GiNaC::pow(theta1_dot, 2) / 2), "\\frac{l \\dot{\\theta}_{1}^{2}}{2}");
  EXPECT_EQ(latex.print(GiNaC::sin(theta1) / l), "\\frac{\\sin\\left(\\theta_{1}\\right)}{l}");
  EXPECT_EQ(latex.print(theta_star - GiNaC::sqrt(l)), "\\theta_{\\mathrm{star}} - \\sqrt{l}");
  EXPECT_EQ(expression_printer::latex_name("m2"), "m_{2}");
  EXPECT_EQ(expression_printer::latex_name("phi_ddot"), "\\ddot{\\phi}");
  EXPECT_EQ(expression_printer::latex_name("omega"), "\\omega");
}
