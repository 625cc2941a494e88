// Display forms: equal to the derived expressions for every shipped model, and as textbooks
// write them where a textbook has them.
#include "display.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "euler_lagrange.hpp"
#include "events.hpp"
#include "expression.hpp"
#include "model.hpp"
#include "test_support.hpp"
#include "trig_forms.hpp"

using namespace elgen;
using ::testing::HasSubstr;

namespace {

struct derived_model {
  model m;
  derivation d;
  explicit derived_model(const std::string& name) : m(read_model(elgen::testing::model_path(name))), d(derive(m)) {}
};

// Every printed expression of a derivation.
std::vector<GiNaC::ex> printed_expressions(const derived_model& x) {
  std::vector<GiNaC::ex> all{x.d.lagrangian, x.d.energy};
  for (const auto& r : x.d.residual) all.push_back(r);
  for (const auto& p : x.d.momenta) all.push_back(p);
  for (const auto& f : x.d.forcing) all.push_back(f);
  for (std::size_t i = 0; i < x.m.n(); ++i)
    for (std::size_t j = 0; j < x.m.n(); ++j) all.push_back(x.d.mass_matrix(i, j));
  return all;
}

}  // namespace

TEST(display, every_display_form_of_every_shipped_model_equals_its_expression) {
  std::size_t checked = 0;
  for (const auto& entry : std::filesystem::directory_iterator(ELGEN_MODELS_DIR)) {
    const derived_model x(entry.path().stem().string());
    for (const GiNaC::ex& e : printed_expressions(x)) {
      const display_form f = make_display(x.m, e);
      EXPECT_TRUE(vanishes_identically(f.value() - e))
          << x.m.name << ": " << e << " shown as " << print_display(f, dialect::ginac);
      ++checked;
    }
  }
  EXPECT_GT(checked, 100u);
}

// The textbook's equations of the planar double pendulum (angles from the downward vertical):
//   (m1 + m2) l1^2 theta1'' + m2 l1 l2 cos(theta1 - theta2) theta2''
//       + m2 l1 l2 sin(theta1 - theta2) theta2'^2 + (m1 + m2) g l1 sin(theta1) = 0
//   m2 l1 l2 cos(theta1 - theta2) theta1'' + m2 l2^2 theta2''
//       - m2 l1 l2 sin(theta1 - theta2) theta1'^2 + m2 g l2 sin(theta2) = 0
TEST(display, the_double_pendulum_equations_come_out_in_the_textbook_four_terms) {
  const derived_model x("double_pendulum");
  ASSERT_EQ(x.d.residual.size(), 2u);
  const display_form first = make_display(x.m, x.d.residual[0]), second = make_display(x.m, x.d.residual[1]);
  EXPECT_EQ(first.terms.size(), 4u);
  EXPECT_EQ(second.terms.size(), 4u);
  EXPECT_EQ(print_display(first, dialect::ginac),
            "(m1 + m2)*l1^2*theta1_ddot + m2*l1*l2*cos(theta1 - theta2)*theta2_ddot + "
            "m2*l1*l2*sin(theta1 - theta2)*theta2_dot^2 + (m1 + m2)*g*l1*sin(theta1)");
  EXPECT_EQ(print_display(second, dialect::ginac),
            "m2*l1*l2*cos(theta1 - theta2)*theta1_ddot + m2*l2^2*theta2_ddot - "
            "m2*l1*l2*sin(theta1 - theta2)*theta1_dot^2 + g*m2*l2*sin(theta2)");
  EXPECT_THAT(print_display(first, dialect::latex),
              HasSubstr("\\left(m_{1} + m_{2}\\right)\\,l_{1}^{2}\\,\\ddot{\\theta}_{1}"));
  // The mass matrix entry and the momentum, grouped the same way.
  EXPECT_EQ(display_text(x.m, x.d.mass_matrix(0, 0)), "(m1 + m2)*l1^2");
  EXPECT_EQ(display_text(x.m, x.d.mass_matrix(0, 1)), "m2*l1*l2*cos(theta1 - theta2)");
  EXPECT_EQ(display_text(x.m, x.d.momenta[1]), "m2*l1*l2*cos(theta1 - theta2)*theta1_dot + m2*l2^2*theta2_dot");
}

// Printed in GiNaC syntax, a display form reads back as the expression.
TEST(display, the_text_form_reads_back_to_the_same_expression) {
  for (const char* name : {"double_pendulum", "seated_swing", "furze_pivot", "spherical_pendulum"}) {
    const derived_model x(name);
    GiNaC::symtab table = x.m.table;  // with the accelerations, which model files never use
    for (const auto& c : x.m.coordinates) table[c.name + "_ddot"] = c.q_ddot;
    for (const GiNaC::ex& e : printed_expressions(x)) {
      const std::string text = display_text(x.m, e);
      const GiNaC::ex back = parse_expression(text, table);
      EXPECT_TRUE(vanishes_identically(back - e)) << name << ": " << text;
    }
  }
}

// Accelerations are shown as a quotient of two display forms; the text reads back to them.
TEST(display, accelerations_read_back_from_their_quotient) {
  std::size_t checked = 0;
  for (const char* name :
       {"double_pendulum", "orthogonal_pendulum", "seated_swing", "spherical_pendulum", "bouncing_ball"}) {
    const derived_model x(name);
    if (!x.d.accelerations) continue;
    for (const GiNaC::ex& a : *x.d.accelerations) {
      const std::string text = display_quotient(x.m, a, dialect::ginac);
      EXPECT_TRUE(vanishes_identically(parse_expression(text, x.m.table) - a)) << name << ": " << text;
      ++checked;
    }
  }
  EXPECT_GE(checked, 6u);
}

// Powers of trigonometric functions as books print them; several-letter names upright.
TEST(display, latex_writes_sin_squared_and_upright_names) {
  model m = parse_model(R"toml(name = "m"
[parameters]
length = 2
g = 9.8
[coordinates]
theta = 0.5
[lagrangian]
L = "1/2*length^2*theta_dot^2*sin(theta)^2 + g*length*cos(theta)"
)toml",
                        "m.toml");
  const derivation d = derive(m);
  const std::string latex = display_latex(m, d.mass_matrix(0, 0));
  EXPECT_EQ(latex, "\\mathrm{length}^{2}\\,\\sin^{2}\\left(\\theta\\right)");
}

// A term's negative powers go under one fraction bar with the number's denominator, as books
// write them; a term without them keeps its leading number (1/2 m l^2). Each form reads back.
TEST(display, latex_writes_a_term_with_denominators_as_one_fraction) {
  const derived_model x("orthogonal_pendulum");
  const auto latex = [&](const std::string& text) { return display_latex(x.m, parse_expression(text, x.m.table)); };
  EXPECT_EQ(latex("-l2*m2*theta1/(l1*(m1 + m2))"),
            "-\\frac{m_{2}\\,l_{2}\\,\\theta_{1}}{l_{1}\\,\\left(m_{1} + m_{2}\\right)}");
  EXPECT_EQ(latex("3*g*cos(theta1)/(2*l1)"), "\\frac{3\\,g\\,\\cos\\left(\\theta_{1}\\right)}{2\\,l_{1}}");
  EXPECT_EQ(latex("g/l1^2"), "\\frac{g}{l_{1}^{2}}");
  EXPECT_EQ(latex("1/2*m1*l1^2"), "\\frac{1}{2}\\,m_{1}\\,l_{1}^{2}");
}

// The orthogonal pendulum's mass matrix and forcing as the paper prints them (5.3)-(5.4).
TEST(display, the_orthogonal_pendulum_mass_matrix_and_forcing_are_golden) {
  const derived_model x("orthogonal_pendulum");
  EXPECT_EQ(display_text(x.m, x.d.mass_matrix(0, 0)), "(m1 + m2)*l1^2");
  EXPECT_EQ(display_text(x.m, x.d.mass_matrix(0, 1)), "m2*l1*l2*sin(theta1)*sin(theta2)");
  EXPECT_EQ(display_text(x.m, x.d.mass_matrix(1, 1)), "m2*l2^2");
  EXPECT_EQ(display_text(x.m, x.d.forcing[0]),
            "-m2*l1*l2*cos(theta2)*sin(theta1)*theta2_dot^2 - (m1 + m2)*g*l1*sin(theta1)");
  EXPECT_EQ(display_text(x.m, x.d.forcing[1]), "-m2*l1*l2*cos(theta1)*sin(theta2)*theta1_dot^2 - g*m2*l2*sin(theta2)");
}

// A quotient's denominator: common factors out, the parameter term first and positive, so the
// form does not depend on the orientation normal() picks in a process.
TEST(display, a_quotient_has_its_denominator_led_by_a_positive_parameter_term) {
  const derived_model x("orthogonal_pendulum");
  ASSERT_TRUE(x.d.accelerations);
  const std::string a = display_quotient(x.m, (*x.d.accelerations)[0], dialect::ginac);
  EXPECT_THAT(a, ::testing::EndsWith("/(l1*((m1 + m2) - m2*sin(theta1)^2*sin(theta2)^2))")) << a;
  // The same quotient with numerator and denominator negated (what another orientation gives).
  const GiNaC::ex nd = GiNaC::numer_denom(GiNaC::normal((*x.d.accelerations)[0]));
  const GiNaC::ex flipped = (-nd.op(0)) / (-nd.op(1));
  EXPECT_EQ(display_quotient(x.m, flipped, dialect::ginac), a);
}

// Jump maps are shown as quotients too; each reads back to the derived jump.
TEST(display, jump_maps_read_back_from_their_display) {
  std::size_t checked = 0;
  for (const auto& entry : std::filesystem::directory_iterator(ELGEN_MODELS_DIR)) {
    const derived_model x(entry.path().stem().string());
    const events_derivation e = derive_events(x.m, x.d);
    GiNaC::symtab table = x.m.table;
    for (const auto& ev : e.events)
      for (const auto& [var, value] : ev.jump) {
        const std::string text = display_quotient(x.m, value, dialect::ginac);
        EXPECT_TRUE(vanishes_identically(parse_expression(text, table) - value))
            << x.m.name << ": " << var << " = " << text;
        ++checked;
      }
  }
  EXPECT_GE(checked, 10u);
}

// Long displays break into aligned lines no wider than the budget (a single term may be).
TEST(display, long_displays_break_into_lines_within_the_width) {
  std::size_t broken = 0;
  for (const auto& entry : std::filesystem::directory_iterator(ELGEN_MODELS_DIR)) {
    const derived_model x(entry.path().stem().string());
    std::vector<std::string> shown;
    for (const GiNaC::ex& e : printed_expressions(x)) shown.push_back(display_equation(x.m, "E", e));
    if (x.d.accelerations)
      for (const GiNaC::ex& a : *x.d.accelerations) shown.push_back(display_quotient_equation(x.m, "\\ddot{q}", a));
    for (const std::string& s : shown) {
      if (s.find("\\begin{aligned}") == std::string::npos) {
        EXPECT_LE(latex_width(s), display_width) << x.m.name << ": " << s;
        continue;
      }
      ++broken;
      std::size_t start = 0;
      while (start < s.size()) {
        std::size_t end = s.find("\\\\\n", start);
        if (end == std::string::npos) end = s.size();
        const std::string line = s.substr(start, end - start);
        const bool one_term = line.find(" + ") == std::string::npos && line.find(" - ") == std::string::npos;
        if (!one_term) {
          EXPECT_LE(latex_width(line), display_width + 8) << x.m.name << ": " << line;
        }
        start = end + 3;
      }
    }
  }
  EXPECT_GE(broken, 3u);
}

TEST(display, latex_width_counts_typeset_characters) {
  EXPECT_EQ(latex_width("\\dot{\\theta}_{1}"), 2u);
  EXPECT_EQ(latex_width("\\sin\\left(\\theta\\right)"), 6u);
  EXPECT_EQ(latex_width("m_{1} + m_{2}"), 7u);
}
