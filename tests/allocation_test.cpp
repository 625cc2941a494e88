// The integrator's inner loop allocates nothing: counted with a replaced global operator new.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "elgen/runtime/integrator.hpp"
#include "elgen/runtime/system.hpp"
#include "orthogonal_pendulum_runs.hpp"
#include "planar_chain_runs.hpp"

namespace {
std::atomic<long> allocations{0};
}

// AddressSanitizer replaces operator new itself (scripts/test --sanitize): there the counting
// replacement is left out and the tests are skipped.
#if defined(__SANITIZE_ADDRESS__)
#define ELGEN_COUNTS_ALLOCATIONS 0
#else
#define ELGEN_COUNTS_ALLOCATIONS 1
void* operator new(std::size_t n) {
  ++allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
// The replacements pair malloc with free; GCC's -Wmismatched-new-delete sees the operator new
// call site's pointer reach free and warns (at -O1 it inlines far enough to see it).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
#endif

using namespace elgen::runtime;

template <class Model, template <class> class Stages>
long allocations_while_stepping() {
  const lagrangian_system<Model> system;
  typename lagrangian_system<Model>::vector y0, y;
  for (std::size_t i = 0; i < Model::n_state; ++i) y0[static_cast<Eigen::Index>(i)] = Model::default_state[i];
  integrator_options o;
  integrator<lagrangian_system<Model>, Stages> ode(system, o);
  ode.start(0, y0, 5.0);
  const long before = allocations.load();
  int steps = 0;
  while (ode.step() == step_status::accepted) {
    ode.dense(0.5 * (ode.t_previous() + ode.t()), y);
    ++steps;
  }
  EXPECT_GT(steps, 10);
  return allocations.load() - before;
}

TEST(allocation, closed_form_accelerations_step_without_allocating) {
  if (!ELGEN_COUNTS_ALLOCATIONS) GTEST_SKIP() << "AddressSanitizer replaces operator new";
  static_assert(elgen::models::orthogonal_pendulum::has_accelerations);
  EXPECT_EQ((allocations_while_stepping<elgen::models::orthogonal_pendulum, dop853_stages>()), 0);
  EXPECT_EQ((allocations_while_stepping<elgen::models::orthogonal_pendulum, dopri5_stages>()), 0);
}

TEST(allocation, ldlt_solves_step_without_allocating) {
  if (!ELGEN_COUNTS_ALLOCATIONS) GTEST_SKIP() << "AddressSanitizer replaces operator new";
  static_assert(!elgen::models::planar_chain::has_accelerations);
  EXPECT_EQ((allocations_while_stepping<elgen::models::planar_chain, dop853_stages>()), 0);
  EXPECT_EQ((allocations_while_stepping<elgen::models::planar_chain, dopri5_stages>()), 0);
}
