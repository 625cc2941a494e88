// The polynomial kernel against GiNaC itself: expansion equals GiNaC::expand (the same GiNaC
// expression, not only the same value), derivatives equal GiNaC::diff, substitutions equal
// subs, and the cosine reduction gives the unique form with cos of degree at most one.
#include "polynomial.hpp"

#include <gtest/gtest.h>

#include "canonical.hpp"
#include "euler_lagrange.hpp"

namespace elgen {
namespace {

struct symbols {
  GiNaC::realsymbol a{"a"}, b{"b"}, c{"c"}, x{"x"}, y{"y"}, t{"t"};
};

// Structural equality after GiNaC's own evaluation: the kernel must give GiNaC's expanded form.
void expect_same(const GiNaC::ex& got, const GiNaC::ex& want) {
  EXPECT_TRUE(got.is_equal(want)) << "got " << got << "\nwant " << want;
}

TEST(polynomial, expansion_is_ginac_expand) {
  const symbols s;
  const std::vector<GiNaC::ex> cases = {
      0,
      GiNaC::numeric(3, 7),
      s.a,
      (s.a + s.b) * (s.a - s.b),
      GiNaC::pow(s.a + 2 * s.b - s.c, 3) - s.a * (s.b + s.c) / 3,
      (s.a + GiNaC::sin(s.x)) * (s.b - GiNaC::cos(s.x) * s.a) * GiNaC::cos(s.x),
      s.a / (s.b + s.c) + s.a * s.b / (s.b + s.c),           // a negative power of a sum stays an atom
      GiNaC::pow(s.a * s.b, -2) * (s.a + s.b),               // monomials with negative exponents
      GiNaC::sin(s.x * (s.a + s.b)) * (1 + s.a),             // function arguments left alone
      GiNaC::sqrt((s.a + s.b) * (s.a - s.b)) * (s.c + 1),    // and bases of fractional powers
      (s.a + 0.5) * (s.b - 0.25),                            // floating-point coefficients
      (s.a + s.b) * (s.a + s.b) - GiNaC::pow(s.a + s.b, 2),  // cancels to zero
  };
  for (const auto& e : cases) {
    polynomial_ring ring;
    expect_same(ring.to_ex(ring.from_ex(e)), GiNaC::expand(e));
  }
}

TEST(polynomial, size_is_expression_size_of_the_result) {
  const symbols s;
  const std::vector<GiNaC::ex> cases = {
      s.a,
      2 * s.a,
      GiNaC::pow(s.a, 2),
      3 * GiNaC::pow(s.a, 2) * s.b,
      s.a + 1,
      (s.a + GiNaC::sin(s.x)) * (s.b - 2 * GiNaC::cos(s.x)),
      s.a / (s.b + s.c) - 4,
  };
  for (const auto& e : cases) {
    polynomial_ring ring;
    const polynomial p = ring.from_ex(e);
    EXPECT_EQ(ring.size(p), expression_size(ring.to_ex(p))) << e;
  }
}

TEST(polynomial, derivatives_are_ginac_diff) {
  const symbols s;
  const std::vector<GiNaC::ex> cases = {
      GiNaC::pow(s.x + s.a * s.y, 3),
      GiNaC::sin(s.x) * GiNaC::cos(s.x - s.y) * s.a,
      s.a / (s.x + s.b) + GiNaC::pow(s.x, -2) * s.y,
      GiNaC::exp(2 * s.x) * s.x,  // an atom that is (a multiple of) its own derivative
      GiNaC::sqrt(1 + s.x * s.x),
  };
  for (const auto& e : cases) {
    polynomial_ring ring;
    atom_rule by_x([&](const GiNaC::ex& atom) { return atom.diff(s.x); });
    const GiNaC::ex got = ring.to_ex(ring.derivative(ring.from_ex(e), by_x));
    EXPECT_TRUE(GiNaC::normal(got - e.diff(s.x)).is_zero()) << e << ": " << got;
  }
}

TEST(polynomial, total_time_derivative_by_the_chain_rule_on_atoms) {
  // x(t), y(t) with rates x_dot, y_dot: d/dt of sin(x) y^2 t = cos(x) x_dot y^2 t + 2 sin(x) y y_dot t + sin(x) y^2.
  const symbols s;
  const GiNaC::realsymbol x_dot("x_dot"), y_dot("y_dot");
  polynomial_ring ring;
  atom_rule by_t(
      [&](const GiNaC::ex& atom) { return atom.diff(s.x) * x_dot + atom.diff(s.y) * y_dot + atom.diff(s.t); });
  const GiNaC::ex e = GiNaC::sin(s.x) * s.y * s.y * s.t;
  const GiNaC::ex want =
      GiNaC::cos(s.x) * x_dot * s.y * s.y * s.t + 2 * GiNaC::sin(s.x) * s.y * y_dot * s.t + GiNaC::sin(s.x) * s.y * s.y;
  expect_same(ring.to_ex(ring.derivative(ring.from_ex(e), by_t)), GiNaC::expand(want));
}

TEST(polynomial, substitution_is_subs) {
  const symbols s;
  const GiNaC::exmap zero_b{{s.b, 0}}, shift{{s.b, s.a + 1}};
  const GiNaC::ex e = s.a * s.b * s.b + GiNaC::sin(s.b + s.x) * s.c + s.c / (s.a + 2) - s.a;
  for (const auto& map : {zero_b, shift}) {
    polynomial_ring ring;
    atom_rule rule([&](const GiNaC::ex& atom) { return atom.subs(map); });
    const GiNaC::ex got = ring.to_ex(ring.substitute(ring.from_ex(e), rule));
    expect_same(got, GiNaC::expand(e.subs(map)));
  }
  // A negative power of an atom that substitutes to zero is a division by zero, as in GiNaC.
  polynomial_ring ring;
  atom_rule rule([&](const GiNaC::ex& atom) { return atom.subs(zero_b); });
  EXPECT_THROW(ring.substitute(ring.from_ex(s.a / s.b), rule), std::domain_error);
}

TEST(polynomial, cosine_powers_reduce_to_degree_one) {
  const symbols s;
  polynomial_ring ring;
  bool changed = false;
  // l^2 (sin^2 + cos^2) -> l^2; cos^3 -> cos - cos sin^2.
  const polynomial p = ring.from_ex(s.a * s.a * (GiNaC::pow(GiNaC::sin(s.x), 2) + GiNaC::pow(GiNaC::cos(s.x), 2)) +
                                    GiNaC::pow(GiNaC::cos(s.y), 3));
  const GiNaC::ex got = ring.to_ex(ring.reduce_cosine_powers(p, changed));
  EXPECT_TRUE(changed);
  expect_same(got, GiNaC::expand(s.a * s.a + GiNaC::cos(s.y) - GiNaC::cos(s.y) * GiNaC::pow(GiNaC::sin(s.y), 2)));
  changed = false;
  ring.reduce_cosine_powers(ring.from_ex(GiNaC::cos(s.x) * GiNaC::sin(s.x)), changed);
  EXPECT_FALSE(changed);
}

TEST(polynomial, simplify_trigonometry_keeps_the_smaller_form) {
  const symbols s;
  // cos^2 alone is smaller than 1 - sin^2: kept; sin^2 + cos^2 collapses.
  expect_same(simplify_trigonometry(GiNaC::pow(GiNaC::cos(s.x), 2)), GiNaC::pow(GiNaC::cos(s.x), 2));
  expect_same(simplify_trigonometry(s.a * (GiNaC::pow(GiNaC::sin(s.x), 2) + GiNaC::pow(GiNaC::cos(s.x), 2))), s.a);
}

// The gravity coefficient of a 10-mass chain's first equation, as the display factors it:
// -g sum_{i <= j} l_i s_i m_j, with the symbols made in the order the display makes them
// (parameters g, m1, l1, ..., then the sines). GiNaC's factor did not finish on it for four of
// five seeds of std::rand.
TEST(bounded_factor, a_long_chain_coefficient_comes_out_with_its_common_factor) {
  std::vector<GiNaC::symbol> made;
  made.reserve(31);
  made.emplace_back("g");
  for (int i = 1; i <= 10; ++i) made.emplace_back("m" + std::to_string(i)), made.emplace_back("l" + std::to_string(i));
  for (int i = 0; i < 10; ++i) made.emplace_back("display_atom_" + std::to_string(i));
  const GiNaC::ex g = made[0];
  GiNaC::ex p = 0, sum = 0;
  for (int i = 0; i < 10; ++i)
    for (int j = i; j < 10; ++j) sum += made[2 + 2 * i] * made[21 + i] * made[1 + 2 * j];
  p = GiNaC::expand(-g * sum);
  const GiNaC::ex f = bounded_factor(p, GiNaC::factor_options::all);
  EXPECT_TRUE(GiNaC::expand(f - p).is_zero());
  ASSERT_TRUE(GiNaC::is_a<GiNaC::mul>(f)) << f;
  bool has_g = false, has_sum = false;
  for (std::size_t k = 0; k < f.nops(); ++k) {
    has_g = has_g || f.op(k).is_equal(g);
    has_sum = has_sum || (GiNaC::is_a<GiNaC::add>(f.op(k)) && f.op(k).nops() == 55);
  }
  EXPECT_TRUE(has_g && has_sum) << f;
}

TEST(bounded_factor, factors_small_polynomials_and_leaves_large_ones_expanded) {
  const symbols s;
  const GiNaC::ex small = GiNaC::expand(3 * s.c * s.c * GiNaC::pow(s.x + s.y, 2) * (s.x - s.a));
  const GiNaC::ex f = bounded_factor(small);
  EXPECT_TRUE(GiNaC::expand(f - small).is_zero());
  EXPECT_TRUE(f.is_equal(GiNaC::factor(small))) << f;  // as GiNaC factors it
  // (a1 + ... + a7)(b1 + ... + b7): 14 symbols, more than max_factored_variables.
  std::vector<GiNaC::symbol> a, b;
  GiNaC::ex sa = 0, sb = 0;
  for (int i = 0; i < 7; ++i) a.emplace_back("a" + std::to_string(i)), b.emplace_back("b" + std::to_string(i));
  for (int i = 0; i < 7; ++i) sa += a[i], sb += b[i];
  static_assert(max_factored_variables < 14);
  const GiNaC::ex large = GiNaC::expand(2 * s.x * sa * sb);
  const GiNaC::ex g = bounded_factor(large);
  EXPECT_TRUE(GiNaC::expand(g - large).is_zero());
  ASSERT_TRUE(GiNaC::is_a<GiNaC::mul>(g)) << g;  // 2 x (the 49 products, expanded)
  std::size_t sums = 0;
  for (std::size_t k = 0; k < g.nops(); ++k) sums += GiNaC::is_a<GiNaC::add>(g.op(k)) ? g.op(k).nops() : 0;
  EXPECT_EQ(sums, 49u) << g;
}

// Found by comparing elgen derive's output on the odd models: odd_constants has a theta^1000 term,
// and factoring the degree-999 polynomial of its derivative ran for minutes.
TEST(bounded_factor, leaves_polynomials_of_high_degree_expanded) {
  const symbols s;
  const GiNaC::ex high = GiNaC::expand(7 * s.x * (GiNaC::pow(s.x, 998) - 3 * s.a));
  const GiNaC::ex f = bounded_factor(high);
  EXPECT_TRUE(GiNaC::expand(f - high).is_zero());
  ASSERT_TRUE(GiNaC::is_a<GiNaC::mul>(f)) << f;  // 7 x (x^998 - 3 a), the content out, the rest as it is
  static_assert(max_factored_degree < 998);
  const GiNaC::ex low = GiNaC::expand(GiNaC::pow(s.x, 4) - 1);
  EXPECT_TRUE(bounded_factor(low).is_equal(GiNaC::factor(low)));  // (x - 1)(x + 1)(x^2 + 1)
}

}  // namespace
}  // namespace elgen
