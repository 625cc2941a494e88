#pragma once
// The first-order system y' = (q_dot, q_ddot) of a generated model: q_ddot from the generated
// closed form when there is one, else M q_ddot = f solved by an LDL^T factorization on fixed-size
// matrices (no allocation, no virtual call).

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <vector>

#include "elgen/runtime/dense_algebra.hpp"

namespace elgen::runtime {

// Solves with a symmetric positive definite n x n matrix: M = L D L^T without pivoting (stable
// for SPD matrices, and about twice as fast as Eigen's pivoting LDLT for the small fixed sizes of
// mechanical models); a matrix that is not numerically positive definite falls back to the
// pivoting LDLT. A division when n = 1.
template <int n>
class spd_solver {
 public:
  explicit spd_solver(const Eigen::Matrix<double, n, n>& M) : A_(M) {
    if constexpr (n > 1) {
      for (int j = 0; j < n && !pivoting_; ++j) {
        double d = A_(j, j);
        for (int k = 0; k < j; ++k) d -= A_(j, k) * A_(j, k) * A_(k, k);
        if (!(d > 0)) {
          pivoting_ = true;
          break;
        }
        A_(j, j) = d;
        const double inverse = 1.0 / d;
        for (int i = j + 1; i < n; ++i) {
          double s = A_(i, j);
          for (int k = 0; k < j; ++k) s -= A_(i, k) * A_(j, k) * A_(k, k);
          A_(i, j) = s * inverse;
        }
      }
      if (pivoting_) ldlt_.emplace(M);
    }
  }
  Eigen::Matrix<double, n, 1> solve(const Eigen::Matrix<double, n, 1>& b) const {
    if constexpr (n == 1) {
      return b / A_(0, 0);
    } else {
      if (pivoting_) return ldlt_->solve(b);
      Eigen::Matrix<double, n, 1> x = b;
      for (int i = 0; i < n; ++i)
        for (int k = 0; k < i; ++k) x[i] -= A_(i, k) * x[k];
      for (int i = 0; i < n; ++i) x[i] /= A_(i, i);
      for (int i = n - 1; i >= 0; --i)
        for (int k = i + 1; k < n; ++k) x[i] -= A_(k, i) * x[k];
      return x;
    }
  }

 private:
  Eigen::Matrix<double, n, n> A_;  // L below the diagonal, D on it
  std::optional<Eigen::LDLT<Eigen::Matrix<double, n, n>>> ldlt_;  // only when needed
  bool pivoting_ = false;
};

template <class Model>
struct lagrangian_system {
  using model_type = Model;
  static constexpr int n = static_cast<int>(Model::n_coordinates);
  static constexpr int dimension = static_cast<int>(Model::n_state);
  using vector = Eigen::Matrix<double, dimension, 1>;
  using parameters = std::array<double, Model::n_parameters>;
  using controls = std::array<double, Model::n_controls>;

  parameters p = Model::default_parameters;
  controls u = Model::default_controls;

  // A finite-time control move from `from` to `to` over [t0, t0 + duration], along the quintic
  // smoothstep S(s) = 10 s^3 − 15 s^4 + 6 s^5 (zero rate and acceleration at both ends).
  struct control_move {
    bool active = false;
    double t0 = 0, duration = 1;
    controls from{}, to{};
  };
  control_move move;

  // The controls and their first two derivatives at t (constant when no move is active).
  void controls_at(double t, controls& value, controls& rate, controls& acceleration) const {
    if (!move.active) {
      value = u;
      rate.fill(0.0);
      acceleration.fill(0.0);
      return;
    }
    const double s = std::clamp((t - move.t0) / move.duration, 0.0, 1.0);
    const double S = s * s * s * (10 + s * (-15 + 6 * s));
    const double dS = 30 * s * s * (1 - s) * (1 - s) / move.duration;
    const double ddS = 60 * s * (1 - s) * (1 - 2 * s) / (move.duration * move.duration);
    for (std::size_t c = 0; c < Model::n_controls; ++c) {
      const double delta = move.to[c] - move.from[c];
      value[c] = move.from[c] + delta * S;
      rate[c] = delta * dS;
      acceleration[c] = delta * ddS;
    }
  }

  // Persistent contact with a stop (after impacts accumulated): the guard of event `event` is
  // held at zero by a force lambda along its gradient, M q_ddot = f + G^T lambda,
  // G q_ddot + curvature = 0.
  struct contact_state {
    bool active = false;
    std::size_t event = 0;
  };
  contact_state contact;

  // lambda of the contact at (t, y); writes the constrained accelerations when asked.
  double contact_force(double t, const vector& y, Eigen::Matrix<double, n, 1>* q_ddot = nullptr) const {
    Eigen::Matrix<double, n, n> M;
    Eigen::Matrix<double, n, 1> f, G = Eigen::Matrix<double, n, 1>::Zero();
    Model::mass_matrix_and_forcing(t, y.data(), u.data(), p.data(), M.data(), f.data());
    double gamma = 0;
    if constexpr (Model::n_events > 0) {
      Model::guard_gradient(contact.event, t, y.data(), u.data(), p.data(), G.data());
      gamma = Model::guard_curvature(contact.event, t, y.data(), u.data(), p.data());
    }
    const spd_solver<n> solver(M);
    const Eigen::Matrix<double, n, 1> free = solver.solve(f), w = solver.solve(G);
    const double lambda = -(gamma + G.dot(free)) / G.dot(w);
    if (q_ddot) *q_ddot = free + lambda * w;
    return lambda;
  }

  void operator()(double t, const vector& y, vector& dydt) const {
    dydt.template head<n>() = y.template tail<n>();
    if constexpr (Model::n_events > 0) {  // only an impact event can leave the system sticking
      if (contact.active) {
        Eigen::Matrix<double, n, 1> q_ddot;
        contact_force(t, y, &q_ddot);
        dydt.template tail<n>() = q_ddot;
        return;
      }
    }
    if (Model::n_controls > 0 && move.active) {
      controls value{}, rate{}, acceleration{};
      controls_at(t, value, rate, acceleration);
      Eigen::Matrix<double, n, n> M;
      Eigen::Matrix<double, n, 1> f;
      Model::mass_matrix(t, y.data(), value.data(), p.data(), M.data());
      Model::forcing_moving(t, y.data(), value.data(), p.data(), rate.data(), acceleration.data(), f.data());
      dydt.template tail<n>() = spd_solver<n>(M).solve(f);
      return;
    }
    if constexpr (Model::has_accelerations) {
      Model::accelerations(t, y.data(), u.data(), p.data(), dydt.data() + n);
    } else {
      Eigen::Matrix<double, n, n> M;  // symmetric: row- and column-major agree
      Eigen::Matrix<double, n, 1> f;
      Model::mass_matrix_and_forcing(t, y.data(), u.data(), p.data(), M.data(), f.data());
      dydt.template tail<n>() = spd_solver<n>(M).solve(f);
    }
  }

  double energy(double t, const vector& y) const { return Model::energy(t, y.data(), u.data(), p.data()); }

  // True when M(q, t) is numerically positive definite (what the model's motion needs).
  bool mass_matrix_positive_definite(double t, const vector& y) const {
    Eigen::Matrix<double, n, n> M;
    Model::mass_matrix(t, y.data(), u.data(), p.data(), M.data());
    if (!M.allFinite()) return false;
    const std::vector<double> eigenvalues = symmetric_eigenvalues(M.data(), n);  // increasing
    const double largest = std::max(std::abs(eigenvalues.front()), std::abs(eigenvalues.back()));
    return eigenvalues.front() > 1e-12 * largest;
  }
};

}  // namespace elgen::runtime#include "elgen/runtime/dense_algebra.hpp"

