// Reading and validating model files: every rule broken gets a message with file, line, item.
#include "model.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "euler_lagrange.hpp"
#include "model_error.hpp"

using namespace elgen;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

namespace {

const char* pendulum = R"toml(name = "m"
[parameters]
g = 9.8
l = 1.5
[coordinates]
theta = { initial = 0.5, velocity = -1 }
[lagrangian]
L = "1/2*l^2*theta_dot^2 + g*l*cos(theta)"
)toml";

// Reads `text` as models/m.toml and returns the message it fails with.
std::string error_of(const std::string& text) {
  try {
    model m = parse_model(text, "models/m.toml");
    check_mass_matrix(m, derive(m));
  } catch (const model_error& e) {
    return e.what();
  }
  return "no error";
}

std::string with(const std::string& before, const std::string& after) {
  std::string s = pendulum;
  const auto pos = s.find(before);
  EXPECT_NE(pos, std::string::npos) << before;
  return s.replace(pos, before.size(), after);
}

}  // namespace

TEST(read_model, reads_a_valid_model_in_file_order) {
  const model m = parse_model(R"toml(name = "m"
title = "T"
[parameters]
zeta = 1
alpha = "Pi/4"
[coordinates]
z = 0.1
a = { initial = 0.2, velocity = 0.3 }
[controls]
u = { initial = 0.7 }
[lagrangian]
T = "1/2*(z_dot^2 + a_dot^2)"
V = "zeta*z^2 + alpha*a^2 + u"
[outputs]
s = "z + a"
)toml",
                              "m.toml");
  ASSERT_EQ(m.parameters.size(), 2u);
  EXPECT_EQ(m.parameters[0].name, "zeta");
  EXPECT_EQ(m.parameters[1].name, "alpha");
  EXPECT_DOUBLE_EQ(m.parameters[1].value, M_PI / 4);
  ASSERT_EQ(m.coordinates.size(), 2u);
  EXPECT_EQ(m.coordinates[0].name, "z");
  EXPECT_EQ(m.coordinates[1].name, "a");
  EXPECT_DOUBLE_EQ(m.coordinates[0].initial, 0.1);
  EXPECT_DOUBLE_EQ(m.coordinates[1].velocity, 0.3);
  ASSERT_EQ(m.controls.size(), 1u);
  EXPECT_DOUBLE_EQ(m.controls[0].initial, 0.7);
  EXPECT_EQ(m.title, "T");
  ASSERT_EQ(m.outputs.size(), 1u);
}

TEST(read_model, decimals_in_expressions_are_exact) {
  const model m = parse_model(with("1/2*l^2", "0.5*l^2").replace(0, 0, ""), "m.toml");
  const GiNaC::ex l = m.table.at("l"), w = m.table.at("theta_dot");
  // The coefficient of theta_dot^2 is exactly l^2/2, not 0.5 in floating point.
  EXPECT_TRUE((m.lagrangian.coeff(w, 2) - GiNaC::pow(l, 2) / 2).is_zero()) << m.lagrangian;
  const model scientific = parse_model(with("g*l*cos", "98e-1*l*cos"), "m.toml");
  EXPECT_TRUE((scientific.lagrangian.coeff(GiNaC::cos(scientific.table.at("theta")), 1) -
               GiNaC::numeric(49, 5) * scientific.table.at("l"))
                  .is_zero());
}

TEST(model_errors, unknown_symbol) {
  EXPECT_EQ(error_of(with("g*l*cos(theta)", "g*l*cos(phi)")),
            "models/m.toml:8: [lagrangian] L: unknown symbol 'phi' in \"1/2*l^2*theta_dot^2 + "
            "g*l*cos(phi)\"");
}

TEST(model_errors, acceleration_in_an_expression) {
  EXPECT_THAT(error_of(with("g*l*cos(theta)", "theta_ddot")),
              AllOf(HasSubstr("m.toml:8"), HasSubstr("unknown symbol 'theta_ddot'"),
                    HasSubstr("accelerations may not appear")));
}

TEST(model_errors, duplicate_name) {
  EXPECT_EQ(error_of(with("[coordinates]\n", "[coordinates]\ng = 0.1\n")),
            "models/m.toml:6: coordinate 'g': duplicate name: already declared as a parameter on "
            "line 3");
}

TEST(model_errors, name_clash_with_a_velocity) {
  EXPECT_EQ(error_of(with("l = 1.5\n", "l = 1.5\ntheta_dot = 2\n")),
            "models/m.toml:5: parameter 'theta_dot': name clash: 'theta_dot' is the velocity of "
            "coordinate 'theta'");
}

TEST(model_errors, reserved_name) {
  EXPECT_THAT(error_of(with("l = 1.5\n", "l = 1.5\nsin = 2\n")),
              AllOf(HasSubstr("m.toml:5: parameter 'sin'"), HasSubstr("reserved")));
  EXPECT_THAT(error_of(with("l = 1.5\n", "l = 1.5\nt = 2\n")), HasSubstr("m.toml:5: parameter 't': 't' is reserved"));
}

TEST(model_errors, missing_lagrangian) {
  EXPECT_EQ(error_of(with("L = \"1/2*l^2*theta_dot^2 + g*l*cos(theta)\"\n", "")),
            "models/m.toml:7: [lagrangian]: missing Lagrangian: give L = \"...\", or T = \"...\" "
            "and V = \"...\", or [[body]] point masses");
  EXPECT_THAT(error_of(with("[lagrangian]\nL = \"1/2*l^2*theta_dot^2 + g*l*cos(theta)\"\n", "")),
              AllOf(HasSubstr("m.toml:1: [lagrangian]: missing Lagrangian")));
}

TEST(model_errors, conflicting_lagrangian) {
  EXPECT_EQ(error_of(with("L = \"", "T = \"theta_dot^2\"\nL = \"")),
            "models/m.toml:8: [lagrangian]: conflicting Lagrangian: L is given, so T and V must "
            "not be");
  EXPECT_THAT(
      error_of(std::string(pendulum) + "[[body]]\nmass = \"1\"\nposition = [\"l*sin(theta)\", \"-l*cos(theta)\"]\n"),
      AllOf(HasSubstr("m.toml:8: [lagrangian]"), HasSubstr("L is given and [[body]] masses too")));
}

TEST(model_errors, body_position_of_the_wrong_length) {
  const std::string bodies = R"toml(name = "m"
[parameters]
g = 9.8
[coordinates]
x = 0
[[body]]
mass = "1"
position = ["x"]
)toml";
  EXPECT_EQ(error_of(bodies),
            "models/m.toml:8: body 1 position: has 1 components; a position has 2 or 3 (the last "
            "one is up)");
  const std::string mixed = R"toml(name = "m"
[parameters]
g = 9.8
[coordinates]
x = 0
[[body]]
mass = "1"
position = ["x", "0"]
[[body]]
mass = "1"
position = ["x", "0", "1"]
)toml";
  EXPECT_THAT(error_of(mixed),
              AllOf(HasSubstr("m.toml:11: body 2 position"), HasSubstr("all bodies live in the same space")));
}

TEST(model_errors, body_position_must_not_depend_on_velocities) {
  const std::string text = R"toml(name = "m"
[parameters]
g = 9.8
[coordinates]
x = 0
[[body]]
mass = "1"
position = ["x_dot", "0"]
)toml";
  EXPECT_THAT(error_of(text),
              AllOf(HasSubstr("m.toml:8: body 1 position[0]"), HasSubstr("may not depend on the velocity 'x_dot'")));
}

TEST(model_errors, bodies_without_gravity) {
  const std::string text = R"toml(name = "m"
[coordinates]
x = 0
[[body]]
mass = "1"
position = ["x", "0"]
)toml";
  EXPECT_THAT(error_of(text),
              AllOf(HasSubstr("m.toml:4: [[body]]"), HasSubstr("declare a parameter 'g' or write gravity")));
}

TEST(model_errors, non_numeric_default) {
  EXPECT_EQ(error_of(with("l = 1.5", "l = \"long\"")),
            "models/m.toml:4: parameter 'l': non-numeric default \"long\": write a number or a "
            "constant expression such as \"Pi/4\"");
  EXPECT_THAT(error_of(with("l = 1.5", "l = true")), HasSubstr("m.toml:4: parameter 'l': non-numeric default true"));
  EXPECT_THAT(error_of(with("initial = 0.5", "initial = \"g\"")),
              HasSubstr("m.toml:6: coordinate 'theta': non-numeric initial value \"g\""));
}

TEST(model_errors, values_of_the_wrong_kind) {
  EXPECT_EQ(error_of(with("initial = 0.5", "initial = [1, 2]")),
            "models/m.toml:6: coordinate 'theta': non-numeric initial value [1, 2]: write a number or a "
            "constant expression such as \"Pi/4\"");
  // A number is a (constant) Lagrangian: accepted, and then its mass matrix is singular.
  EXPECT_THAT(error_of(with("L = \"1/2*l^2*theta_dot^2 + g*l*cos(theta)\"", "L = 5")),
              HasSubstr("m.toml:7: mass matrix: singular at the initial state"));
  EXPECT_THAT(error_of(with("L = \"1/2*l^2*theta_dot^2 + g*l*cos(theta)\"", "L = true")),
              HasSubstr("m.toml:8: [lagrangian] L: must be an expression in a string, not boolean"));
}

TEST(model_errors, non_finite_default) {
  EXPECT_THAT(error_of(with("l = 1.5", "l = inf")),
              HasSubstr("m.toml:4: parameter 'l': default inf is not a finite number"));
  EXPECT_THAT(error_of(with("velocity = -1", "velocity = nan")),
              HasSubstr("m.toml:6: coordinate 'theta': initial velocity nan is not a finite number"));
}

TEST(model_errors, toml_syntax_error) {
  EXPECT_THAT(error_of(with("l = 1.5", "l = = 1.5")), AllOf(HasSubstr("models/m.toml:4: TOML syntax error")));
  EXPECT_THAT(error_of(with("[coordinates]", "[coordinates")), AllOf(HasSubstr("models/m.toml:5: TOML syntax error")));
}

TEST(model_errors, empty_file) {
  EXPECT_THAT(error_of(""), HasSubstr("models/m.toml:1: model file: the file is empty"));
  EXPECT_THAT(error_of("# only a comment\n\n"), HasSubstr("the file is empty"));
}

TEST(model_errors, expression_that_does_not_parse) {
  EXPECT_EQ(error_of(with("g*l*cos(theta)", "g*l*cos(theta")),
            "models/m.toml:8: [lagrangian] L: \"1/2*l^2*theta_dot^2 + g*l*cos(theta\" does not "
            "parse: expected ')' or ',' in argument list, got: EOF");
}

TEST(model_errors, singular_mass_matrix) {
  EXPECT_EQ(error_of(with("1/2*l^2*theta_dot^2 + ", "")),
            "models/m.toml:7: mass matrix: singular at the initial state: coordinate 'theta' has "
            "no kinetic energy (row 1 of M is zero)");
  // Positive definite elsewhere, singular at the initial state.
  EXPECT_THAT(error_of(with("1/2*l^2*theta_dot^2", "1/2*l^2*sin(theta)^2*theta_dot^2")
                           .replace(std::string(pendulum).find("initial = 0.5"), 13, "initial = 0")),
              AllOf(HasSubstr("m.toml:7: mass matrix"), HasSubstr("singular at the initial state")));
  // Negative kinetic energy is not a mass matrix either.
  EXPECT_THAT(error_of(with("1/2*l^2*theta_dot^2", "-1/2*l^2*theta_dot^2")),
              HasSubstr("m.toml:7: mass matrix: singular at the initial state (smallest eigenvalue"));
}

TEST(model_errors, name_must_match_the_file) {
  EXPECT_EQ(error_of(with("name = \"m\"", "name = \"other\"")),
            "models/m.toml:1: name 'other': must equal the file name's stem 'm'");
  EXPECT_THAT(error_of(with("name = \"m\"", "name = \"2m\"")), HasSubstr("must be a C++ identifier"));
  EXPECT_THAT(error_of(with("name = \"m\"\n", "")), HasSubstr("name: is required"));
}

TEST(model_errors, unknown_keys_and_forces) {
  EXPECT_THAT(error_of(std::string(pendulum) + "[force]\ntheta = \"1\"\n"),
              AllOf(HasSubstr("m.toml:9: 'force': unknown top-level key")));
  EXPECT_THAT(error_of(std::string(pendulum) + "[forces]\nphi = \"1\"\n"),
              AllOf(HasSubstr("m.toml:10: [forces] phi: 'phi' is not a coordinate")));
  EXPECT_THAT(error_of(with("velocity = -1", "speed = -1")),
              HasSubstr("m.toml:6: coordinate 'theta': unknown key 'speed'"));
  EXPECT_THAT(error_of(with("[coordinates]\ntheta = { initial = 0.5, velocity = -1 }\n", "[coordinates]\n")),
              HasSubstr("[coordinates]: a model needs at least one generalized coordinate"));
}

TEST(model_errors, event_rules) {
  const std::string base = std::string(pendulum) + "[controls]\nu = 0\n[[event]]\nname = \"e\"\n";
  // [[event]] is on line 11, its name on 12; the next line is 13.
  EXPECT_THAT(error_of(base), HasSubstr("m.toml:11: event 'e': 'when' (the guard expression) is required"));
  EXPECT_THAT(error_of(base + "when = \"theta\"\nreset = { psi = \"1\" }\n"),
              HasSubstr("m.toml:14: event 'e': 'reset' names 'psi', which is not a coordinate or velocity"));
  EXPECT_THAT(error_of(base + "when = \"theta\"\nreset = { u = \"1\" }\n"), HasSubstr("(a control jumps with 'set')"));
  EXPECT_THAT(error_of(base + "when = \"theta\"\nset = { theta = \"1\" }\n"),
              HasSubstr("m.toml:14: event 'e': 'set' names 'theta', which is not a control"));
  EXPECT_THAT(error_of(base + "when = \"theta\"\ndirection = \"up\"\n"),
              HasSubstr("m.toml:14: event 'e': direction 'up' must be rising, falling or both"));
  EXPECT_THAT(error_of(base + "when = \"theta\"\nif = \"theta\"\n"),
              HasSubstr("m.toml:14: event 'e' if: \"theta\" is not a condition"));
  EXPECT_THAT(error_of(base + "when = \"theta\"\nif = \"theta > zz\"\n"),
              HasSubstr("m.toml:14: event 'e' if: unknown symbol 'zz'"));
  EXPECT_THAT(error_of(base + "when = \"theta_dot\"\nimpact = { restitution = \"1\" }\n"),
              HasSubstr("m.toml:13: event 'e': an impact needs a guard of the configuration only"));
  EXPECT_THAT(error_of(base + "when = \"theta\"\nterminal = \"yes\"\n"),
              HasSubstr("m.toml:14: event 'e': 'terminal' must be true or false"));
  EXPECT_THAT(
      error_of(base + "when = \"theta\"\nreset = { theta = \"1\" }\n[[event]]\nname = \"e\"\nwhen = \"theta\"\n"),
      HasSubstr("m.toml:16: event 'e': duplicate event name"));
  EXPECT_THAT(error_of(base + "when = \"theta\"\nsize = 2\n"), HasSubstr("m.toml:14: event 'e': unknown key 'size'"));
}

TEST(model_errors, expect_and_experiment_rules) {
  const std::string base = std::string(pendulum);  // 8 lines
  EXPECT_THAT(error_of(base + "[[expect]]\nwhat = \"energy\"\nvalue = \"1\"\nwhere = { l = \"2\" }\n"),
              HasSubstr("m.toml:12: expect 1: 'where' name 'l' is already the model's parameter 'l'"));
  EXPECT_THAT(error_of(base + "[[expect]]\nwhat = \"energy\"\nvalue = \"1\"\ngiven = { g = \"2\" }\n"),
              HasSubstr("m.toml:12: expect 1: 'given' names 'g', which is not a coordinate, velocity or control"));
  const std::string experiment = base + "[[experiment]]\nname = \"a\"\n";
  EXPECT_THAT(error_of(experiment), HasSubstr("m.toml:9: experiment 'a': t_end is required"));
  EXPECT_THAT(error_of(experiment + "t_end = -1\n"), HasSubstr("m.toml:11: experiment 'a': t_end must be positive"));
  EXPECT_THAT(error_of(experiment + "t_end = 1\nparameters = { zz = 1 }\n"),
              HasSubstr("m.toml:12: experiment 'a': 'zz' is not a parameter of the model"));
  EXPECT_THAT(error_of(experiment + "t_end = 1\ninitial = { g = 1 }\n"),
              HasSubstr("m.toml:12: experiment 'a': 'g' is not a coordinate, a velocity or a control"));
  EXPECT_THAT(error_of(experiment + "t_end = 1\nplots = [ { y = [\"height\"] } ]\n"),
              HasSubstr("m.toml:12: experiment 'a': plot column 'height' is not time, a coordinate"));
  EXPECT_THAT(error_of(experiment + "t_end = 1\nmethod = \"euler\"\n"),
              HasSubstr("m.toml:12: experiment 'a': method \"euler\" must be dopri5 or dop853"));
  EXPECT_THAT(error_of(experiment + "t_end = 1\ncolour = 1\n"),
              HasSubstr("m.toml:12: experiment 'a': unknown key 'colour'"));
  EXPECT_THAT(error_of(experiment + "t_end = 1\n[[experiment]]\nname = \"a\"\nt_end = 2\n"),
              HasSubstr("m.toml:13: experiment 'a': duplicate experiment name (first on line 9)"));
  // A valid experiment with the default plots: the coordinate, then its phase portrait.
  const model m = parse_model(experiment + "t_end = 2\nparameters = { g = 1.5 }\ninitial = { theta_dot = 0.25 }\n",
                              "models/m.toml");
  ASSERT_EQ(m.experiments.size(), 1u);
  const elgen::experiment& x = m.experiments[0];
  EXPECT_EQ(x.t_end, 2.0);
  EXPECT_EQ(x.sample_dt, 0.001);
  ASSERT_EQ(x.parameters.size(), 1u);
  EXPECT_EQ(x.parameters[0].second, 1.5);
  EXPECT_EQ(x.initial[0].first, "theta_dot");
  ASSERT_EQ(x.plots.size(), 2u);
  EXPECT_EQ(x.plots[1].x, "theta");
  EXPECT_EQ(x.plots[1].y, std::vector<std::string>{"theta_dot"});
}

TEST(read_model, reads_events) {
  const model m = parse_model(std::string(pendulum) + R"toml([controls]
u = 0
[[event]]
name = "e"
when = "theta - 0.1"
direction = "rising"
if = "theta_dot > 0 && (u < 1 || theta > 2)"
reset = { theta_dot = "-theta_dot" }
set = { u = "1" }
terminal = true
)toml",
                              "m.toml");
  ASSERT_EQ(m.events.size(), 1u);
  const event& e = m.events[0];
  EXPECT_EQ(e.name, "e");
  EXPECT_EQ(e.direction, crossing::rising);
  EXPECT_TRUE(e.terminal);
  ASSERT_TRUE(e.has_condition);
  EXPECT_EQ(e.when.type, condition::kind::all);
  ASSERT_EQ(e.when.parts.size(), 2u);
  EXPECT_EQ(e.when.parts[1].type, condition::kind::any);
  ASSERT_EQ(e.reset.size(), 1u);
  EXPECT_EQ(e.reset[0].first, 1u);  // theta_dot is state index n + 0
  ASSERT_EQ(e.set.size(), 1u);
  EXPECT_FALSE(e.is_observer());
}

TEST(read_model, missing_file) {
  EXPECT_THAT([] { read_model("/nonexistent/x.toml"); },
              ThrowsMessage<model_error>(HasSubstr("/nonexistent/x.toml: cannot open")));
}

TEST(model_errors, what_would_crash_or_hang_a_parser_is_refused_with_its_line) {
  // Empty calls crash GiNaC's parser; they never reach it.
  for (const char* call : {"cos()", "sin( )", "exp()", "log(  )"}) {
    const std::string m = error_of(with("g*l*cos(theta)", std::string("g*l*cos(theta) + ") + call));
    EXPECT_THAT(m, HasSubstr("models/m.toml:8: [lagrangian] L: ")) << call;
    EXPECT_THAT(m, HasSubstr("has no argument; a function needs one")) << call;
  }
  EXPECT_THAT(error_of(with("g*l*cos(theta)", "g*l*cos(theta)*()")), HasSubstr("has empty parentheses '()'"));
  // Deep nesting in an expression, in a condition, and in TOML arrays and inline tables.
  const std::string deep = std::string(10000, '(') + "theta" + std::string(10000, ')');
  EXPECT_THAT(error_of(with("g*l*cos(theta)", "g*l*cos(" + deep + ")")),
              HasSubstr("levels deep; at most 200 are read"));
  const std::string event = "\n[[event]]\nname = \"e\"\nwhen = \"theta\"\nif = \"" + std::string(5000, '(') +
                            "theta > 0" + std::string(5000, ')') + "\"\n";
  EXPECT_THAT(error_of(std::string(pendulum) + event), HasSubstr("models/m.toml:13: event 'e' if: "));
  EXPECT_THAT(error_of(std::string(pendulum) + event), HasSubstr("levels deep"));
  EXPECT_THAT(error_of(std::string(pendulum) + "x = " + std::string(100000, '[') + std::string(100000, ']') + "\n"),
              HasSubstr("models/m.toml:9: TOML: arrays or inline tables nested more than 200 levels deep"));
  EXPECT_THAT(error_of(std::string(pendulum) + "x = " + std::string(3000, '{') + "\n"),
              HasSubstr("nested more than 200 levels deep"));
  // Brackets inside strings and comments do not count.
  EXPECT_EQ(error_of(std::string(pendulum) + "# " + std::string(500, '[') + "\n"), "no error");
  // Numbers beyond double precision and powers beyond 1000 (they used to take minutes or wrap).
  EXPECT_THAT(error_of(with("g*l*cos(theta)", "g*l*cos(theta) + 1e999999999*theta")),
              HasSubstr("out of the range of double"));
  EXPECT_THAT(error_of(with("g*l*cos(theta)", "g*l*cos(theta) + 1e400*theta")),
              HasSubstr("out of the range of double"));
  EXPECT_THAT(error_of(with("g*l*cos(theta)", "g*l*cos(theta) + 1e-400*theta")),
              HasSubstr("out of the range of double"));
  EXPECT_THAT(error_of(with("theta_dot^2", "theta_dot^100000000")),
              HasSubstr("the power 100000000 is larger than 1000"));
  EXPECT_THAT(error_of(with("theta_dot^2", "theta_dot^18446744073709551618")), HasSubstr("is larger than 1000"));
  EXPECT_EQ(error_of(with("g*l*cos(theta)", "g*l*cos(theta) + 1e-5*theta^3 + 2.5e300*0*theta")), "no error");
}

TEST(model_errors, what_would_give_a_silently_wrong_result_or_a_header_that_does_not_compile_is_refused) {
  // Complex constants were replaced by their modulus in generated code.
  for (const char* c : {"I", "sqrt(-1)", "log(-1)"}) {
    const std::string m = error_of(with("g*l*cos(theta)", std::string("g*l*cos(theta) + ") + c + "*theta"));
    EXPECT_THAT(m, HasSubstr("models/m.toml:8: [lagrangian] L: contains a complex number")) << c;
  }
  // Names the generated code or the CSV columns use.
  EXPECT_THAT(error_of(with("l = 1.5", "NULL = 1.5")), HasSubstr("'NULL' is reserved"));
  EXPECT_THAT(error_of(with("l = 1.5", "M_PI = 1.5")), HasSubstr("'M_PI' is reserved"));
  EXPECT_THAT(error_of(with("l = 1.5", "errno = 1.5")), HasSubstr("'errno' is reserved"));
  EXPECT_THAT(error_of(with("l = 1.5", "contact_force = 1.5")), HasSubstr("'contact_force' is reserved"));
  EXPECT_THAT(error_of(with("l = 1.5", "energy_after = 1.5")), HasSubstr("'energy_after' is reserved"));
  EXPECT_THAT(error_of(with("l = 1.5", "x_before = 1.5")), HasSubstr("names ending in '_before' are reserved"));
  EXPECT_THAT(error_of(std::string(pendulum) + "[outputs]\ntheta_dot = \"theta\"\n"),
              HasSubstr("output 'theta_dot': name clash: 'theta_dot' is the velocity of coordinate 'theta'"));
  for (const char* name : {"std", "class", "elgen"}) {
    try {
      parse_model(with("name = \"m\"", std::string("name = \"") + name + "\""),
                  std::string("models/") + name + ".toml");
      ADD_FAILURE() << name << " accepted";
    } catch (const model_error& e) {
      EXPECT_THAT(std::string(e.what()), HasSubstr("is reserved")) << name;
    }
  }
  // Events that cannot work.
  const std::string event = "\n[[event]]\nname = \"e\"\n";
  EXPECT_THAT(error_of(std::string(pendulum) + event + "when = \"0\"\n"),
              HasSubstr("is constant: it never crosses zero"));
  EXPECT_THAT(error_of(std::string(pendulum) + event + "when = \"g - l\"\n"), HasSubstr("is constant"));
  EXPECT_THAT(error_of(std::string(pendulum) + event + "when = \"theta\"\nimpact = { restitution = \"1.5\" }\n"),
              HasSubstr("it must lie in [0, 1]"));
  EXPECT_THAT(error_of(std::string(pendulum) + event + "when = \"theta\"\nimpact = { restitution = \"-l\" }\n"),
              HasSubstr("it must lie in [0, 1]"));
  EXPECT_EQ(error_of(std::string(pendulum) + event + "when = \"theta\"\nimpact = { restitution = \"l/2\" }\n"),
            "no error");
  const std::string moving =
      with("[lagrangian]", "[controls]\nphi = 0\n[lagrangian]") + event + "when = \"theta\"\nset = { phi = \"1\" }\n";
  EXPECT_THAT(error_of(moving + "move = { duration = \"0\" }\n"), HasSubstr("it must be positive"));
  EXPECT_THAT(error_of(moving + "move = { duration = \"-l\" }\n"), HasSubstr("it must be positive"));
}

// Reading is linear in the size of the file: 10000 parameters read (the ctest timeout would
// catch the old quadratic reader) and an error after them names its line exactly.
TEST(read_model, many_parameters_keep_their_order_and_lines) {
  std::string text = "name = \"m\"\n[parameters]\n";
  const int n = 10000;
  for (int i = 0; i < n; ++i) text += "p" + std::to_string(i) + " = " + std::to_string(i + 1) + "\n";
  text += "[coordinates]\nx = 0.5\n[lagrangian]\nL = \"x_dot^2/2 - p0*x^2/2\"\n";
  const model m = parse_model(text, "models/m.toml");
  ASSERT_EQ(m.parameters.size(), static_cast<std::size_t>(n));
  EXPECT_EQ(m.parameters[9999].name, "p9999");
  EXPECT_EQ(m.parameters[9999].line, n + 2);
  EXPECT_EQ(m.parameters[9999].value, 10000.0);
  EXPECT_EQ(error_of(text + "[outputs]\nq = \"y\"\n"),
            "models/m.toml:" + std::to_string(n + 8) + ": output 'q': unknown symbol 'y' in \"y\"");
}
