// The complementarity solver of contacts and simultaneous impacts: known small problems, the
// degenerate ones (redundant stops, a singular A), and random positive semidefinite problems
// whose A x is checked against an independent method (projected gradient descent on the
// equivalent convex program min x'Ax/2 + b'x over x >= 0, where A x is unique).
#include "elgen/runtime/complementarity.hpp"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <random>
#include <vector>

using namespace elgen::runtime;

namespace {

struct problem {
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
};

Eigen::VectorXd solve(const problem& p, bool* found = nullptr) {
  Eigen::VectorXd x(p.b.size());
  const bool ok = solve_complementarity(p.A.data(), p.b.data(), static_cast<int>(p.b.size()), x.data());
  if (found) *found = ok;
  return x;
}

// Projected gradient descent with the step 1/||A||, long enough to converge on these sizes.
Eigen::VectorXd projected_gradient(const problem& p) {
  const double step = 1.0 / std::max(1e-300, p.A.operatorNorm());
  Eigen::VectorXd x = Eigen::VectorXd::Zero(p.b.size());
  for (int it = 0; it < 200000; ++it) x = (x - step * (p.A * x + p.b)).cwiseMax(0.0);
  return x;
}

}  // namespace

TEST(complementarity, nothing_to_push_is_a_zero_solution) {
  const problem p{Eigen::MatrixXd::Identity(2, 2), Eigen::Vector2d(1.0, 0.0)};
  EXPECT_EQ(solve(p), Eigen::Vector2d::Zero());
}

TEST(complementarity, one_stop_is_its_force_sign) {
  problem p{Eigen::MatrixXd::Constant(1, 1, 2.0), Eigen::VectorXd::Constant(1, -4.0)};
  EXPECT_DOUBLE_EQ(solve(p)[0], 2.0);
  p.b[0] = 4.0;
  EXPECT_EQ(solve(p)[0], 0.0);
}

TEST(complementarity, a_coupled_pair_keeps_only_the_force_that_is_needed) {
  // A = [[2, 1], [1, 2]], b = (-2, 1): x = (1, 0) with w = (0, 2).
  problem p{(Eigen::Matrix2d() << 2, 1, 1, 2).finished(), Eigen::Vector2d(-2.0, 1.0)};
  const Eigen::VectorXd x = solve(p);
  EXPECT_NEAR(x[0], 1.0, 1e-15);
  EXPECT_EQ(x[1], 0.0);
  // Both needed: b = (-3, -3): x = (1, 1).
  p.b << -3, -3;
  const Eigen::VectorXd both = solve(p);
  EXPECT_NEAR(both[0], 1.0, 1e-15);
  EXPECT_NEAR(both[1], 1.0, 1e-15);
}

TEST(complementarity, a_redundant_stop_carries_nothing) {
  // Two guards along one normal: A singular; the load is carried once.
  const problem p{Eigen::MatrixXd::Ones(2, 2), Eigen::Vector2d(-1.0, -1.0)};
  bool found = false;
  const Eigen::VectorXd x = solve(p, &found);
  ASSERT_TRUE(found);
  EXPECT_NEAR(x.sum(), 1.0, 1e-15);
  EXPECT_EQ(std::min(x[0], x[1]), 0.0);
}

TEST(complementarity, an_infeasible_problem_is_reported) {
  // No force can act (A = 0) and the motion goes into the stop.
  const problem p{Eigen::MatrixXd::Zero(1, 1), Eigen::VectorXd::Constant(1, -1.0)};
  bool found = true;
  EXPECT_EQ(solve(p, &found)[0], 0.0);
  EXPECT_FALSE(found);
}

TEST(complementarity, random_semidefinite_problems_agree_with_projected_gradient) {
  std::mt19937_64 rng(16);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 60; ++trial) {
    const int m = 1 + trial % 6, rank = 1 + (trial / 6) % m;  // full rank and rank-deficient
    Eigen::MatrixXd B(m, rank);
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < rank; ++j) B(i, j) = normal(rng);
    problem p{B * B.transpose(), Eigen::VectorXd(m)};
    // b in the range of A where A is singular (a feasible problem), else anything.
    Eigen::VectorXd c(rank);
    for (int j = 0; j < rank; ++j) c[j] = normal(rng);
    p.b = rank < m ? Eigen::VectorXd(B * c) : Eigen::VectorXd::NullaryExpr(m, [&] { return normal(rng); });
    bool found = false;
    const Eigen::VectorXd x = solve(p, &found);
    ASSERT_TRUE(found) << "trial " << trial;
    const Eigen::VectorXd w = p.A * x + p.b;
    const double scale = p.b.cwiseAbs().maxCoeff() + p.A.cwiseAbs().maxCoeff() * x.cwiseAbs().maxCoeff();
    EXPECT_GE(x.minCoeff(), 0.0) << "trial " << trial;
    EXPECT_GE(w.minCoeff(), -1e-9 * scale) << "trial " << trial;
    EXPECT_LT(std::abs(x.dot(w)), 1e-9 * scale * (1 + x.cwiseAbs().maxCoeff())) << "trial " << trial;
    const Eigen::VectorXd reference = projected_gradient(p);
    EXPECT_LT((p.A * x - p.A * reference).cwiseAbs().maxCoeff(), 1e-6 * scale) << "trial " << trial;
  }
}

TEST(complementarity, sixteen_stops_are_solved) {
  // The largest size: a diagonal problem whose every other stop pushes.
  const int m = max_complementarity_size;
  problem p{Eigen::MatrixXd::Identity(m, m) * 2.0, Eigen::VectorXd(m)};
  for (int i = 0; i < m; ++i) p.b[i] = i % 2 == 0 ? -2.0 : 1.0;
  bool found = false;
  const Eigen::VectorXd x = solve(p, &found);
  ASSERT_TRUE(found);
  for (int i = 0; i < m; ++i) EXPECT_DOUBLE_EQ(x[i], i % 2 == 0 ? 1.0 : 0.0) << i;
}

TEST(complementarity, the_held_solve_drops_a_dependent_row) {
  // A = [[1, 1], [1, 1]], A x = -b with b = (-2, -2): x = (2, 0).
  const Eigen::Matrix2d A = Eigen::Matrix2d::Ones();
  const Eigen::Vector2d b(-2.0, -2.0);
  Eigen::Vector2d x;
  solve_held(A.data(), b.data(), 2, x.data());
  EXPECT_NEAR(x[0], 2.0, 1e-15);
  EXPECT_EQ(x[1], 0.0);
}

TEST(complementarity, a_nonsymmetric_problem_of_stops_held_by_their_resets) {
  // Random nonsymmetric A (a reset's direction is not M^-1 G^T) with a P-matrix (diagonally
  // dominant, positive diagonal): the solution is unique; checked against its conditions, and
  // the held solve against Eigen's LU, including a dependent row (dropped: x_2 = 0).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    const int m = 1 + trial % 5;
    problem p{Eigen::MatrixXd(m, m), Eigen::VectorXd(m)};
    for (int i = 0; i < m; ++i) {
      for (int j = 0; j < m; ++j) p.A(i, j) = u(rng);
      p.A(i, i) = m + 1.0 + u(rng);
      p.b[i] = 3 * u(rng);
    }
    Eigen::VectorXd x(m);
    ASSERT_TRUE(solve_complementarity(p.A.data(), p.b.data(), m, x.data(), false)) << trial;
    const Eigen::VectorXd w = p.A * x + p.b;
    for (int i = 0; i < m; ++i) {
      EXPECT_GE(x[i], 0.0);
      EXPECT_GE(w[i], -1e-12);
      EXPECT_LT(std::abs(x[i] * w[i]), 1e-12);
    }
    Eigen::VectorXd held(m);
    solve_held(p.A.data(), p.b.data(), m, held.data(), false);
    EXPECT_LT((held - p.A.lu().solve(-p.b)).norm(), 1e-12 * (1 + held.norm())) << trial;
  }
  // Rows 0 and 2 dependent: row 2 = 2 row 0, with b consistent.
  Eigen::Matrix3d A;
  A << 2, 1, 0.5, 0.3, 3, 1, 4, 2, 1;
  const Eigen::Vector3d b(-1, 2, -2);
  Eigen::Vector3d x;
  solve_held(A.data(), b.data(), 3, x.data(), false);
  EXPECT_LT((A * x + b).norm(), 1e-13);
  EXPECT_EQ(x.cwiseAbs().minCoeff(), 0.0);
}
