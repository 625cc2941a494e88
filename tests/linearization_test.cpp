// Small oscillations about an equilibrium (elgen derive --linearize) against hand derivations:
// the orthogonal pendulum about the bottom is two independent pendulums (the paper's (5.1): M0
// and K0 diagonal, sqrt(g/l1) and sqrt(g/l2)); the double pendulum of equal links has
// omega^2 = (2 -+ sqrt(2)) g/l with the shapes theta2/theta1 = +-sqrt(2); the inverted pendulum
// is unstable; a damped oscillator keeps its C0; points that are not equilibria and names that
// are not the model's are refused.
#include "linearization.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "check.hpp"
#include "euler_lagrange.hpp"
#include "events.hpp"
#include "expression.hpp"
#include "polynomial.hpp"
#include "report.hpp"
#include "test_support.hpp"

using namespace elgen;

namespace {

bool same(const model& m, const GiNaC::ex& a, const std::string& b) {
  return simplify_trigonometry(GiNaC::normal(a - parse_expression(b, m.table))).is_zero();
}

struct linearized {
  model m;
  derivation d;
  small_oscillations s;
  linearized(const model& file, const std::vector<std::string>& about)
      : m(file), d(derive(m)), s(linearize(m, d, about)) {}
};

}  // namespace

TEST(linearization, the_orthogonal_pendulum_is_two_independent_pendulums_about_the_bottom) {
  const linearized x(read_model(elgen::testing::model_path("orthogonal_pendulum")), {"theta1=0", "theta2=0"});
  const model& m = x.m;
  EXPECT_TRUE(same(m, x.s.mass(0, 0), "(m1 + m2)*l1^2"));
  EXPECT_TRUE(same(m, x.s.mass(0, 1), "0"));  // m2 l1 l2 sin(theta1) sin(theta2) at 0
  EXPECT_TRUE(same(m, x.s.mass(1, 1), "m2*l2^2"));
  EXPECT_TRUE(same(m, x.s.stiffness(0, 0), "(m1 + m2)*g*l1"));
  EXPECT_TRUE(same(m, x.s.stiffness(0, 1), "0"));
  EXPECT_TRUE(same(m, x.s.stiffness(1, 1), "m2*g*l2"));
  EXPECT_FALSE(x.s.damped);
  ASSERT_EQ(x.s.modes.size(), 2u);
  // By increasing frequency at the defaults (l2 = 2.5 > l1 = 2): the lower pendulum first.
  const double g = 9.8, l1 = 2, l2 = 2.5;
  ASSERT_TRUE(x.s.modes[0].omega && x.s.modes[1].omega);
  EXPECT_TRUE(same(m, *x.s.modes[0].omega, "sqrt(g/l2)"));
  EXPECT_TRUE(same(m, *x.s.modes[1].omega, "sqrt(g/l1)"));
  EXPECT_NEAR(x.s.modes[0].omega_squared, g / l2, 1e-12);
  EXPECT_NEAR(x.s.modes[1].omega_squared, g / l1, 1e-12);
  EXPECT_NEAR(x.s.modes[0].shape[0], 0, 1e-12);
  EXPECT_NEAR(x.s.modes[0].shape[1], 1, 1e-12);
  EXPECT_NEAR(x.s.modes[1].shape[0], 1, 1e-12);
  EXPECT_NEAR(x.s.modes[1].shape[1], 0, 1e-12);
}

TEST(linearization, the_double_pendulums_modes_are_two_minus_and_plus_root_two_g_over_l) {
  const linearized x(read_model(elgen::testing::model_path("double_pendulum")), {"theta1=0", "theta2=0"});
  // m1 = m2 = m, l1 = l2 = l: M0 = m l^2 [[2, 1], [1, 1]], K0 = m g l [[2, 0], [0, 1]],
  // det(K0 - w M0) = 0 gives w = (2 -+ sqrt(2)) g/l, v = (1, +-sqrt(2)).
  const double g = 9.8, l = 1;
  ASSERT_EQ(x.s.modes.size(), 2u);
  EXPECT_NEAR(x.s.modes[0].omega_squared, (2 - std::sqrt(2.0)) * g / l, 1e-12);
  EXPECT_NEAR(x.s.modes[1].omega_squared, (2 + std::sqrt(2.0)) * g / l, 1e-12);
  EXPECT_NEAR(x.s.modes[0].shape[1] / x.s.modes[0].shape[0], std::sqrt(2.0), 1e-10);   // in phase
  EXPECT_NEAR(x.s.modes[1].shape[1] / x.s.modes[1].shape[0], -std::sqrt(2.0), 1e-10);  // against
  // The closed forms (GiNaC's roots of the quadratic) are these at the defaults.
  for (const normal_mode& mode : x.s.modes) {
    ASSERT_TRUE(mode.omega.has_value());
    GiNaC::exmap at;
    for (const auto& p : x.m.parameters) at[p.symbol] = GiNaC::numeric(p.value);
    const double w = GiNaC::ex_to<GiNaC::numeric>(GiNaC::evalf(mode.omega->subs(at))).to_double();
    EXPECT_NEAR(w * w, mode.omega_squared, 1e-10);
  }
}

TEST(linearization, the_inverted_pendulum_is_unstable_and_says_so) {
  const linearized x(read_model(elgen::testing::model_path("simple_pendulum")), {"theta=Pi"});
  ASSERT_EQ(x.s.modes.size(), 1u);
  EXPECT_NEAR(x.s.modes[0].omega_squared, -9.8, 1e-12);  // -g/l
  ASSERT_TRUE(x.s.modes[0].omega_squared_expression.has_value());
  EXPECT_TRUE(same(x.m, *x.s.modes[0].omega_squared_expression, "-g/l"));
  const events_derivation e = derive_events(x.m, x.d);
  const std::string text = derivation_report(x.m, x.d, e, report_format::text, &x.s);
  EXPECT_NE(text.find("omega_1^2 = -g/l = -9.8 at the defaults: unstable"), std::string::npos) << text;
  const std::string json = derivation_report(x.m, x.d, e, report_format::json, &x.s);
  EXPECT_NE(json.find("\"value\": null, \"omega_squared\": -9.8000000000000007, \"stable\": false"), std::string::npos)
      << json;
}

TEST(linearization, a_damped_oscillator_keeps_its_damping_and_the_modes_of_m_and_k) {
  const model m = parse_model(R"toml(name = "damped"
[parameters]
m = 2
k = 8
c = 0.5
[coordinates]
x = { initial = 1, velocity = 0 }
[lagrangian]
L = "1/2*m*x_dot^2 - 1/2*k*x^2"
[forces]
dissipation = "1/2*c*x_dot^2"
)toml",
                              "damped.toml");
  const linearized x(m, {"x=0"});
  EXPECT_TRUE(x.s.damped);
  EXPECT_TRUE(same(x.m, x.s.damping(0, 0), "c"));
  EXPECT_TRUE(same(x.m, x.s.stiffness(0, 0), "k"));
  ASSERT_TRUE(x.s.modes[0].omega.has_value());
  EXPECT_TRUE(same(x.m, *x.s.modes[0].omega, "sqrt(k/m)"));
  EXPECT_NEAR(x.s.modes[0].omega_squared, 4, 1e-12);
}

TEST(linearization, points_that_are_not_equilibria_and_names_that_are_not_the_models_are_refused) {
  const model m = read_model(elgen::testing::model_path("simple_pendulum"));
  const derivation d = derive(m);
  const auto message = [&](const std::vector<std::string>& about) {
    try {
      linearize(m, d, about);
    } catch (const linearization_error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message({"theta=0.3"}).find("not an equilibrium: the force on theta there is"), std::string::npos);
  EXPECT_NE(message({"phi=0"}).find("'phi' is not a coordinate or a control"), std::string::npos);
  EXPECT_NE(message({"theta"}).find("write NAME=VALUE"), std::string::npos);
  EXPECT_NE(message({"theta=theta_dot"}).find("a value is an expression of the parameters"), std::string::npos);
  EXPECT_EQ(message({"theta=0"}), "accepted");
  // A driven pendulum has no fixed point.
  const model driven = read_model(elgen::testing::model_path("damped_driven_pendulum"));
  const derivation dd = derive(driven);
  try {
    linearize(driven, dd, {"theta=0"});
    ADD_FAILURE() << "linearized a driven model";
  } catch (const linearization_error& e) {
    EXPECT_NE(std::string(e.what()).find("depends on t"), std::string::npos) << e.what();
  }
  // The spherical pendulum's coordinates are singular at the pole: no modes there.
  const model sp = read_model(elgen::testing::model_path("spherical_pendulum"));
  const derivation spd = derive(sp);
  EXPECT_THROW(linearize(sp, spd, {"theta=0"}), linearization_error);
}

// [[expect]] what = "frequencies" with about = {...}: a hand list of the normal-mode frequencies.
TEST(linearization, a_hand_list_of_frequencies_is_checked_exactly_numerically_and_can_differ) {
  const model op = read_model(elgen::testing::model_path("orthogonal_pendulum"));
  const derivation opd = derive(op);
  const events_derivation ope = derive_events(op, opd);
  const std::vector<std::pair<std::string, std::string>> bottom = {{"theta1", "0"}, {"theta2", "0"}};
  const auto check = [&](const model& m, const derivation& d, const events_derivation& e, const std::string& value) {
    return check_one(m, d, e, "frequencies", value, {}, {}, {}, bottom);
  };
  const check_result both = check(op, opd, ope, "[sqrt(g/l2), sqrt(g/l1)]");
  EXPECT_EQ(both.outcome, check_result::verdict::agrees) << both.detail;
  EXPECT_EQ(both.detail, "agrees: the normal-mode frequencies about theta1 = 0, theta2 = 0");
  EXPECT_EQ(check(op, opd, ope, "[sqrt(g/l1), sqrt(g/l2)]").outcome, check_result::verdict::agrees);  // any order
  const check_result wrong = check(op, opd, ope, "[sqrt(g/l1), sqrt(g/(2*l2))]");
  ASSERT_EQ(wrong.outcome, check_result::verdict::differs) << wrong.detail;
  EXPECT_FALSE(wrong.witness.empty());
  const check_result one = check(op, opd, ope, "[sqrt(g/l1)]");
  EXPECT_EQ(one.outcome, check_result::verdict::differs);
  EXPECT_NE(one.detail.find("it lists 1 frequencies; the small oscillations about theta1 = 0, theta2 = 0 have 2"),
            std::string::npos)
      << one.detail;
  // The double pendulum's, by hand from m1 l1 l2 w^2 - g (m1+m2)(l1+l2) w + (m1+m2) g^2 = 0,
  // written otherwise than GiNaC's roots.
  const model dp = read_model(elgen::testing::model_path("double_pendulum"));
  const derivation dpd = derive(dp);
  const events_derivation dpe = derive_events(dp, dpd);
  const std::string root = "sqrt((m1+m2)*((m1+m2)*(l1+l2)^2 - 4*m1*l1*l2))";
  const check_result general = check(
      dp, dpd, dpe,
      "[sqrt(g*((m1+m2)*(l1+l2) - " + root + ")/(2*m1*l1*l2)), sqrt(g*((m1+m2)*(l1+l2) + " + root + ")/(2*m1*l1*l2))]");
  EXPECT_TRUE(general.outcome == check_result::verdict::agrees ||
              general.outcome == check_result::verdict::agrees_numerically)
      << general.detail;
  // (2 -+ sqrt 2) g/l holds for equal links only: at other parameters it differs.
  const check_result equal = check(dp, dpd, dpe, "[sqrt((2 - sqrt(2))*g/l1), sqrt((2 + sqrt(2))*g/l1)]");
  EXPECT_EQ(equal.outcome, check_result::verdict::differs) << equal.detail;
  // An about that is no equilibrium cannot be checked.
  const check_result tilted = check_one(op, opd, ope, "frequencies", "[1, 2]", {}, {}, {}, {{"theta1", "0.3"}});
  EXPECT_EQ(tilted.outcome, check_result::verdict::error);
  EXPECT_NE(tilted.detail.find("not an equilibrium"), std::string::npos) << tilted.detail;
}
