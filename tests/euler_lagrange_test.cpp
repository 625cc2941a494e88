// Derived equations against independent hand derivations.
#include "euler_lagrange.hpp"

#include <gtest/gtest.h>

#include "expression.hpp"
#include "test_support.hpp"

using namespace elgen;
using namespace elgen::testing;
using GiNaC::ex;

namespace {

// Relative agreement for comparing a derived expression with a hand-typed one at random points;
// both are evaluated at 40 digits, so 1e-12 leaves a wide margin for genuine agreement while any
// wrong term shows up at order one.
constexpr double derivation_tolerance = 1e-12;

ex parse(const model& m, const std::string& text) { return parse_expression(text, m.table); }

// A hand-written equation "d/dt(P) = R" of the paper, as P and R; returns the residual
// d/dt P − R with the total time derivative written out.
ex paper_equation(const model& m, const std::string& momentum, const std::string& rhs) {
  return total_time_derivative(m, parse(m, momentum)) - parse(m, rhs);
}

void expect_agree_at_random_points(const model& m, const ex& derived, const ex& expected, const std::string& what,
                                   int points = 25) {
  precision_guard digits(40);
  std::mt19937_64 rng(12345);
  for (int i = 0; i < points; ++i) {
    const auto p = random_point(m, rng);
    const double a = as_double(value_at(derived, p)), b = as_double(value_at(expected, p));
    EXPECT_LE(relative_difference(a, b, 1e-300), derivation_tolerance)
        << what << " at point " << i << ": " << a << " vs " << b;
  }
}

}  // namespace

TEST(euler_lagrange, orthogonal_pendulum_agrees_with_paper_5_3_and_5_4) {
  const model m = read_model(model_path("orthogonal_pendulum"));
  const derivation d = derive(m);
  // (5.3) d/dt((m1+m2) l1² θ1' + m2 l1 l2 θ2' sinθ1 sinθ2) = m2 l1 l2 θ1' θ2' cosθ1 sinθ2 − (m1+m2) g l1 sinθ1
  const ex eq53 = paper_equation(m, "(m1+m2)*l1^2*theta1_dot + m2*l1*l2*theta2_dot*sin(theta1)*sin(theta2)",
                                 "m2*l1*l2*theta1_dot*theta2_dot*cos(theta1)*sin(theta2) - (m1+m2)*g*l1*sin(theta1)");
  // (5.4) d/dt(m2 l2² θ2' + m2 l1 l2 θ1' sinθ1 sinθ2) = m2 l1 l2 θ1' θ2' sinθ1 cosθ2 − m2 g l2 sinθ2
  const ex eq54 = paper_equation(m, "m2*l2^2*theta2_dot + m2*l1*l2*theta1_dot*sin(theta1)*sin(theta2)",
                                 "m2*l1*l2*theta1_dot*theta2_dot*sin(theta1)*cos(theta2) - m2*g*l2*sin(theta2)");
  expect_agree_at_random_points(m, d.residual[0], eq53, "(5.3)");
  expect_agree_at_random_points(m, d.residual[1], eq54, "(5.4)");
  // M q̈ − f is the same residual.
  for (std::size_t k = 0; k < 2; ++k) {
    ex Mqdd = -d.forcing[k];
    for (std::size_t j = 0; j < 2; ++j) Mqdd += d.mass_matrix(k, j) * m.coordinates[j].q_ddot;
    expect_agree_at_random_points(m, Mqdd, k == 0 ? eq53 : eq54, "M q'' - f");
  }
}

TEST(euler_lagrange, orthogonal_pendulum_lagrangian_and_energy_are_5_2_and_5_7) {
  const model m = read_model(model_path("orthogonal_pendulum"));
  const derivation d = derive(m);
  const ex L52 = parse(m,
                       "1/2*(m1+m2)*l1^2*theta1_dot^2 + 1/2*m2*l2^2*theta2_dot^2"
                       " + m2*l1*l2*theta1_dot*theta2_dot*sin(theta1)*sin(theta2)"
                       " + (m1+m2)*g*l1*cos(theta1) + m2*l2*g*cos(theta2)");
  const ex E57 = parse(m,
                       "1/2*(m1+m2)*l1^2*theta1_dot^2 + 1/2*m2*l2^2*theta2_dot^2"
                       " + m2*l1*l2*theta1_dot*theta2_dot*sin(theta1)*sin(theta2)"
                       " - (m1+m2)*g*l1*cos(theta1) - m2*g*l2*cos(theta2)");
  // After the trigonometric rewriting both are polynomials in sin, cos: exact comparison.
  EXPECT_TRUE(simplify_trigonometry(d.lagrangian - L52).is_zero()) << d.lagrangian;
  EXPECT_TRUE(simplify_trigonometry(d.energy - E57).is_zero()) << d.energy;
  ASSERT_TRUE(d.accelerations.has_value());
  EXPECT_TRUE(d.cyclic.empty());
}

TEST(euler_lagrange, simple_pendulum_is_exact) {
  const model m = read_model(model_path("simple_pendulum"));
  const derivation d = derive(m);
  const ex expected_M = parse(m, "m*l^2");
  const ex expected_f = parse(m, "-m*g*l*sin(theta)");
  EXPECT_TRUE((d.mass_matrix(0, 0) - expected_M).is_zero()) << d.mass_matrix(0, 0);
  EXPECT_TRUE((d.forcing[0] - expected_f).is_zero()) << d.forcing[0];
  ASSERT_TRUE(d.accelerations.has_value());
  EXPECT_TRUE(((*d.accelerations)[0] - parse(m, "-g/l*sin(theta)")).is_zero()) << (*d.accelerations)[0];
  EXPECT_TRUE((d.momenta[0] - parse(m, "m*l^2*theta_dot")).is_zero());
  EXPECT_TRUE((d.energy - parse(m, "1/2*m*l^2*theta_dot^2 - m*g*l*cos(theta)")).is_zero()) << d.energy;
}

TEST(euler_lagrange, dissipation_and_time_dependent_forces_enter_the_forcing) {
  const model m = read_model(model_path("damped_driven_pendulum"));
  const derivation d = derive(m);
  const ex expected = parse(m, "-m*g*l*sin(theta) - c*theta_dot + A*cos(w*t)");
  EXPECT_TRUE((d.forcing[0] - expected).is_zero()) << d.forcing[0];
  EXPECT_TRUE(d.cyclic.empty());
}

TEST(euler_lagrange, spherical_pendulum_has_a_cyclic_azimuth) {
  const model m = read_model(model_path("spherical_pendulum"));
  const derivation d = derive(m);
  ASSERT_EQ(d.cyclic.size(), 1u);
  EXPECT_EQ(m.coordinates[d.cyclic[0]].name, "phi");
  EXPECT_TRUE(simplify_trigonometry(d.momenta[1] - parse(m, "m*l^2*sin(theta)^2*phi_dot")).is_zero()) << d.momenta[1];
  // θ'' = sinθ cosθ φ'² − g/l sinθ
  ASSERT_TRUE(d.accelerations.has_value());
  expect_agree_at_random_points(m, (*d.accelerations)[0], parse(m, "sin(theta)*cos(theta)*phi_dot^2 - g/l*sin(theta)"),
                                "theta''");
  // φ'' = −2 cosθ/sinθ θ' φ'
  expect_agree_at_random_points(m, (*d.accelerations)[1], parse(m, "-2*cos(theta)/sin(theta)*theta_dot*phi_dot"),
                                "phi''");
}

TEST(euler_lagrange, planar_double_pendulum_matches_the_textbook) {
  const model m = read_model(model_path("double_pendulum"));
  const derivation d = derive(m);
  expect_agree_at_random_points(m, d.mass_matrix(0, 0), parse(m, "(m1+m2)*l1^2"), "M11");
  expect_agree_at_random_points(m, d.mass_matrix(0, 1), parse(m, "m2*l1*l2*cos(theta1-theta2)"), "M12");
  expect_agree_at_random_points(m, d.mass_matrix(1, 1), parse(m, "m2*l2^2"), "M22");
  expect_agree_at_random_points(m, d.forcing[0],
                                parse(m, "-m2*l1*l2*sin(theta1-theta2)*theta2_dot^2 - (m1+m2)*g*l1*sin(theta1)"), "f1");
  expect_agree_at_random_points(m, d.forcing[1],
                                parse(m, "m2*l1*l2*sin(theta1-theta2)*theta1_dot^2 - m2*g*l2*sin(theta2)"), "f2");
}

TEST(euler_lagrange, the_three_lagrangian_forms_give_the_same_equations) {
  const std::string head = "name = \"m\"\n[parameters]\ng = 9.8\nl = 1\nk = 2\n[coordinates]\nx = 0.3\n";
  const model by_L = parse_model(head + "[lagrangian]\nL = \"1/2*x_dot^2 - 1/2*k*x^2 - g*x\"\n", "m.toml");
  const model by_TV = parse_model(head + "[lagrangian]\nT = \"1/2*x_dot^2\"\nV = \"1/2*k*x^2 + g*x\"\n", "m.toml");
  const model by_body = parse_model(
      head + "[lagrangian]\nV = \"1/2*k*x^2\"\n[[body]]\nmass = \"1\"\nposition = [\"0\", \"x\"]\n", "m.toml");
  for (const model* m : {&by_L, &by_TV, &by_body}) {
    const derivation d = derive(*m);
    const ex x = m->table.at("x");
    EXPECT_TRUE((d.mass_matrix(0, 0) - 1).is_zero());
    EXPECT_TRUE((d.forcing[0] - (-m->table.at("k") * x - m->table.at("g"))).is_zero()) << d.forcing[0];
  }
}

TEST(euler_lagrange, controls_are_constant_between_events) {
  // Seated-swing-like: the control phi appears with its velocity in L; with phi constant the
  // equation of theta is (l²+a²) θ'' = −g l sinθ (3.6).
  const model m = parse_model(R"toml(name = "m"
[parameters]
m = 1
g = 9.8
l = 2
a = 0.3
[coordinates]
theta = 0.2
[controls]
phi = 0.1
[lagrangian]
L = "1/2*m*((l^2+a^2)*theta_dot^2 - 2*a^2*theta_dot*phi_dot + a^2*phi_dot^2) + m*g*l*cos(theta)"
)toml",
                              "m.toml");
  const derivation d = derive(m);
  ASSERT_TRUE(d.accelerations.has_value());
  EXPECT_TRUE(GiNaC::normal((*d.accelerations)[0] - parse(m, "-g*l*sin(theta)/(l^2+a^2)")).is_zero())
      << (*d.accelerations)[0];
  // The momentum is evaluated with phi_dot = 0 between events.
  EXPECT_TRUE(GiNaC::expand(d.momenta[0] - parse(m, "m*(l^2+a^2)*theta_dot")).is_zero()) << d.momenta[0];
}

TEST(euler_lagrange, total_time_derivative_is_the_chain_rule) {
  const model m = read_model(model_path("simple_pendulum"));
  const ex e = parse(m, "t*sin(theta)*theta_dot");
  const ex expected =
      parse(m, "sin(theta)*theta_dot + t*cos(theta)*theta_dot^2") + parse(m, "t*sin(theta)") * m.coordinates[0].q_ddot;
  EXPECT_TRUE((total_time_derivative(m, e) - expected).is_zero());
}

TEST(euler_lagrange, large_systems_get_no_closed_form) {
  const model m = read_model(model_path("planar_chain"));
  derive_options o;
  o.max_closed_form_coordinates = 2;
  const derivation d = derive(m, o);
  EXPECT_FALSE(d.accelerations.has_value());
  EXPECT_FALSE(d.closed_form_accelerations);
}

TEST(euler_lagrange, code_generation_skips_the_displayed_quotient_but_keeps_the_closed_form) {
  const model m = read_model(model_path("orthogonal_pendulum"));
  derive_options o;
  o.steps = false;  // as `elgen generate`
  const derivation d = derive(m, o);
  EXPECT_TRUE(d.closed_form_accelerations);
  EXPECT_FALSE(d.accelerations.has_value());
  EXPECT_TRUE(derive(m).closed_form_accelerations);
  EXPECT_TRUE(derive(m).accelerations.has_value());
}

TEST(euler_lagrange, singular_everywhere_sees_the_pythagorean_identity) {
  GiNaC::realsymbol a("a"), b("b"), c("c"), x("x");
  const ex cos2 = GiNaC::pow(GiNaC::cos(x), 2), sin2 = GiNaC::pow(GiNaC::sin(x), 2);
  EXPECT_TRUE(singular_everywhere(GiNaC::matrix{{a, b}, {a * c, b * c}}));
  EXPECT_TRUE(singular_everywhere(GiNaC::matrix{{cos2, 1}, {1 - sin2, 1}}));  // det = cos^2 + sin^2 - 1
  EXPECT_FALSE(singular_everywhere(GiNaC::matrix{{cos2, 1}, {1, 1}}));
  EXPECT_FALSE(singular_everywhere(GiNaC::matrix{{a, 0, 0}, {0, b, 0}, {0, 0, c}}));
  EXPECT_TRUE(singular_everywhere(GiNaC::matrix{{1 / (a + b), 1}, {1, a + b}}));  // through GiNaC
}
