// elgen check: hand-derived forms against the derivation, decided exactly where GiNaC can and
// at high precision where it cannot, with witnesses for what differs.
#include "check.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cctype>
#include <map>

#include "equation_match.hpp"
#include "expression.hpp"
#include "report.hpp"
#include "rope_model.hpp"
#include "test_support.hpp"
#include "trig_forms.hpp"

using namespace elgen;
using ::testing::HasSubstr;
using ::testing::Not;
using verdict = check_result::verdict;

namespace {

struct fixture {
  model m;
  derivation d;
  events_derivation e;
  explicit fixture(const std::string& name)
      : m(read_model(elgen::testing::model_path(name))), d(derive(m)), e(derive_events(m, d)) {}
  check_result check(const std::string& what, const std::string& value) const {
    return check_one(m, d, e, what, value);
  }
};

bool agrees(const check_result& r) { return r.outcome == verdict::agrees || r.outcome == verdict::agrees_numerically; }

}  // namespace

TEST(check, an_equation_agrees_in_any_arrangement) {
  const fixture f("simple_pendulum");
  for (const char* form : {"m*l^2*theta_ddot = -m*g*l*sin(theta)",        // as derived
                           "m*l^2*theta_ddot + m*g*l*sin(theta) = 0",     // terms moved
                           "2*m*l^2*theta_ddot = -2*m*g*l*sin(theta)",    // multiplied by 2
                           "l^2*theta_ddot = -g*l*sin(theta)",            // divided by m
                           "dt(m*l^2*theta_dot) = -m*g*l*sin(theta)"}) {  // with dt(...)
    const check_result r = f.check("equation.theta", form);
    EXPECT_TRUE(agrees(r)) << form << ": " << r.detail;
  }
}

TEST(check, wrong_sign_coefficient_or_missing_term_differ_with_a_witness) {
  const fixture f("double_pendulum");
  // M11 = (m1+m2) l1², M12 = m2 l1 l2 cos(θ1−θ2): a wrong coefficient and a missing term.
  const check_result coefficient = f.check("mass_matrix.1.1", "(m1+2*m2)*l1^2");
  ASSERT_EQ(coefficient.outcome, verdict::differs) << coefficient.detail;
  EXPECT_NE(coefficient.hand_value, coefficient.derived_value);
  EXPECT_EQ(coefficient.difference, "m2*l1^2");        // the simplest form of hand − derived
  EXPECT_THAT(coefficient.point, HasSubstr("m2 = "));  // (M11 reads no coordinate: none is shown)
  EXPECT_THAT(coefficient.point, Not(HasSubstr("theta1 = ")));
  const check_result missing = f.check("mass_matrix.theta1.theta1", "m1*l1^2");
  ASSERT_EQ(missing.outcome, verdict::differs);
  EXPECT_EQ(missing.difference, "-m2*l1^2");
  const fixture s("simple_pendulum");
  const check_result sign = s.check("equation.theta", "m*l^2*theta_ddot = m*g*l*sin(theta)");
  ASSERT_EQ(sign.outcome, verdict::differs);
  // On the dynamics the wrong equation leaves m l² θ'' − m g l sinθ = −2 m g l sinθ over.
  EXPECT_EQ(sign.difference, "-2*g*l*m*sin(theta)");
  const check_result energy = s.check("energy", "1/2*m*l^2*theta_dot^2 + m*g*l*cos(theta)");
  ASSERT_EQ(energy.outcome, verdict::differs);
  EXPECT_EQ(energy.difference, "2*g*l*m*cos(theta)");
}

TEST(check, identities_the_normal_form_misses_still_agree) {
  const fixture f("double_pendulum");
  // The derivation has cos θ1 cos θ2 + sin θ1 sin θ2; this is cos(θ1 − θ2).
  const check_result r = f.check("mass_matrix.1.2", "m2*l1*l2*cos(theta1 - theta2)");
  EXPECT_TRUE(agrees(r)) << r.detail;
  const fixture s("simple_pendulum");
  // sin² + cos² = 1 and a double angle: −m g l cosθ = −m g l (2 cos²(θ/2) − 1).
  const check_result pythagoras =
      s.check("energy", "1/2*m*l^2*theta_dot^2*(sin(theta)^2 + cos(theta)^2) - m*g*l*cos(theta)");
  EXPECT_TRUE(agrees(pythagoras)) << pythagoras.detail;
  const check_result double_angle = s.check("energy", "1/2*m*l^2*theta_dot^2 - m*g*l*(2*cos(theta/2)^2 - 1)");
  EXPECT_TRUE(agrees(double_angle)) << double_angle.detail;
  EXPECT_EQ(double_angle.detail, "agrees numerically (12 points, 60 digits)");
  const check_result sine = f.check("output.x2", "l1*sin(theta1) + 2*l2*sin(theta2/2)*cos(theta2/2)");
  EXPECT_TRUE(agrees(sine)) << sine.detail;
}

TEST(check, a_relative_difference_of_1e_20_is_told_apart) {
  const fixture s("simple_pendulum");
  const check_result r = s.check("momentum.theta", "(1 + 10^(-20))*m*l^2*theta_dot");
  EXPECT_EQ(r.outcome, verdict::differs) << r.detail;
  const check_result same = s.check("momentum.theta", "(1 + 0*10^(-20))*m*l^2*theta_dot");
  EXPECT_EQ(same.outcome, verdict::agrees);
}

TEST(check, accelerations_are_checked_against_the_dynamics_even_without_a_closed_form) {
  const fixture c("planar_chain");
  ASSERT_FALSE(c.d.accelerations.has_value());
  // The chain's first equation, M q'' − f with the derived M and f, must agree; twice it too.
  std::string lhs;
  const auto text = [](const GiNaC::ex& e) {
    std::ostringstream s;
    s << e;
    return s.str();
  };
  for (std::size_t j = 0; j < 3; ++j)
    lhs += (j ? " + (" : "(") + text(c.d.mass_matrix(0, j)) + ")*" + c.m.coordinates[j].name + "_ddot";
  const check_result r = c.check("equation.theta1", lhs + " = " + text(c.d.forcing[0]));
  EXPECT_TRUE(agrees(r)) << r.detail;
  const check_result wrong = c.check("equation.theta1", lhs + " = 0");
  EXPECT_EQ(wrong.outcome, verdict::differs);
}

TEST(check, reports_and_exit_rules) {
  const fixture s("simple_pendulum");
  check_result good = s.check("energy", "1/2*m*l^2*theta_dot^2 - m*g*l*cos(theta)");
  good.source = "book (1)";
  check_result bad = s.check("energy", "m*l^2*theta_dot^2 - m*g*l*cos(theta)");
  bad.source = "student";
  check_result marked = bad;
  marked.expected_differs = true;
  EXPECT_FALSE(good.unexpected());
  EXPECT_TRUE(bad.unexpected());
  EXPECT_FALSE(marked.unexpected());
  const std::string text = check_report({good, bad, marked}, false);
  EXPECT_THAT(text, HasSubstr("book (1): energy: agrees\n"));
  EXPECT_THAT(text, HasSubstr("student: energy: differs\n  at theta = "));
  EXPECT_THAT(text, HasSubstr("differs (as expected)"));
  EXPECT_THAT(text, HasSubstr("difference (hand - generated) = "));
  const std::string json = check_report({good, bad}, true);
  EXPECT_THAT(json, HasSubstr("\"verdict\": \"agrees\""));
  EXPECT_THAT(json, HasSubstr("\"witness\": {\"point\": "));
  const check_result nonsense = s.check("velocity.theta", "1");
  EXPECT_EQ(nonsense.outcome, verdict::error);
  EXPECT_THAT(nonsense.detail, HasSubstr("unknown kind 'velocity'"));
}

TEST(check, lagrangians_conservation_laws_and_local_names) {
  const fixture s("seated_swing");
  // L with the body's rate phi_dot: the phi_dot terms are compared too.
  EXPECT_EQ(s.check("lagrangian",
                    "1/2*m*((l^2+a^2)*theta_dot^2 - 2*a^2*theta_dot*phi_dot + a^2*phi_dot^2) + m*g*l*cos(theta)")
                .outcome,
            verdict::agrees);
  const check_result no_rate = s.check("lagrangian", "1/2*m*(l^2+a^2)*theta_dot^2 + m*g*l*cos(theta)");
  ASSERT_EQ(no_rate.outcome, verdict::differs);
  EXPECT_THAT(no_rate.difference, HasSubstr("phi_dot"));
  // A conserved quantity, with or without a name for its constant; a wrong one differs.
  EXPECT_EQ(s.check("conserved", "1/2*theta_dot^2 - g*l/(l^2+a^2)*cos(theta) = E").outcome, verdict::agrees);
  EXPECT_EQ(s.check("conserved", "E = 1/2*theta_dot^2 - g*l/(l^2+a^2)*cos(theta)").outcome, verdict::agrees);
  EXPECT_EQ(s.check("conserved", "1/2*theta_dot^2 - g/l*cos(theta)").outcome, verdict::differs);
  EXPECT_EQ(s.check("conserved", "theta_dot = l").outcome, verdict::error);  // l is not a new name
  // Local names of a hand derivation.
  EXPECT_EQ(check_one(s.m, s.d, s.e, "acceleration.theta", "-g*l*sin(theta)/J", {}, {{"J", "l^2 + a^2"}}).outcome,
            verdict::agrees);
  EXPECT_EQ(check_one(s.m, s.d, s.e, "acceleration.theta", "-g*l*sin(theta)/J", {}, {{"J", "l^2"}}).outcome,
            verdict::differs);
  EXPECT_EQ(check_one(s.m, s.d, s.e, "acceleration.theta", "1", {}, {{"l", "2"}}).outcome, verdict::error);
}

TEST(check, jump_equations_with_brackets_and_assumptions) {
  const fixture s("seated_swing");
  for (const char* event : {"jump.lean_back", "jump.sit_up"}) {
    EXPECT_EQ(s.check(event, "[theta] = a^2/(l^2+a^2)*[phi]").outcome, verdict::agrees) << event;
    EXPECT_EQ(s.check(event, "(l^2+a^2)*[theta] - a^2*[phi] = 0").outcome, verdict::agrees) << event;
    const check_result wrong = s.check(event, "[theta] = a^2/l^2*[phi]");
    EXPECT_EQ(wrong.outcome, verdict::differs) << event;
  }
  EXPECT_EQ(s.check("jump.lean_back", "[theta_dot] = 0").outcome, verdict::agrees);
  EXPECT_EQ(s.check("jump.nowhere", "[theta] = 0").outcome, verdict::error);
  const fixture st("standing_swing");
  // [L^2 theta_dot] = 0 with L the control 'length'; (4.4) holds for a squatting child only.
  EXPECT_EQ(check_one(st.m, st.d, st.e, "jump.stand", "[L^2*theta_dot] = 0", {}, {{"L", "length"}}).outcome,
            verdict::agrees);
  EXPECT_EQ(check_one(st.m, st.d, st.e, "jump.stand", "[L*theta_dot] = 0", {}, {{"L", "length"}}).outcome,
            verdict::differs);
  const std::vector<std::pair<std::string, std::string>> lengths{{"L_st", "l - h"}, {"L_sq", "l - alpha*h"}};
  EXPECT_EQ(check_one(st.m, st.d, st.e, "jump.stand.theta_dot", "(L_sq/L_st)^2*theta_dot", {}, lengths).outcome,
            verdict::differs);  // at any length before standing
  EXPECT_EQ(check_one(st.m, st.d, st.e, "jump.stand.theta_dot", "(L_sq/L_st)^2*theta_dot", {}, lengths,
                      {{"length", "l - alpha*h"}})
                .outcome,
            verdict::agrees);
  EXPECT_EQ(check_one(st.m, st.d, st.e, "jump.stand.theta_dot", "(L_sq/L_st)^3*theta_dot", {}, lengths,
                      {{"length", "l - alpha*h"}})
                .outcome,
            verdict::differs);
  const check_result statement = st.check("statement", "anything at all");
  EXPECT_EQ(statement.outcome, verdict::not_checked);
  EXPECT_FALSE(statement.unexpected());
}

namespace {

struct sheet_entry {
  const char* source;
  verdict status;
  const char* mistake;  // for a single mistake: the wrong term minus the right one (any constant factor)
};

// Every entry of a student sheet gets its status; a single mistake's difference has at most two
// terms and is the mistake up to a constant factor.
void expect_sheet(const std::string& file, const std::vector<sheet_entry>& want) {
  const model m = read_model(std::string(ELGEN_TEST_DIR) + "/models/" + file);
  const derivation d = derive(m);
  const events_derivation e = derive_events(m, d);
  const std::vector<check_result> results = check_expectations(m, d, e);
  ASSERT_EQ(results.size(), want.size()) << file;
  GiNaC::symtab table = m.table;
  for (const auto& c : m.coordinates) table[c.name + "_ddot"] = c.q_ddot;
  for (std::size_t i = 0; i < want.size(); ++i) {
    const check_result& r = results[i];
    EXPECT_EQ(r.source, want[i].source);
    EXPECT_EQ(status_name(r.outcome), std::string(status_name(want[i].status)))
        << r.source << ": " << r.what << " = " << r.value << ": " << r.detail;
    if (!want[i].mistake || r.outcome != verdict::differs) continue;
    const GiNaC::ex difference = parse_expression(r.difference, table);
    const GiNaC::ex mistake = parse_expression(want[i].mistake, table);
    EXPECT_LE(term_count(difference), 2u) << r.source << ": " << r.difference;  // as shown, expanded
    const GiNaC::ex ratio = GiNaC::normal(trig_canonical(difference) / trig_canonical(mistake));
    EXPECT_FALSE(ratio.is_zero()) << r.source;
    EXPECT_FALSE(depends_on_state(m, ratio)) << r.source << ": difference " << r.difference << " is not "
                                             << want[i].mistake << " up to a constant (ratio " << ratio << ")";
  }
}

}  // namespace

TEST(check_sheet, a_double_pendulum_sheet_gets_every_verdict_right) {
  const verdict A = verdict::agrees, D = verdict::differs;
  expect_sheet("double_pendulum_sheet.toml",
               {{"D1", A, nullptr},  // the textbook form
                {"D2", A, nullptr},  // divided by a length
                {"D3", A, nullptr},  // times -2, rearranged
                {"D4", A, nullptr},  // with dt(p)
                {"D5", A, nullptr},  // angle differences expanded
                {"D6", A, nullptr},
                {"D7", A, nullptr},  // divided by m2 l2
                {"D8", A, nullptr},  // sin(theta2 - theta1), moved across
                {"D9", A, nullptr},  // by index
                {"D10", A, nullptr},
                {"D11", A, nullptr},
                {"D12", verdict::agrees_up_to_constant, nullptr},
                {"D13", A, nullptr},
                {"D14", verdict::agrees_up_to_constant, nullptr},        // L + dt(theta1^2)
                {"D15", verdict::vacuous, nullptr},                      // 0 = 0
                {"D16", verdict::vacuous, nullptr},                      // theta1_ddot = theta1_ddot
                {"D17", D, nullptr},                                     // the theta2 equation
                {"D18", D, nullptr},                                     // the sum of both
                {"D19", verdict::agrees_up_to_factor, nullptr},          // times theta1_dot
                {"D20", verdict::agrees_up_to_factor, nullptr},          // times cos(theta2)
                {"D21", verdict::trivial, nullptr},                      // m1 g "conserved"
                {"D22", D, "m2*l1*l2*theta2_dot^2*sin(theta1-theta2)"},  // sign
                {"D23", D, "(m1+m2)*g*l1*sin(theta1)"},                  // missing term
                {"D24", D, "m2*l1*l2*theta2_ddot*cos(theta1-theta2)"},   // factor 2
                {"D25", D, "m2*l1*l2*theta2_ddot*(sin(theta1-theta2) - cos(theta1-theta2))"},  // sin for cos
                {"D26", D, "m2*l1^2*theta1_ddot"},                                             // wrong mass
                {"D27", D, "m2*(l1^2-l2^2)*theta2_ddot"},                                      // wrong length
                {"D28", D, "m2*l1*l2*(theta1_dot - theta1_dot^2)*sin(theta1-theta2)"},         // wrong power
                {"D29", D, "m2*g*l2*sin(theta2)"},                                             // sign of gravity
                {"D30", D, "(m1-m2)*g*l2*sin(theta2)"},                                        // wrong mass
                {"D31", D, "m2*l1*l2*theta1_ddot*cos(theta1-theta2)"}});                       // missing term
}

TEST(check_sheet, a_cart_pendulum_sheet_gets_every_verdict_right) {
  const verdict A = verdict::agrees, D = verdict::differs;
  expect_sheet("cart_pendulum_sheet.toml", {{"C1", A, nullptr},
                                            {"C2", A, nullptr},  // dt(p_x) = 0
                                            {"C3", A, nullptr},  // the textbook theta equation, divided by m l
                                            {"C4", A, nullptr},
                                            {"C5", A, nullptr},
                                            {"C6", A, nullptr},  // the cyclic momentum is conserved
                                            {"C7", A, nullptr},
                                            {"C8", D, nullptr},  // the theta equation filed under x
                                            {"C9", verdict::agrees_up_to_factor, nullptr},
                                            {"C10", D, "m*l*x_ddot*(sin(theta) - cos(theta))"},  // sin for cos
                                            {"C11", D, "m*l*theta_dot^2*sin(theta)"},            // sign
                                            {"C12", D, nullptr}});                               // not conserved
}

TEST(check_sheet, golden_verdict_lines) {
  const model m = read_model(std::string(ELGEN_TEST_DIR) + "/models/double_pendulum_sheet.toml");
  const derivation d = derive(m);
  const events_derivation e = derive_events(m, d);
  const std::string text = check_report(check_expectations(m, d, e), false);
  EXPECT_THAT(text, HasSubstr("D1: equation.theta1: agrees\n"));
  EXPECT_THAT(text, HasSubstr("D12: energy: agrees up to a constant: hand - derived = g*l1*m1 + g*l1*m2 + g*l2*m2\n"));
  EXPECT_THAT(text, HasSubstr("D15: equation.theta1: vacuous: it holds identically, with or without the dynamics\n"));
  EXPECT_THAT(text, HasSubstr("D17: equation.theta1: differs: it is the theta2 equation, not the theta1 equation\n"));
  EXPECT_THAT(text, HasSubstr("D18: equation.theta1: differs: it is a combination of the theta1 and theta2 equations "
                              "(factors 1, 1), not the theta1 equation\n"));
  EXPECT_THAT(text, HasSubstr("D19: equation.theta1: agrees up to the factor theta1_dot, which depends on the state: "
                              "not the theta1 equation itself\n"));
  EXPECT_THAT(text, HasSubstr("D21: conserved: trivial: "));
  EXPECT_THAT(text, HasSubstr("    difference (hand - generated) = -2*l1*l2*m2*theta2_dot^2*sin(theta1 - theta2)\n"));
  EXPECT_THAT(text, HasSubstr("    difference (hand - generated) = -m2*theta1_ddot*l1^2\n"));
  const std::string json = check_report(check_expectations(m, d, e), true);
  EXPECT_THAT(json, HasSubstr("\"status\": \"vacuous\""));
  EXPECT_THAT(json,
              HasSubstr("\"status\": \"agrees_up_to_factor\", \"verdict\": \"agrees up to the factor theta1_dot"));
  EXPECT_THAT(json, HasSubstr("\"witness\": {\"point\": {\"theta1\": "));
}

TEST(check_sheet, unknown_kinds_and_arities_are_named_before_the_value_is_parsed) {
  const fixture f("double_pendulum");
  const check_result typo = f.check("equations.theta1", "this is ( not parsed");
  EXPECT_EQ(typo.outcome, verdict::error);
  EXPECT_THAT(typo.detail, HasSubstr("unknown kind 'equations'; did you mean 'equation' (equation.<q>)?"));
  const check_result arity = f.check("equation", "theta1_ddot = 0");
  EXPECT_THAT(arity.detail, HasSubstr("'equation' is written equation.<q>"));
  const check_result far = f.check("zzzzzzzzzz", "1");
  EXPECT_THAT(far.detail, HasSubstr("unknown kind 'zzzzzzzzzz' Kinds: lagrangian"));
}

TEST(check_sheet, a_restated_reset_is_as_prescribed_and_not_counted_as_agreeing) {
  const fixture f("furze_pivot");
  const check_result r = f.check("jump.upper_buffer.theta1_dot", "-r*theta1_dot");
  EXPECT_EQ(r.outcome, verdict::as_prescribed) << r.detail;
  EXPECT_FALSE(r.agreeing());
  EXPECT_FALSE(r.unexpected());
  EXPECT_EQ(f.check("jump.upper_buffer.theta1_dot", "r*theta1_dot").outcome, verdict::differs);
}

TEST(check_sheet, a_configuration_jump_without_closed_form_is_checked_along_its_quadrature) {
  const model m = read_model(std::string(ELGEN_TEST_DIR) + "/models/slider_quadrature.toml");
  const derivation d = derive(m);
  const events_derivation e = derive_events(m, d);
  const std::vector<check_result> results = check_expectations(m, d, e);
  ASSERT_EQ(results.size(), 2u);
  EXPECT_EQ(results[0].outcome, verdict::agrees_numerically) << results[0].detail;
  EXPECT_THAT(results[0].detail, HasSubstr("against a quadrature of dq/du"));
  EXPECT_EQ(results[1].outcome, verdict::differs) << results[1].detail;
  EXPECT_FALSE(results[1].witness.empty());
  // The JSON says the configuration jumps by quadrature.
  EXPECT_THAT(derivation_report(m, d, e, report_format::json), HasSubstr("\"configuration_by_quadrature\": true"));
  // Where an antiderivative exists the jump is derived in closed form and checked exactly.
  const model push = read_model(std::string(ELGEN_TEST_DIR) + "/models/sideways_push.toml");
  const derivation dp = derive(push);
  for (const auto& r : check_expectations(push, dp, derive_events(push, dp)))
    EXPECT_EQ(r.outcome, verdict::agrees) << r.what << ": " << r.detail;
}

// An entry that cannot be checked is a mistake in the model file: its line is named, and a
// misspelt coordinate, event or output gets the nearest name.
TEST(check_sheet, entries_that_cannot_be_checked_name_their_line_and_the_nearest_name) {
  model m = parse_model(R"toml(name = "m"
[parameters]
g = 9.8
l = 1.5
[coordinates]
theta = 0.5
[lagrangian]
L = "1/2*l^2*theta_dot^2 + g*l*cos(theta)"
[[event]]
name = "bottom"
when = "theta"

[[expect]]
what = "acceleration.thta"
value = "-g/l*sin(theta)"

[[expect]]
what = "jump.botom.theta"
value = "theta"
)toml",
                        "models/m.toml");
  const derivation d = derive(m);
  const events_derivation e = derive_events(m, d);
  const auto results = check_expectations(m, d, e);
  ASSERT_EQ(results.size(), 2u);
  const std::string text = check_report(results, false);
  EXPECT_THAT(text, HasSubstr("models/m.toml:13: expect 1: acceleration.thta: cannot check: 'thta' is not a "
                              "coordinate (or an index from 1 to 1); did you mean 'theta'?\n"));
  EXPECT_THAT(text, HasSubstr("models/m.toml:17: expect 2: jump.botom.theta: cannot check: 'botom' is not an "
                              "event; did you mean 'bottom'?\n"));
  EXPECT_THAT(check_report(results, true), HasSubstr("\"location\": \"models/m.toml:13\""));
}

// constraint.<name>: a hand-derived rope force against the derived one (constraints.hpp), with
// the one-term difference for a sign slip and the nearest name for a misspelt constraint.
TEST(check_sheet, a_hand_derived_rope_force_is_checked_against_the_derived_one) {
  const std::string head = elgen::testing::rope_tension_model("rope", "0.3");
  auto entry = [](const std::string& what, const std::string& value) {
    return "[[expect]]\nwhat = \"" + what + "\"\nvalue = \"" + value + "\"\n";
  };
  const model m = parse_model(head + entry("constraint.tension", "m*l*theta_dot^2 + m*g*cos(theta)") +
                                  entry("constraint.tension", "m*l*theta_dot^2 - m*g*cos(theta)") +
                                  entry("constraint.tensoin", "0"),
                              "rope.toml");
  const derivation d = derive(m);
  const std::vector<check_result> r = check_expectations(m, d, derive_events(m, d));
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].outcome, verdict::agrees) << r[0].detail;
  EXPECT_EQ(r[1].outcome, verdict::differs) << r[1].detail;
  EXPECT_EQ(r[1].difference, "-2*g*m*cos(theta)");
  EXPECT_EQ(r[2].outcome, verdict::error);
  EXPECT_THAT(r[2].detail, HasSubstr("'tensoin' is not a constraint; did you mean 'tension'?"));
}

// A jump map holds where its event fires: a hand jump written with the guard substituted (a
// textbook writes sin(theta1) = -sin(theta_star) at the lower buffer) agrees, and a witness of one
// that differs lies on the guard, crossing it in its direction (issue: "differs" at a point off
// the guard, restitution 1.53).
TEST(check, a_jump_is_checked_on_its_events_guard) {
  const fixture f("furze_pivot_impact");
  // Newton's impulse at the buffer theta1 = -+theta_star, by hand with the guard substituted.
  EXPECT_TRUE(agrees(
      f.check("jump.lower_buffer.theta2_dot", "theta2_dot - (1 + r)*l1*theta1_dot*sin(theta_star)*sin(theta2)/l2")));
  EXPECT_TRUE(agrees(
      f.check("jump.upper_buffer.theta2_dot", "theta2_dot + (1 + r)*l1*theta1_dot*sin(theta_star)*sin(theta2)/l2")));
  const check_result wrong =
      f.check("jump.lower_buffer.theta2_dot", "theta2_dot + (1 + r)*l1*theta1_dot*sin(theta_star)*sin(theta2)/l2");
  ASSERT_EQ(wrong.outcome, verdict::differs) << wrong.detail;
  std::map<std::string, double> at(wrong.witness.begin(), wrong.witness.end());
  ASSERT_TRUE(at.count("theta1") && at.count("theta_star") && at.count("theta1_dot")) << wrong.point;
  EXPECT_NEAR(at["theta1"], -at["theta_star"], 1e-12) << wrong.point;  // on the guard
  EXPECT_LT(at["theta1_dot"], 0.0) << wrong.point;                     // falling through it
}

TEST(check, a_jump_at_a_guard_solved_by_newton_keeps_to_the_events_if) {
  // |theta1| = theta_star as one guard, theta1^2 - theta_star^2 (not linear in any variable),
  // the lower buffer picked by the event's 'if'.
  const std::string text = R"toml(name = "buffers"
[parameters]
g = 9.8
m1 = 1
m2 = 80
l1 = 0.05
l2 = 2.5
theta_star = 0.5
r = 0.3
[coordinates]
theta1 = { initial = 0.1, velocity = 0.659 }
theta2 = { initial = 0.2, velocity = 0 }
[[body]]
mass = "m1"
position = ["l1*sin(theta1)", "0", "-l1*cos(theta1)"]
[[body]]
mass = "m2"
position = ["l1*sin(theta1)", "l2*sin(theta2)", "-l1*cos(theta1) - l2*cos(theta2)"]
[[event]]
name = "lower"
when = "theta_star^2 - theta1^2"
direction = "falling"
if = "theta1 < 0"
impact = { restitution = "r" }
)toml";
  const model m = parse_model(text, "buffers.toml");
  const derivation d = derive(m);
  const events_derivation e = derive_events(m, d);
  const check_result right =
      check_one(m, d, e, "jump.lower.theta2_dot", "theta2_dot - (1 + r)*l1*theta1_dot*sin(theta_star)*sin(theta2)/l2");
  EXPECT_TRUE(agrees(right)) << right.detail;
  const check_result other_buffer =
      check_one(m, d, e, "jump.lower.theta2_dot", "theta2_dot + (1 + r)*l1*theta1_dot*sin(theta_star)*sin(theta2)/l2");
  ASSERT_EQ(other_buffer.outcome, verdict::differs) << other_buffer.detail;
  std::map<std::string, double> at(other_buffer.witness.begin(), other_buffer.witness.end());
  EXPECT_NEAR(at["theta1"], -at["theta_star"], 1e-12) << other_buffer.point;  // the 'if' picked the root
  EXPECT_LT(at["theta1_dot"], 0.0) << other_buffer.point;  // falling: theta1 moves out past -theta_star
}

// A witness names only what the comparison reads, each value to a few digits; an equation's is
// its residual (issue: 39-digit values, names with random values that occur nowhere in the
// entry, "generated = 0" unexplained).
TEST(check, a_witness_shows_the_names_the_comparison_reads_to_eight_digits) {
  const model m = parse_model(R"toml(name = "slider_pendulum"
[parameters]
m = 1
g = 9.8
l = 1
k = 3
[coordinates]
x = 0
theta = 0.3
[[body]]
mass = "m"
position = ["x", "0"]
[[body]]
mass = "m"
position = ["x + l*sin(theta)", "-l*cos(theta)"]
)toml",
                              "slider_pendulum.toml");
  const derivation d = derive(m);
  const events_derivation e = derive_events(m, d);
  const check_result p = check_one(m, d, e, "momentum.x", "2*m*x_dot");  // misses m l cos(theta) theta_dot
  ASSERT_EQ(p.outcome, verdict::differs);
  std::vector<std::string> names;
  for (const auto& [name, value] : p.witness) names.push_back(name);
  EXPECT_EQ(names, (std::vector<std::string>{"theta", "x_dot", "theta_dot", "m", "l"})) << p.point;
  EXPECT_EQ(p.point.find("k ="), std::string::npos) << p.point;
  EXPECT_EQ(p.point.find("g ="), std::string::npos) << p.point;
  for (const std::string& v : {p.hand_value, p.derived_value}) {
    std::size_t digits = 0;
    for (char ch : v.substr(0, v.find('e'))) digits += std::isdigit(static_cast<unsigned char>(ch)) != 0;
    EXPECT_LE(digits, 9u) << v;  // 8 significant digits (and a leading 0)
    EXPECT_NEAR(std::stod(v), 0, 1e9);
  }
  EXPECT_FALSE(p.equation);
  // An equation: its residual on the derived motion, which reads the equations' names too.
  const check_result q = check_one(m, d, e, "equation.theta", "l*theta_ddot + g*sin(theta) + cos(theta)*x_ddot = 1");
  ASSERT_EQ(q.outcome, verdict::differs);
  EXPECT_TRUE(q.equation);
  EXPECT_EQ(q.point.find("k ="), std::string::npos) << q.point;
  EXPECT_NE(q.point.find("g ="), std::string::npos) << q.point;
  const std::string text = check_report({q}, false);
  EXPECT_THAT(text, HasSubstr("hand-derived left - right side = ")) << text;
  EXPECT_THAT(text, HasSubstr("on the derived motion (must be 0)")) << text;
}

// order = { eps = N } with given = { m = "eps*M" }: a cart of mass M under a light pendulum bob
// (m = eps M). By hand, (M + m) x_ddot + m l (theta_ddot cos - theta_dot^2 sin) = 0 and
// l theta_ddot + x_ddot cos + g sin = 0 give theta_ddot = -g/l sin(theta) + O(eps) and
// x_ddot = eps (l theta_dot^2 sin + g sin cos) + O(eps^2).
TEST(check, an_asymptotic_entry_agrees_to_its_order_and_shows_the_leading_term_where_not) {
  const model m = parse_model(R"toml(name = "cart"
[parameters]
M = 10
m = 0.1
l = 1
g = 9.8
[coordinates]
x = 0
theta = 0.3
[[body]]
mass = "M"
position = ["x", "0"]
[[body]]
mass = "m"
position = ["x + l*sin(theta)", "-l*cos(theta)"]
)toml",
                              "cart.toml");
  const derivation d = derive(m);
  const events_derivation e = derive_events(m, d);
  const auto asymptotic = [&](const std::string& what, const std::string& value, int order) {
    return check_one(m, d, e, what, value, {}, {}, {{"m", "eps*M"}}, {}, "eps", order);
  };
  const check_result pendulum = asymptotic("acceleration.theta", "-g/l*sin(theta)", 1);
  EXPECT_EQ(pendulum.outcome, verdict::agrees) << pendulum.detail;
  EXPECT_EQ(pendulum.detail, "agrees to order eps^1 (the difference is O(eps^1))");
  const check_result not_second = asymptotic("acceleration.theta", "-g/l*sin(theta)", 2);
  ASSERT_EQ(not_second.outcome, verdict::differs);
  EXPECT_THAT(not_second.detail, HasSubstr("the difference is of order eps^1, not eps^2"));
  EXPECT_TRUE(agrees(asymptotic("acceleration.x", "0", 1)));
  EXPECT_TRUE(agrees(asymptotic("acceleration.x", "eps*(l*theta_dot^2*sin(theta) + g*sin(theta)*cos(theta))", 2)));
  const check_result recoil = asymptotic("acceleration.x", "eps*l*theta_dot^2*sin(theta)", 2);
  ASSERT_EQ(recoil.outcome, verdict::differs);
  const GiNaC::realsymbol eps("eps");
  GiNaC::symtab table = m.table;
  table["eps"] = eps;
  EXPECT_TRUE(GiNaC::normal(parse_expression(recoil.difference, table) -
                            parse_expression("-eps*g*sin(theta)*cos(theta)", table))
                  .is_zero())
      << recoil.difference;
  EXPECT_THAT(check_report({recoil}, false), HasSubstr("leading term of the difference (hand - generated) = "));
  // Without 'order', a parameter in 'given' is refused.
  const check_result plain = check_one(m, d, e, "acceleration.x", "0", {}, {}, {{"m", "eps*M"}});
  EXPECT_EQ(plain.outcome, verdict::error) << plain.detail;
}

// The paper's (5.11): for l1 = eps l2 and small theta1 (theta1 = eps theta1), by hand from (5.3),
// (m1 + m2) l1 theta1_ddot = -sin(theta1) (m2 l2 (theta2_ddot sin(theta2) + theta2_dot^2 cos(theta2))
// + (m1 + m2) g) with theta2_ddot = -g/l2 sin(theta2) + O(eps): the bracket is l2 Omega, with
// E2 = theta2_dot^2/2 - omega^2 cos(theta2). A wrong factor in Omega, or E2 with the other sign,
// differs already at order eps^0.
TEST(check, the_paper_5_11_stability_coefficient_agrees_to_first_order_in_l1_over_l2) {
  const fixture f("orthogonal_pendulum");
  const std::vector<std::pair<std::string, std::string>> given = {{"l1", "eps*l2"}, {"theta1", "eps*theta1"}};
  const auto entry = [&](const std::string& omega_factor, const std::string& e2, int order) {
    const std::vector<std::pair<std::string, std::string>> where = {
        {"omega", "sqrt(g/l2)"},
        {"E2", e2},
        {"Omega", "m1*omega^2 + m2*(" + omega_factor + "*omega^2*cos(theta2) + 2*E2)*cos(theta2)"}};
    return check_one(f.m, f.d, f.e, "acceleration.theta1", "-l2*Omega*theta1/(l1*(m1 + m2))", {}, where, given, {},
                     "eps", order);
  };
  const std::string e2 = "theta2_dot^2/2 - omega^2*cos(theta2)";
  const check_result printed = entry("3", e2, 1);
  EXPECT_EQ(printed.outcome, verdict::agrees) << printed.detail;
  const check_result second = entry("3", e2, 2);  // the theta1_dot^2 term is O(eps)
  ASSERT_EQ(second.outcome, verdict::differs) << second.detail;
  EXPECT_THAT(second.detail, HasSubstr("of order eps^1, not eps^2"));
  for (const auto& [factor, energy] :
       {std::pair<std::string, std::string>{"2", e2}, {"3", "theta2_dot^2/2 + omega^2*cos(theta2)"}}) {
    const check_result wrong = entry(factor, energy, 1);
    ASSERT_EQ(wrong.outcome, verdict::differs) << factor << ", " << energy << ": " << wrong.detail;
    EXPECT_THAT(wrong.detail, HasSubstr("of order eps^0")) << wrong.detail;
  }
}

// A guard of time alone is solved for t: a kick at t = t_k whose reset reads t, written by hand
// with the instant substituted, agrees there; a wrong instant differs.
TEST(check, a_jump_at_an_instant_is_checked_at_that_instant) {
  const model m = parse_model(R"toml(name = "kicked"
[parameters]
t_k = 1.5
[coordinates]
x = { initial = 0, velocity = 1 }
[lagrangian]
L = "1/2*x_dot^2"
[[event]]
name = "kick"
when = "t - t_k"
direction = "rising"
reset = { x_dot = "x_dot + t^2" }
)toml",
                              "kicked.toml");
  const derivation d = derive(m);
  const events_derivation e = derive_events(m, d);
  // (the model's own reset, restated: "as prescribed", decided on the guard)
  EXPECT_EQ(check_one(m, d, e, "jump.kick.x_dot", "x_dot + t_k^2").outcome, verdict::as_prescribed);
  const check_result wrong = check_one(m, d, e, "jump.kick.x_dot", "x_dot + 2*t_k");
  ASSERT_EQ(wrong.outcome, verdict::differs) << wrong.detail;
  std::map<std::string, double> at(wrong.witness.begin(), wrong.witness.end());
  EXPECT_NEAR(at["t"], at["t_k"], 1e-12) << wrong.point;
}
