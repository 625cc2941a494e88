// The integrators on problems with known solutions: orders, dense output, failures.
#include "elgen/runtime/integrator.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

#include "double_pendulum_runs.hpp"
#include "elgen/runtime/system.hpp"

using namespace elgen::runtime;

namespace {

// y1' = y2, y2' = −sin(y1) … a pendulum, and the Kepler problem with eccentricity 0.5 whose
// solution after one period is the initial state.
struct kepler {
  static constexpr int dimension = 4;
  using vector = Eigen::Matrix<double, 4, 1>;
  void operator()(double, const vector& y, vector& d) const {
    const double r2 = y[0] * y[0] + y[1] * y[1];
    const double r3 = r2 * std::sqrt(r2);
    d << y[2], y[3], -y[0] / r3, -y[1] / r3;
  }
  static vector initial(double e = 0.5) { return vector(1 - e, 0, 0, std::sqrt((1 + e) / (1 - e))); }
};

struct exponential {
  static constexpr int dimension = 1;
  using vector = Eigen::Matrix<double, 1, 1>;
  void operator()(double, const vector& y, vector& d) const { d = y; }
};

// y' = y², y(0) = 1: blows up at t = 1.
struct blow_up {
  static constexpr int dimension = 1;
  using vector = Eigen::Matrix<double, 1, 1>;
  void operator()(double, const vector& y, vector& d) const { d[0] = y[0] * y[0]; }
};

// y' = sqrt(y - 1): NaN once y < 1, which the solution y = 1 − t reaches … defined only for y ≥ 1.
struct nan_rhs {
  static constexpr int dimension = 1;
  using vector = Eigen::Matrix<double, 1, 1>;
  void operator()(double t, const vector&, vector& d) const { d[0] = t < 0.5 ? 1.0 : std::nan(""); }
};

template <template <class> class Stages, class System>
typename System::vector solve(const System& s, typename System::vector y0, double t_end, integrator_options o,
                              integrator_stats* stats = nullptr) {
  integrator<System, Stages> ode(s, o);
  ode.start(0, y0, t_end);
  step_status st;
  while ((st = ode.step()) == step_status::accepted) {
  }
  EXPECT_EQ(st, step_status::finished);
  EXPECT_DOUBLE_EQ(ode.t(), t_end);
  if (stats) *stats = ode.stats();
  return ode.y();
}

// Fixed steps of T/N and T/(2N) over one period: log2 of the error ratio is the order.
template <template <class> class Stages>
double fixed_step_order(int N) {
  const kepler k;
  const double period = 2 * M_PI;
  integrator_options o;
  double errors[2];
  for (int i = 0; i < 2; ++i) {
    o.fixed_step = period / (i == 0 ? N : 2 * N);
    errors[i] = (solve<Stages>(k, kepler::initial(0.2), period, o) - kepler::initial(0.2)).norm();
  }
  return std::log2(errors[0] / errors[1]);
}

}  // namespace

TEST(integrator, dopri5_has_order_5) {
  const double p = fixed_step_order<dopri5_stages>(200);
  EXPECT_NEAR(p, 5.0, 0.3);
}

TEST(integrator, dop853_has_order_8) {
  const double p = fixed_step_order<dop853_stages>(50);
  EXPECT_NEAR(p, 8.0, 0.4);
}

TEST(integrator, global_error_follows_the_tolerance) {
  // With local error control the global error is about proportional to the tolerance: a
  // tolerance 1/16 as large gives an error 1/16 as large, within a factor 2.5 either way.
  const kepler k;
  for (int m = 0; m < 2; ++m) {
    double errors[2];
    for (int i = 0; i < 2; ++i) {
      integrator_options o;
      o.rtol = o.atol = i == 0 ? 1e-8 : 1e-8 / 16;
      const auto y = m == 0 ? solve<dopri5_stages>(k, kepler::initial(), 2 * M_PI, o)
                            : solve<dop853_stages>(k, kepler::initial(), 2 * M_PI, o);
      errors[i] = (y - kepler::initial()).norm();
    }
    const double ratio = errors[0] / errors[1];
    EXPECT_GT(ratio, 16 / 2.5) << (m ? "dop853" : "dopri5");
    EXPECT_LT(ratio, 16 * 2.5) << (m ? "dop853" : "dopri5");
  }
}

TEST(integrator, meets_tight_tolerances) {
  const kepler k;
  integrator_options o;
  o.rtol = o.atol = 1e-13;
  EXPECT_LT((solve<dop853_stages>(k, kepler::initial(), 2 * M_PI, o) - kepler::initial()).norm(), 1e-10);
  const exponential e;
  const auto y = solve<dopri5_stages>(e, exponential::vector(1.0), 3.0, o);
  EXPECT_NEAR(y[0] / std::exp(3.0), 1.0, 1e-11);
}

template <template <class> class Stages>
void check_dense_output(double tolerance) {
  const exponential e;
  integrator_options o;
  o.rtol = o.atol = 1e-12;
  integrator<exponential, Stages> ode(e, o);
  ode.start(0, exponential::vector(1.0), 2.0);
  double worst = 0;
  while (ode.step() == step_status::accepted) {
    for (int i = 0; i <= 10; ++i) {
      const double t = ode.t_previous() + (ode.t() - ode.t_previous()) * i / 10.0;
      exponential::vector y;
      ode.dense(t, y);
      worst = std::max(worst, std::abs(y[0] / std::exp(t) - 1));
    }
  }
  EXPECT_LT(worst, tolerance);
}

TEST(integrator, dense_output_is_accurate_inside_steps) {
  check_dense_output<dopri5_stages>(1e-10);
  check_dense_output<dop853_stages>(1e-11);
}

TEST(integrator, dense_output_interpolates_the_step_ends) {
  const kepler k;
  integrator_options o;
  integrator<kepler, dop853_stages> ode(k, o);
  ode.start(0, kepler::initial(), 1.0);
  kepler::vector y_prev = kepler::initial(), y;
  while (ode.step() == step_status::accepted) {
    ode.dense(ode.t_previous(), y);
    EXPECT_LT((y - y_prev).norm(), 1e-15);
    ode.dense(ode.t(), y);
    EXPECT_LT((y - ode.y()).norm(), 1e-14);
    y_prev = ode.y();
  }
}

TEST(integrator, reports_step_size_underflow_at_a_blow_up) {
  const blow_up b;
  integrator_options o;
  integrator<blow_up, dopri5_stages> ode(b, o);
  ode.start(0, blow_up::vector(1.0), 2.0);
  step_status st;
  while ((st = ode.step()) == step_status::accepted) {
  }
  EXPECT_TRUE(st == step_status::step_size_underflow || st == step_status::non_finite);
  EXPECT_LT(ode.t(), 1.0);
  EXPECT_GT(ode.t(), 0.99);
}

TEST(integrator, reports_a_non_finite_right_hand_side) {
  const nan_rhs s;
  integrator_options o;
  integrator<nan_rhs, dop853_stages> ode(s, o);
  ode.start(0, nan_rhs::vector(0.0), 2.0);
  step_status st;
  while ((st = ode.step()) == step_status::accepted) {
  }
  EXPECT_TRUE(st == step_status::non_finite || st == step_status::step_size_underflow);
  EXPECT_LE(ode.t(), 0.5);
  EXPECT_TRUE(ode.y().allFinite());  // the last good state is kept
}

TEST(integrator, stops_after_max_steps) {
  const kepler k;
  integrator_options o;
  o.max_steps = 5;
  integrator<kepler, dopri5_stages> ode(k, o);
  ode.start(0, kepler::initial(), 100.0);
  step_status st;
  int accepted = 0;
  while ((st = ode.step()) == step_status::accepted) ++accepted;
  EXPECT_EQ(st, step_status::too_many_steps);
  EXPECT_LE(accepted, 5);
}

// The check at a run's start. The double pendulum's M = [[(m1 + m2) l1^2, m2 l1 l2 cos d],
// [m2 l1 l2 cos d, m2 l2^2]] (d = theta1 - theta2) has det = l1^2 l2^2 m2 (m1 + m2 sin^2 d).
TEST(lagrangian_system, the_mass_matrix_is_positive_definite_where_its_determinant_is_not_zero) {
  using model = elgen::models::double_pendulum;
  lagrangian_system<model> s;
  const auto state = [](double theta1, double theta2) {
    lagrangian_system<model>::vector y;
    y << theta1, theta2, 0.3, -0.2;
    return y;
  };
  EXPECT_TRUE(s.mass_matrix_positive_definite(0, state(0.4, -1.1)));
  EXPECT_TRUE(s.mass_matrix_positive_definite(0, state(0.7, 0.7)));  // m1 > 0: det = l1^2 l2^2 m1 m2
  const std::size_t m1 = 1, m2 = 2;                                  // parameter_names: g, m1, m2, l1, l2
  ASSERT_STREQ(model::parameter_names[m1], "m1");
  ASSERT_STREQ(model::parameter_names[m2], "m2");
  s.p[m1] = 0;  // det = l1^2 l2^2 m2^2 sin^2 d
  EXPECT_TRUE(s.mass_matrix_positive_definite(0, state(0.4, -1.1)));
  EXPECT_FALSE(s.mass_matrix_positive_definite(0, state(0.7, 0.7)));
  s.p[m1] = 1;
  s.p[m2] = 0;  // the second row vanishes
  EXPECT_FALSE(s.mass_matrix_positive_definite(0, state(0.4, -1.1)));
  s.p[m2] = -1;  // indefinite
  EXPECT_FALSE(s.mass_matrix_positive_definite(0, state(0.4, -1.1)));
  const std::vector<double> e = symmetric_eigenvalues(std::array<double, 4>{2, 1, 1, 2}.data(), 2);
  ASSERT_EQ(e.size(), 2u);
  EXPECT_NEAR(e[0], 1, 1e-15);
  EXPECT_NEAR(e[1], 3, 1e-15);
}

TEST(spd_solver, solves_positive_definite_systems_and_falls_back_on_others) {
  // A random SPD matrix (B B^T + I) of size 6: the unpivoted LDL^T against Eigen's LDLT.
  Eigen::Matrix<double, 6, 6> B;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) B(i, j) = std::sin(1.0 + i * 7 + j * 3);
  const Eigen::Matrix<double, 6, 6> M = B * B.transpose() + Eigen::Matrix<double, 6, 6>::Identity();
  Eigen::Matrix<double, 6, 1> b;
  for (int i = 0; i < 6; ++i) b[i] = 1.0 + i;
  const Eigen::Matrix<double, 6, 1> x = elgen::runtime::spd_solver<6>(M).solve(b);
  EXPECT_LT((M * x - b).norm(), 1e-12 * b.norm());
  // Symmetric but indefinite (a negative second pivot): the pivoting fallback still solves it.
  Eigen::Matrix3d S;
  S << 1, 2, 0, 2, 1, 0, 0, 0, 5;
  const Eigen::Vector3d c(1, 2, 3);
  const Eigen::Vector3d z = elgen::runtime::spd_solver<3>(S).solve(c);
  EXPECT_LT((S * z - c).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(
      elgen::runtime::spd_solver<1>(Eigen::Matrix<double, 1, 1>(4.0)).solve(Eigen::Matrix<double, 1, 1>(2.0))[0], 0.5);
}

TEST(spd_solver, two_right_hand_sides_at_once_give_what_each_alone_gives) {
  // The pass over both columns (a contact's free accelerations and a stop's direction) does each
  // column's operations in the same order as one solve: bit for bit the same, for the unpivoted
  // factorization, the pivoting fallback, a size of one and a run-time size.
  Eigen::Matrix<double, 5, 5> B;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) B(i, j) = std::cos(0.3 + i * 5 + j * 2);
  const Eigen::Matrix<double, 5, 5> M = B * B.transpose() + 0.1 * Eigen::Matrix<double, 5, 5>::Identity();
  Eigen::Matrix<double, 5, 1> a, b, x, y;
  for (int i = 0; i < 5; ++i) a[i] = 1.0 / (1 + i), b[i] = std::sin(2.0 * i) - 0.4;
  const elgen::runtime::spd_solver<5> solver(M);
  solver.solve(a, b, x, y);
  EXPECT_EQ(x, solver.solve(a));
  EXPECT_EQ(y, solver.solve(b));
  EXPECT_LT((M * x - a).norm(), 1e-10 * a.norm());
  EXPECT_LT((M * y - b).norm(), 1e-10 * b.norm());
  Eigen::Matrix3d S;  // indefinite: the pivoting LDLT
  S << 1, 2, 0, 2, 1, 0, 0, 0, 5;
  const elgen::runtime::spd_solver<3> pivoting(S);
  Eigen::Vector3d u, v;
  pivoting.solve(Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(-1, 0, 4), u, v);
  EXPECT_LT((S * u - Eigen::Vector3d(1, 2, 3)).norm(), 1e-12);
  EXPECT_LT((S * v - Eigen::Vector3d(-1, 0, 4)).norm(), 1e-12);
  Eigen::Matrix<double, 1, 1> one_x, one_y;
  elgen::runtime::spd_solver<1>(Eigen::Matrix<double, 1, 1>(4.0))
      .solve(Eigen::Matrix<double, 1, 1>(2.0), Eigen::Matrix<double, 1, 1>(-1.0), one_x, one_y);
  EXPECT_EQ(one_x[0], 0.5);
  EXPECT_EQ(one_y[0], -0.25);
  using dynamic = elgen::runtime::spd_solver<Eigen::Dynamic, 8>;
  const dynamic::matrix D = M;
  const dynamic::vector da = a, db = b;
  dynamic::vector dx, dy;
  const dynamic dsolver(D);
  dsolver.solve(da, db, dx, dy);
  EXPECT_EQ(dx, dsolver.solve(da));
  EXPECT_EQ(dy, dsolver.solve(db));
  EXPECT_EQ((Eigen::Matrix<double, 5, 1>(dx)), x);
}
