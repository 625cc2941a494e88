// The memoized differentiator (generator/derivative.hpp) against GiNaC's own diff.
#include "derivative.hpp"

#include <gtest/gtest.h>

#include "euler_lagrange.hpp"
#include "expression.hpp"
#include "test_support.hpp"

using namespace elgen;
using namespace elgen::testing;
using GiNaC::ex;

namespace {

// True when the derivative is not zero (so that agreement means something).
bool expect_same_derivative(const ex& e, const GiNaC::symbol& x, differentiator& d) {
  const ex mine = d(e), theirs = e.diff(x);
  EXPECT_TRUE((mine - theirs).expand().is_zero()) << "d/d" << x << " of " << e << ":\n  " << mine << "\n  " << theirs;
  return !theirs.is_zero();
}

TEST(differentiator, agrees_with_ginac_on_the_residual_of_every_shipped_model) {
  for (const std::string name : {"simple_pendulum", "double_pendulum", "planar_chain", "spherical_pendulum",
                                 "orthogonal_pendulum", "damped_driven_pendulum", "furze_pivot", "seated_swing",
                                 "standing_swing", "double_pendulum_wall", "bouncing_ball", "furze_pivot_impact"}) {
    SCOPED_TRACE(name);
    const model m = read_model(model_path(name));
    const derivation dv = derive(m);
    // Pointers: a realsymbol copied into a GiNaC::symbol is another symbol (it compares unequal).
    std::vector<const GiNaC::symbol*> variables{&m.t};
    for (const auto& c : m.coordinates) variables.insert(variables.end(), {&c.q, &c.q_dot, &c.q_ddot});
    for (const auto& c : m.controls) variables.insert(variables.end(), {&c.u, &c.u_dot, &c.u_ddot});
    for (const auto& p : m.parameters) variables.push_back(&p.symbol);
    std::size_t nonzero = 0;
    for (const GiNaC::symbol* x : variables) {
      differentiator d(*x);  // one per variable, shared by the rows (as the code generator does)
      for (std::size_t i = 0; i < m.n(); ++i) {
        ex r = dv.forcing_moving[i];
        for (std::size_t k = 0; k < m.n(); ++k) r -= dv.mass_matrix(i, k) * m.coordinates[k].q_ddot;
        nonzero += expect_same_derivative(r, *x, d);
      }
      nonzero += expect_same_derivative(dv.energy, *x, d);
    }
    EXPECT_GT(nonzero, variables.size() / 2);
  }
}

TEST(differentiator, powers_functions_and_a_variable_that_is_a_realsymbol) {
  const GiNaC::realsymbol x("x"), y("y");
  const GiNaC::symbol z("z");
  const std::vector<ex> cases{3 * x * GiNaC::sin(x * y) + GiNaC::pow(x, 3) * y,
                              GiNaC::pow(x, y),
                              GiNaC::pow(y, x),  // symbolic exponents
                              GiNaC::pow(GiNaC::sin(x) + y, -2) * GiNaC::cos(x * x),
                              GiNaC::exp(GiNaC::sqrt(1 + x * x)) / (2 + GiNaC::cos(y)),
                              GiNaC::atan2(y, x) + GiNaC::abs(z) * GiNaC::tanh(x),
                              x * x * GiNaC::sin(x) * GiNaC::sin(x) * z,  // repeated factors
                              ex(5),
                              z,
                              x};
  for (const GiNaC::symbol* v : std::vector<const GiNaC::symbol*>{&x, &y, &z}) {
    differentiator d(*v);
    for (const auto& e : cases) {
      expect_same_derivative(e, *v, d);
      expect_same_derivative(e, *v, d);  // again, from the memo
    }
  }
  EXPECT_TRUE(differentiate(x * y, x).is_equal(y));  // a realsymbol copied into the differentiator
  EXPECT_TRUE(differentiate(x * y, z).is_zero());
}

}  // namespace
