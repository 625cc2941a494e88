// What elgen tells a student is conserved, decided on the derived forms, never on how the input
// was written: models whose input shows t where the Lagrangian has none (a hoop turned at a
// constant rate, a support moved uniformly, t in terms that cancel) and models whose L depends on
// t however it is written (a hoop spun up, a support shaken, t in a term linear in a velocity);
// momenta of cyclic coordinates conserved "between events" where events change the state.
// Against the Jacobi integrals derived by hand here.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "euler_lagrange.hpp"
#include "events.hpp"
#include "expression.hpp"
#include "report.hpp"
#include "test_support.hpp"

using namespace elgen;

namespace {

model hoop(const std::string& angle) {
  return parse_model(R"toml(name = "hoop"
[parameters]
m = 0.2
g = 9.8
R = 0.5
omega = 3
alpha = 0.5
[coordinates]
theta = { initial = 0.4, velocity = 0 }
[[body]]
mass = "m"
position = ["R*sin(theta)*cos()toml" +
                         angle + R"toml()", "R*sin(theta)*sin()toml" + angle +
                         R"toml()", "-R*cos(theta)"]
)toml",
                     "hoop.toml");
}

bool same(const model& m, const GiNaC::ex& a, const std::string& b) {
  return simplify_trigonometry(GiNaC::normal(GiNaC::expand(a - parse_expression(b, m.table)))).is_zero();
}

std::string text_report(const model& m) {
  const derivation d = derive(m);
  return derivation_report(m, d, derive_events(m, d), report_format::text);
}

}  // namespace

TEST(conservation, a_hoop_turned_at_a_constant_rate_conserves_its_jacobi_integral) {
  const model m = hoop("omega*t");
  ASSERT_TRUE(m.lagrangian.has(m.t));           // the input reads t ...
  EXPECT_FALSE(depends_on_time_explicitly(m));  // ... L does not
  EXPECT_TRUE(energy_changes_because(m).empty());
  // By hand: T = 1/2 m R^2 (theta_dot^2 + omega^2 sin(theta)^2), V = -m g R cos(theta); the
  // Jacobi integral T2 - T0 + V (not the energy T + V, which the hoop's drive changes).
  const derivation d = derive(m);
  EXPECT_TRUE(same(m, d.energy, "1/2*m*R^2*(theta_dot^2 - omega^2*sin(theta)^2) - m*g*R*cos(theta)"));
  const std::string text = text_report(m);
  EXPECT_NE(text.find("  conserved between events\n"), std::string::npos) << text;
  EXPECT_EQ(text.find("not conserved"), std::string::npos) << text;
}

TEST(conservation, a_hoop_spun_up_does_not) {
  const model m = hoop("(omega + alpha*t)*t");
  EXPECT_TRUE(depends_on_time_explicitly(m));
  EXPECT_EQ(energy_changes_because(m), std::vector<std::string>{"L depends on t explicitly"});
  EXPECT_NE(text_report(m).find("not conserved: L depends on t explicitly\n"), std::string::npos);
}

TEST(conservation, supports_moved_uniformly_conserve_and_shaken_ones_do_not) {
  const auto pendulum = [](const std::string& x, const std::string& y) {
    return parse_model(R"toml(name = "support"
[parameters]
m = 1
g = 9.8
l = 1
v = 2
A = 0.1
Omega = 7
[coordinates]
theta = { initial = 0.4, velocity = 0 }
[[body]]
mass = "m"
position = [")toml" + x + R"toml( + l*sin(theta)", ")toml" +
                           y +
                           R"toml( - l*cos(theta)"]
)toml",
                       "support.toml");
  };
  // x_s = v t: T = 1/2 m (v^2 + 2 v l cos(theta) theta_dot + l^2 theta_dot^2), no t in L; the
  // Jacobi integral drops the term linear in theta_dot and the constant v^2 one changes sign.
  const model uniform = pendulum("v*t", "0");
  EXPECT_FALSE(depends_on_time_explicitly(uniform));
  EXPECT_TRUE(same(uniform, derive(uniform).energy, "1/2*m*l^2*theta_dot^2 - 1/2*m*v^2 - m*g*l*cos(theta)"));
  // y_s = A cos(Omega t): the support's acceleration drives the pendulum; dL/dt != 0.
  const model shaken = pendulum("0", "A*cos(Omega*t)");
  EXPECT_TRUE(depends_on_time_explicitly(shaken));
  EXPECT_FALSE(energy_changes_because(shaken).empty());
}

TEST(conservation, a_lagrangian_written_as_a_string_is_judged_by_its_derivative_in_t) {
  const auto pendulum = [](const std::string& L) {
    return parse_model("name = \"p\"\n[coordinates]\ntheta = 0.3\n[lagrangian]\nL = \"" + L + "\"\n", "p.toml");
  };
  // t in terms whose sum does not depend on it.
  EXPECT_FALSE(depends_on_time_explicitly(pendulum("1/2*theta_dot^2 + cos(theta) + sin(t)^2 + cos(t)^2")));
  // t in a term linear in the velocity: the equation theta_ddot = -1 - sin(theta) changes the
  // Jacobi integral 1/2 theta_dot^2 - cos(theta) at the rate -dL/dt = -theta_dot.
  const model linear = pendulum("1/2*theta_dot^2 + cos(theta) + t*theta_dot");
  EXPECT_TRUE(depends_on_time_explicitly(linear));
  EXPECT_TRUE(same(linear, derive(linear).energy, "1/2*theta_dot^2 - cos(theta)"));
}

TEST(conservation, a_cyclic_momentum_is_conserved_between_events_where_events_change_the_state) {
  const std::string free = R"toml(name = "slider"
[parameters]
m = 1
[coordinates]
x = { initial = 0, velocity = 1 }
[lagrangian]
gravity = "0"
[[body]]
mass = "m"
position = ["x", "0"]
)toml";
  const std::string walled = free + R"toml([[event]]
name = "wall"
when = "1 - x"
direction = "falling"
impact = { restitution = "1" }
)toml";
  const model open = parse_model(free, "slider.toml"), wall = parse_model(walled, "slider.toml");
  EXPECT_FALSE(events_change_the_state(open));
  EXPECT_TRUE(events_change_the_state(wall));
  const std::string open_text = text_report(open), wall_text = text_report(wall);
  EXPECT_NE(open_text.find("p_x = m*x_dot is conserved\n"), std::string::npos) << open_text;
  EXPECT_NE(wall_text.find("p_x = m*x_dot is conserved between events\n"), std::string::npos) << wall_text;
  const derivation d = derive(wall);
  const std::string latex = derivation_report(wall, d, derive_events(wall, d), report_format::latex);
  EXPECT_NE(latex.find("is conserved between events."), std::string::npos) << latex;
}
