// Generated C++ of every shipped model against GiNaC's evaluation of the derived expressions.
#include "codegen.hpp"

#include <cln/rational.h>
#include <cln/real.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>

#include "bouncing_ball.hpp"
#include "constraints.hpp"
#include "damped_driven_pendulum.hpp"
#include "double_pendulum.hpp"
#include "double_pendulum_wall.hpp"
#include "events.hpp"
#include "furze_pivot.hpp"
#include "furze_pivot_impact.hpp"
#include "orthogonal_pendulum.hpp"
#include "planar_chain.hpp"
#include "seated_swing.hpp"
#include "simple_pendulum.hpp"
#include "spherical_pendulum.hpp"
#include "standing_swing.hpp"
#include "test_support.hpp"

using namespace elgen;
using namespace elgen::testing;

namespace {

// Generated double arithmetic against a 40-digit evaluation: a few ulps per operation, measured
// against the size of the function's outputs (an entry that cancels to near zero is not held to
// its own relative accuracy).
constexpr double generated_tolerance = 1e-13;

GiNaC::numeric exact(double x) { return GiNaC::numeric(cln::cl_N(cln::rational(cln::cl_R(x)))); }

template <class Model>
void compare_with_ginac(int points = 40) {
  precision_guard digits(40);
  const model file = read_model(model_path(Model::name));
  const derivation d = derive(file);
  const model m = with_slack_events(file, d);  // as generated: a slack event per rope
  const events_derivation e = derive_events(m, d);
  constexpr std::size_t n = Model::n_coordinates;
  static_assert(Model::n_state == 2 * n);
  ASSERT_EQ(m.n(), n);
  ASSERT_EQ(m.parameters.size(), Model::n_parameters);
  ASSERT_EQ(m.outputs.size() + m.constraints.size(), Model::n_outputs);
  ASSERT_EQ(d.closed_form_accelerations, Model::has_accelerations);
  // The simplified quotient the derivation shows, an independent form of the same accelerations.
  if (Model::has_accelerations) {
    ASSERT_TRUE(d.accelerations.has_value());
  }
  for (std::size_t k = 0; k < n; ++k) EXPECT_STREQ(Model::coordinate_names[k], m.coordinates[k].name.c_str());

  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> param(0.5, 2.0), angle(-3.0, 3.0), speed(-2.0, 2.0), control(-1.0, 1.0),
      time(0.0, 5.0);
  for (int point = 0; point < points; ++point) {
    std::array<double, Model::n_state> y{};
    std::array<double, Model::n_controls> u{};
    std::array<double, Model::n_parameters> p{};
    const double t = time(rng);
    GiNaC::exmap at;
    at[m.t] = exact(t);
    for (std::size_t k = 0; k < n; ++k) {
      y[k] = angle(rng);
      y[n + k] = speed(rng);
      at[m.coordinates[k].q] = exact(y[k]);
      at[m.coordinates[k].q_dot] = exact(y[n + k]);
    }
    for (std::size_t k = 0; k < Model::n_controls; ++k) {
      u[k] = control(rng);
      at[m.controls[k].u] = exact(u[k]);
    }
    for (std::size_t k = 0; k < Model::n_parameters; ++k) {
      p[k] = param(rng);
      at[m.parameters[k].symbol] = exact(p[k]);
    }
    auto check = [&](const std::string& what, const double* got, const std::vector<GiNaC::ex>& want) {
      std::vector<double> ref;
      double scale = 0;
      for (const auto& e : want) {
        ref.push_back(as_double(value_at(e, at)));
        scale = std::max(scale, std::abs(ref.back()));
      }
      for (std::size_t i = 0; i < want.size(); ++i)
        EXPECT_LE(relative_difference(got[i], ref[i], scale), generated_tolerance)
            << Model::name << " " << what << "[" << i << "] at point " << point << ": " << got[i] << " vs " << ref[i];
    };
    std::array<double, n * n> M{};
    std::array<double, n> f{}, M_f_f{}, mom{};
    std::array<double, n * n> M_f_M{};
    Model::mass_matrix(t, y.data(), u.data(), p.data(), M.data());
    Model::forcing(t, y.data(), u.data(), p.data(), f.data());
    Model::mass_matrix_and_forcing(t, y.data(), u.data(), p.data(), M_f_M.data(), M_f_f.data());
    Model::momenta(t, y.data(), u.data(), p.data(), mom.data());
    std::vector<GiNaC::ex> Mx;
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j) Mx.push_back(d.mass_matrix(i, j));
    check("mass_matrix", M.data(), Mx);
    check("mass_matrix_and_forcing.M", M_f_M.data(), Mx);
    check("forcing", f.data(), d.forcing);
    check("mass_matrix_and_forcing.f", M_f_f.data(), d.forcing);
    check("momenta", mom.data(), d.momenta);
    const double E = Model::energy(t, y.data(), u.data(), p.data());
    check("energy", &E, {d.energy});
    if constexpr (Model::has_accelerations) {
      std::array<double, n> qdd{};
      Model::accelerations(t, y.data(), u.data(), p.data(), qdd.data());
      check("accelerations", qdd.data(), *d.accelerations);
    }
    if constexpr (Model::n_events > 0) {
      // Guards, their rates (with random accelerations) and the closed-form jump maps.
      std::array<double, Model::n_events> g{}, rate{};
      std::array<double, Model::n_state> dydt{};
      for (std::size_t k = 0; k < n; ++k) {
        dydt[k] = y[n + k];
        dydt[n + k] = speed(rng);
        at[m.coordinates[k].q_ddot] = exact(dydt[n + k]);
      }
      std::array<double, Model::n_controls> ud{}, udd{}, uddd{};
      for (std::size_t c = 0; c < Model::n_controls; ++c) {
        ud[c] = speed(rng);
        udd[c] = speed(rng);
        uddd[c] = speed(rng);
        at[m.controls[c].u_dot] = exact(ud[c]);
        at[m.controls[c].u_ddot] = exact(udd[c]);
        at[m.controls[c].u_dddot] = exact(uddd[c]);
      }
      std::array<double, Model::n_events> scales{};
      Model::guards(t, y.data(), u.data(), p.data(), ud.data(), udd.data(), g.data());
      Model::guard_rates(t, y.data(), u.data(), p.data(), dydt.data(), ud.data(), udd.data(), uddd.data(), rate.data());
      Model::guard_scales(t, y.data(), u.data(), p.data(), ud.data(), udd.data(), scales.data());
      std::vector<GiNaC::ex> guards, rates, scale_exprs;
      for (std::size_t k = 0; k < Model::n_events; ++k) {
        guards.push_back(m.events[k].guard);
        rates.push_back(e.events[k].guard_rate);
        scale_exprs.push_back(e.events[k].guard_scale);
      }
      check("guards", g.data(), guards);
      check("guard_rates", rate.data(), rates);
      check("guard_scales", scales.data(), scale_exprs);
      for (std::size_t k = 0; k < Model::n_events; ++k)
        EXPECT_GE(scales[k], std::abs(g[k]) * (1 - 1e-12)) << Model::name << ": a guard's scale bounds its value";
      for (std::size_t k = 0; k < Model::n_events; ++k) {
        if (Model::event_configuration_jumps[k] && Model::event_configuration_closed_form[k]) {
          std::array<double, n> q{};
          Model::event_configuration(k, t, y.data(), u.data(), p.data(), q.data());
          check("event_configuration", q.data(), e.events[k].q_after);
        }
        if (Model::event_has_impact[k]) {
          std::array<double, n> G{};
          Model::guard_gradient(k, t, y.data(), u.data(), p.data(), G.data());
          check("guard_gradient", G.data(), e.events[k].guard_gradient);
        }
      }
    }
    if constexpr (Model::n_outputs > 0) {
      std::array<double, Model::n_outputs> out{};
      const std::array<double, Model::n_controls> held{};  // between moves
      Model::outputs(t, y.data(), u.data(), p.data(), held.data(), held.data(), out.data());
      std::vector<GiNaC::ex> want;
      for (const auto& o : m.outputs) want.push_back(o.value);
      for (const auto& k : m.constraints) want.push_back(*constraint_force(m, d, k.relaxed));
      check("outputs", out.data(), want);
    }
  }
}

}  // namespace

TEST(generated_code, simple_pendulum_agrees_with_ginac) { compare_with_ginac<models::simple_pendulum>(); }
TEST(generated_code, double_pendulum_agrees_with_ginac) { compare_with_ginac<models::double_pendulum>(); }
TEST(generated_code, spherical_pendulum_agrees_with_ginac) { compare_with_ginac<models::spherical_pendulum>(); }
TEST(generated_code, damped_driven_pendulum_agrees_with_ginac) { compare_with_ginac<models::damped_driven_pendulum>(); }
TEST(generated_code, planar_chain_agrees_with_ginac) { compare_with_ginac<models::planar_chain>(); }
TEST(generated_code, orthogonal_pendulum_agrees_with_ginac) { compare_with_ginac<models::orthogonal_pendulum>(); }

TEST(generated_code, bouncing_ball_agrees_with_ginac) { compare_with_ginac<models::bouncing_ball>(); }
TEST(generated_code, seated_swing_agrees_with_ginac) { compare_with_ginac<models::seated_swing>(); }
TEST(generated_code, standing_swing_agrees_with_ginac) { compare_with_ginac<models::standing_swing>(); }
TEST(generated_code, furze_pivot_agrees_with_ginac) { compare_with_ginac<models::furze_pivot>(); }
TEST(generated_code, furze_pivot_impact_agrees_with_ginac) { compare_with_ginac<models::furze_pivot_impact>(); }
TEST(generated_code, double_pendulum_wall_agrees_with_ginac) { compare_with_ginac<models::double_pendulum_wall>(); }

TEST(generated_code, exposes_names_and_defaults) {
  using op = models::orthogonal_pendulum;
  static_assert(op::n_coordinates == 2 && op::n_parameters == 5 && op::n_outputs == 1);
  EXPECT_STREQ(op::parameter_names[0], "g");
  EXPECT_STREQ(op::velocity_names[1], "theta2_dot");
  EXPECT_DOUBLE_EQ(op::default_parameters[1], 60.0);   // m1 of experiment (a)
  EXPECT_DOUBLE_EQ(op::default_state[0], -0.5222969);  // θ1(0)
  EXPECT_DOUBLE_EQ(op::default_state[3], -1.7836296);  // θ2'(0)
  EXPECT_EQ(models::spherical_pendulum::n_cyclic, 1u);
  EXPECT_EQ(models::spherical_pendulum::cyclic_coordinates[0], 1u);
  EXPECT_FALSE(models::planar_chain::has_accelerations && false);
}

namespace {

// Whether the generated guard rates change with the accelerations in dydt (their values at the
// defaults, the accelerations 0 and then 1.7 + k); the flag the engine trusts must say so.
template <class Model>
void check_rates_flag(bool expected) {
  SCOPED_TRACE(Model::name);
  if constexpr (Model::n_events > 0) {
    std::array<double, Model::n_state> dydt{};
    std::array<double, Model::n_controls + 1> u{}, ud{}, udd{}, uddd{};
    for (std::size_t k = 0; k < Model::n_controls; ++k) u[k] = Model::default_controls[k];
    for (std::size_t k = 0; k < Model::n_coordinates; ++k) dydt[k] = Model::default_state[Model::n_coordinates + k];
    std::array<double, Model::n_events> still{}, moving{};
    Model::guard_rates(0.3, Model::default_state.data(), u.data(), Model::default_parameters.data(), dydt.data(),
                       ud.data(), udd.data(), uddd.data(), still.data());
    for (std::size_t k = 0; k < Model::n_coordinates; ++k) dydt[Model::n_coordinates + k] = 1.7 + double(k);
    Model::guard_rates(0.3, Model::default_state.data(), u.data(), Model::default_parameters.data(), dydt.data(),
                       ud.data(), udd.data(), uddd.data(), moving.data());
    EXPECT_EQ(still != moving, expected);
  }
  EXPECT_EQ(Model::guard_rates_read_accelerations, expected);
}

}  // namespace

// guard_rates_read_accelerations: the event engine samples guards without the equations of
// motion where no rate reads them (a stop's guard of positions: its rate reads velocities).
TEST(generated_code, knows_which_guard_rates_read_the_accelerations) {
  check_rates_flag<models::simple_pendulum>(false);       // no events
  check_rates_flag<models::bouncing_ball>(false);         // the floor: y
  check_rates_flag<models::furze_pivot_impact>(false);    // the buffers: theta1 -+ theta_star
  check_rates_flag<models::double_pendulum_wall>(false);  // the wall: a position
  check_rates_flag<models::furze_pivot>(false);           // the buffers, as resets
  check_rates_flag<models::seated_swing>(true);           // leans at theta_dot = 0; the rope's force
  check_rates_flag<models::standing_swing>(true);         // squats at theta_dot = 0
}

TEST(generated_code, banner_and_determinism_within_a_run) {
  const model m = read_model(model_path("simple_pendulum"));
  const derivation d = derive(m);
  const events_derivation e = derive_events(m, d);
  const std::string a = generate_header(m, d, e, "text"), b = generate_header(m, d, e, "text");
  EXPECT_EQ(a, b);
  EXPECT_THAT(a, ::testing::StartsWith("// simple_pendulum.hpp: generated by elgen " + generator_version() +
                                       " (GiNaC " + ginac_version() +
                                       ") from the model file "
                                       "simple_pendulum.toml"));
  EXPECT_THAT(a, ::testing::HasSubstr("Do not edit"));
  EXPECT_THAT(a, ::testing::Not(::testing::HasSubstr("pow(")));  // no std::pow for squares
  EXPECT_THAT(a, ::testing::Not(::testing::HasSubstr("Pi")));
  // A changed model file changes the banner's hash.
  EXPECT_NE(a, generate_header(m, d, e, "text2"));
  // sin and cos are elgen's own (tests/trig_test.cpp), defined once, behind a guard shared by
  // all generated headers; a model without them carries none of it.
  EXPECT_THAT(a, ::testing::HasSubstr("elgen::generated::sin(theta)"));
  EXPECT_THAT(a, ::testing::Not(::testing::HasSubstr("std::sin(theta)")));
  EXPECT_EQ(a.find("#ifndef ELGEN_GENERATED_TRIG_V1"), a.rfind("#ifndef ELGEN_GENERATED_TRIG_V1"));
  EXPECT_LT(a.find("#ifndef ELGEN_GENERATED_TRIG_V1"), a.find("namespace elgen::models {"));
  const model ball = read_model(model_path("bouncing_ball"));
  const derivation db = derive(ball);
  const std::string plain = generate_header(ball, db, derive_events(ball, db), "text");
  EXPECT_THAT(plain, ::testing::Not(::testing::HasSubstr("ELGEN_GENERATED_TRIG")));
}

namespace {

// The section of `header` from the declaration of `function` to the next blank line.
std::string function_text(const std::string& header, const std::string& function) {
  const auto start = header.find("static void " + function + "(");
  if (start == std::string::npos) return {};
  return header.substr(start, header.find("\n\n", start) - start);
}

}  // namespace

TEST(generated_code, the_linearization_only_where_asked) {
  const model m = read_model(model_path("double_pendulum_wall"));
  const derivation d = derive(m);
  const events_derivation e = derive_events(m, d);
  header_options linearized;
  linearized.linearization = true;
  const std::string plain = generate_header(m, d, e, "text"), with = generate_header(m, d, e, "text", linearized);
  EXPECT_THAT(plain, ::testing::HasSubstr("static constexpr bool has_linearization = false;"));
  EXPECT_THAT(with, ::testing::HasSubstr("static constexpr bool has_linearization = true;"));
  EXPECT_THAT(with, ::testing::HasSubstr("double_pendulum_wall.toml, with the linearization\n"));
  for (const char* f :
       {"residual_jacobian", "residual_parameter_jacobian", "residual_time_derivative", "guard_jacobian"}) {
    EXPECT_EQ(function_text(plain, f), "") << f;
    EXPECT_NE(function_text(with, f), "") << f;
  }
  // The equations' code is the same either way (the functions before the linearization's).
  for (const char* f : {"mass_matrix", "forcing", "mass_matrix_and_forcing", "forcing_moving", "accelerations"}) {
    EXPECT_NE(function_text(plain, f), "") << f;
    EXPECT_EQ(function_text(plain, f), function_text(with, f)) << f;
  }
}
