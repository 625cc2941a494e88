// The linearization's generated Jacobians (tangent.hpp's field_jacobian and the headers' residual,
// parameter and guard Jacobians) against differences of the generated functions, for every
// shipped model. (The state transition matrix and periodic orbits: tangent_test.cpp.)

#include <gtest/gtest.h>

#include <algorithm>
#include <complex>
#include <random>

#include "bouncing_ball_runs.hpp"
#include "damped_driven_pendulum_runs.hpp"
#include "double_pendulum_runs.hpp"
#include "double_pendulum_wall_runs.hpp"
#include "elgen/runtime/periodic_orbit.hpp"
#include "elgen/runtime/tangent.hpp"
#include "furze_pivot_impact_runs.hpp"
#include "furze_pivot_runs.hpp"
#include "orthogonal_pendulum_runs.hpp"
#include "planar_chain_runs.hpp"
#include "runtime_support.hpp"
#include "seated_swing_runs.hpp"
#include "simple_pendulum_runs.hpp"
#include "spherical_pendulum_runs.hpp"
#include "standing_swing_runs.hpp"
#include "strobed_pendulum_runs.hpp"
#include "table_ball_runs.hpp"

namespace {

using namespace elgen::runtime;
namespace models = elgen::models;

using elgen::testing::scaled_difference;
using elgen::testing::state_near_default;

template <class Model>
class generated_jacobians : public ::testing::Test {};

using shipped =
    ::testing::Types<models::bouncing_ball, models::damped_driven_pendulum, models::double_pendulum,
                     models::double_pendulum_wall, models::furze_pivot, models::furze_pivot_impact,
                     models::orthogonal_pendulum, models::planar_chain, models::seated_swing, models::simple_pendulum,
                     models::spherical_pendulum, models::standing_swing, models::table_ball>;
TYPED_TEST_SUITE(generated_jacobians, shipped);

// dF/dX from the residual Jacobian against extrapolated differences of F itself (the closed-form
// accelerations or M^-1 f), at random states: two independent routes.
TYPED_TEST(generated_jacobians, field_jacobian_equals_differences_of_the_field) {
  using Model = TypeParam;
  constexpr int N = static_cast<int>(Model::n_state);
  constexpr int D = tangent_dimension<Model>;
  std::mt19937_64 rng(17);
  const lagrangian_system<Model> s;
  for (int trial = 0; trial < 4; ++trial) {
    const auto y = state_near_default<Model>(rng);
    const double t = 0.37 * trial;
    typename lagrangian_system<Model>::vector f;
    s(t, y, f);
    const tangent_matrix<Model> A = field_jacobian(s, t, y, f);
    tangent_matrix<Model> differences = tangent_matrix<Model>::Zero();
    for (int j = 0; j < N; ++j)
      differences.col(j) = extrapolated_difference(
          [&](double h) {
            auto x = y;
            x[j] += h;
            return extended_field(s, t, x);
          },
          1e-3);
    if constexpr (D > N)
      differences.col(N) = extrapolated_difference([&](double h) { return extended_field(s, t + h, y); }, 1e-3);
    EXPECT_LT(scaled_difference(A, differences), 1e-8) << Model::name << " trial " << trial << "\nA =\n"
                                                       << A << "\ndifferences =\n"
                                                       << differences;
  }
}

TYPED_TEST(generated_jacobians, parameter_jacobian_equals_differences_of_the_field) {
  using Model = TypeParam;
  constexpr int n = static_cast<int>(Model::n_coordinates);
  constexpr int N = static_cast<int>(Model::n_state);
  constexpr int P = static_cast<int>(Model::n_parameters);
  std::mt19937_64 rng(23);
  const lagrangian_system<Model> s;
  const auto y = state_near_default<Model>(rng);
  const double t = 0.5;
  typename lagrangian_system<Model>::vector f;
  s(t, y, f);
  Eigen::Matrix<double, n, P, Eigen::RowMajor> Jp;
  const typename lagrangian_system<Model>::controls none{};
  Model::residual_parameter_jacobian(t, y.data(), s.u.data(), s.p.data(), f.data(), none.data(), none.data(),
                                     Jp.data());
  Eigen::Matrix<double, n, n> M;
  Model::mass_matrix(t, y.data(), s.u.data(), s.p.data(), M.data());
  for (int j = 0; j < P; ++j) {
    const Eigen::Matrix<double, n, 1> exact = spd_solver<n>(M).solve(Jp.col(j));
    const auto differences = extrapolated_difference(
        [&](double h) {
          lagrangian_system<Model> moved = s;
          moved.p[static_cast<std::size_t>(j)] += h;
          typename lagrangian_system<Model>::vector g;
          moved(t, y, g);
          return g.template tail<n>().eval();
        },
        s.p[static_cast<std::size_t>(j)] != 0 ? 1e-3 * std::abs(s.p[static_cast<std::size_t>(j)]) : 1e-3);
    EXPECT_LT(scaled_difference(exact, differences), 1e-8) << Model::name << " parameter " << Model::parameter_names[j];
  }
  static_cast<void>(N);
}

TYPED_TEST(generated_jacobians, guard_jacobian_equals_differences_of_the_guards) {
  using Model = TypeParam;
  constexpr int N = static_cast<int>(Model::n_state);
  constexpr int K = static_cast<int>(Model::n_events);
  if constexpr (K > 0) {
    std::mt19937_64 rng(29);
    const lagrangian_system<Model> s;
    const auto y = state_near_default<Model>(rng);
    Eigen::Matrix<double, K, N, Eigen::RowMajor> G;
    Model::guard_jacobian(0.3, y.data(), s.u.data(), s.p.data(), G.data());
    for (int j = 0; j < N; ++j) {
      const auto differences = extrapolated_difference(
          [&](double h) {
            auto x = y;
            x[j] += h;
            Eigen::Matrix<double, K, 1> g;
            const typename lagrangian_system<Model>::controls held{};
            Model::guards(0.3, x.data(), s.u.data(), s.p.data(), held.data(), held.data(), g.data());
            return g;
          },
          1e-3);
      EXPECT_LT(scaled_difference(G.col(j), differences), 1e-9) << Model::name << " column " << j;
    }
  }
}

}  // namespace
