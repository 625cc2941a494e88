#pragma once
// The first-order system y' = (q_dot, q_ddot) of a generated model: q_ddot from the generated
// closed form when there is one, else M q_ddot = f solved with Eigen's LDLT on fixed-size
// matrices (no allocation, no virtual call).

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Core>
#include <array>

namespace elgen::runtime {

template <class Model>
struct lagrangian_system {
  static constexpr int n = static_cast<int>(Model::n_coordinates);
  static constexpr int dimension = static_cast<int>(Model::n_state);
  using vector = Eigen::Matrix<double, dimension, 1>;
  using parameters = std::array<double, Model::n_parameters>;
  using controls = std::array<double, Model::n_controls>;

  parameters p = Model::default_parameters;
  controls u = Model::default_controls;

  void operator()(double t, const vector& y, vector& dydt) const {
    dydt.template head<n>() = y.template tail<n>();
    if constexpr (Model::has_accelerations) {
      Model::accelerations(t, y.data(), u.data(), p.data(), dydt.data() + n);
    } else {
      Eigen::Matrix<double, n, n> M;  // symmetric: row- and column-major agree
      Eigen::Matrix<double, n, 1> f;
      Model::mass_matrix_and_forcing(t, y.data(), u.data(), p.data(), M.data(), f.data());
      dydt.template tail<n>() = M.ldlt().solve(f);
    }
  }

  double energy(double t, const vector& y) const { return Model::energy(t, y.data(), u.data(), p.data()); }

  // True when M(q, t) is numerically positive definite (what the model's motion needs).
  bool mass_matrix_positive_definite(double t, const vector& y) const {
    Eigen::Matrix<double, n, n> M;
    Model::mass_matrix(t, y.data(), u.data(), p.data(), M.data());
    if (!M.allFinite()) return false;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, n, n>> eig(M, Eigen::EigenvaluesOnly);
    const double largest = eig.eigenvalues().cwiseAbs().maxCoeff();
    return eig.eigenvalues().minCoeff() > 1e-12 * largest;
  }
};

}  // namespace elgen::runtime
