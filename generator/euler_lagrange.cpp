#include "euler_lagrange.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <sstream>

#include "canonical.hpp"
#include "expression.hpp"
#include "model_error.hpp"

namespace elgen {

GiNaC::ex total_time_derivative(const model& m, const GiNaC::ex& e) {
  GiNaC::ex d = e.diff(m.t);
  for (const auto& c : m.coordinates) d += e.diff(c.q) * c.q_dot + e.diff(c.q_dot) * c.q_ddot;
  for (const auto& c : m.controls) d += e.diff(c.u) * c.u_dot + e.diff(c.u_dot) * c.u_ddot;
  return d;
}

std::size_t expression_size(const GiNaC::ex& e) {
  // Numbers do not count, so that a size does not depend on the sign GiNaC gives a sum.
  if (GiNaC::is_a<GiNaC::numeric>(e)) return 0;
  std::size_t n = 1;
  for (std::size_t i = 0; i < e.nops(); ++i) n += expression_size(e.op(i));
  return n;
}

GiNaC::exmap initial_point(const model& m) {
  GiNaC::exmap point;
  for (const auto& p : m.parameters) point[p.symbol] = GiNaC::numeric(p.value);
  for (const auto& c : m.coordinates) {
    point[c.q] = GiNaC::numeric(c.initial);
    point[c.q_dot] = GiNaC::numeric(c.velocity);
  }
  for (const auto& c : m.controls) {
    point[c.u] = GiNaC::numeric(c.initial);
    point[c.u_dot] = 0;
  }
  point[m.t] = 0;
  return point;
}

namespace {

// cos(x)^n -> cos(x)^(n mod 2) (1 − sin(x)^2)^(n div 2), everywhere: after expansion the result
// is the unique polynomial in sin and cos with cos of degree at most one.
struct reduce_cosine_powers : GiNaC::map_function {
  GiNaC::ex operator()(const GiNaC::ex& e) override {
    if (GiNaC::is_a<GiNaC::power>(e) && GiNaC::is_a<GiNaC::numeric>(e.op(1)) &&
        GiNaC::ex_to<GiNaC::numeric>(e.op(1)).is_pos_integer() && GiNaC::is_a<GiNaC::function>(e.op(0)) &&
        GiNaC::ex_to<GiNaC::function>(e.op(0)).get_name() == "cos") {
      const int n = GiNaC::ex_to<GiNaC::numeric>(e.op(1)).to_int();
      const GiNaC::ex arg = e.op(0).op(0).map(*this);
      return GiNaC::pow(GiNaC::cos(arg), n % 2) * GiNaC::pow(1 - GiNaC::pow(GiNaC::sin(arg), 2), n / 2);
    }
    return e.map(*this);
  }
};

}  // namespace

GiNaC::ex simplify_trigonometry(const GiNaC::ex& e) {
  const GiNaC::ex expanded = GiNaC::expand(e);
  reduce_cosine_powers reduce;
  const GiNaC::ex rewritten = GiNaC::expand(reduce(expanded));
  return expression_size(rewritten) <= expression_size(expanded) ? rewritten : expanded;
}

namespace {

// Controls are constant between events: their velocities and accelerations vanish.
GiNaC::exmap constant_controls(const model& m) {
  GiNaC::exmap s;
  for (const auto& c : m.controls) {
    s[c.u_dot] = 0;
    s[c.u_ddot] = 0;
  }
  return s;
}

// n/d with numerator and denominator simplified separately.
GiNaC::ex canonical_fraction(const GiNaC::ex& fraction) {
  const GiNaC::ex nd = GiNaC::numer_denom(fraction);
  return simplify_trigonometry(nd.op(0)) / simplify_trigonometry(nd.op(1));
}


}  // namespace

std::optional<std::vector<GiNaC::ex>> solve_symbolic(const GiNaC::matrix& M, const std::vector<GiNaC::ex>& b) {
  const std::size_t n = M.rows();
  if (n > 3) return std::nullopt;
  const GiNaC::ex det = M.determinant(GiNaC::determinant_algo::laplace);
  if (GiNaC::normal(det).is_zero()) return std::nullopt;  // singular everywhere
  std::vector<GiNaC::ex> x(n);
  for (std::size_t k = 0; k < n; ++k) {
    GiNaC::matrix Mk = M;
    for (std::size_t i = 0; i < n; ++i) Mk(i, k) = b[i];
    x[k] = canonical_fraction(GiNaC::normal(Mk.determinant(GiNaC::determinant_algo::laplace) / det));
  }
  return x;
}

derivation derive(const model& m, const derive_options& options) {
  derivation d;
  const std::size_t n = m.n();
  const GiNaC::exmap still = constant_controls(m);
  d.lagrangian = simplify_trigonometry(m.lagrangian);
  const GiNaC::ex& L = d.lagrangian;

  d.mass_matrix = GiNaC::matrix(n, n);
  for (std::size_t k = 0; k < n; ++k) {
    const auto& c = m.coordinates[k];
    const GiNaC::ex p = L.diff(c.q_dot);
    // Every step expanded and rewritten: polynomials in sin and cos print the same way in
    // every process, whatever grouping the chain rule left.
    d.dL_dqdot.push_back(simplify_trigonometry(p.subs(still)));
    d.ddt_dL_dqdot.push_back(simplify_trigonometry(total_time_derivative(m, p).subs(still)));
    d.dL_dq.push_back(simplify_trigonometry(L.diff(c.q).subs(still)));
    d.dD_dqdot.push_back(simplify_trigonometry(m.dissipation.diff(c.q_dot).subs(still)));
    d.residual.push_back(simplify_trigonometry(d.ddt_dL_dqdot[k] - d.dL_dq[k] + d.dD_dqdot[k] -
                                               m.generalized_forces[k].subs(still)));
    d.momenta.push_back(d.dL_dqdot[k]);
    for (std::size_t j = 0; j < n; ++j)
      d.mass_matrix(k, j) = p.diff(m.coordinates[j].q_dot).subs(still);
  }
  // f = M q̈ − residual; the residual is linear in q̈ with coefficients M, so f is the residual
  // at q̈ = 0 with its sign changed. The subtraction below is exact.
  GiNaC::exmap no_acceleration;
  for (const auto& c : m.coordinates) no_acceleration[c.q_ddot] = 0;
  for (std::size_t k = 0; k < n; ++k)
    d.forcing.push_back(simplify_trigonometry(-d.residual[k].subs(no_acceleration)));
  // With moving controls (finite-time moves) the u_dot and u_ddot terms stay.
  for (std::size_t k = 0; k < n; ++k) {
    const auto& c = m.coordinates[k];
    const GiNaC::ex p = L.diff(c.q_dot);
    const GiNaC::ex residual = total_time_derivative(m, p) - L.diff(c.q) + m.dissipation.diff(c.q_dot) -
                               m.generalized_forces[k];
    d.forcing_moving.push_back(m.controls.empty() ? d.forcing[k]
                                                  : simplify_trigonometry(-residual.subs(no_acceleration)));
  }
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t j = 0; j < n; ++j) d.mass_matrix(k, j) = simplify_trigonometry(d.mass_matrix(k, j));

  GiNaC::ex E = -L;
  for (std::size_t k = 0; k < n; ++k) E += m.coordinates[k].q_dot * L.diff(m.coordinates[k].q_dot);
  d.energy = simplify_trigonometry(E.subs(still));

  for (std::size_t k = 0; k < n; ++k) {
    if (d.dL_dq[k].is_zero() && m.generalized_forces[k].is_zero() && d.dD_dqdot[k].is_zero())
      d.cyclic.push_back(k);
  }

  if (n <= options.max_closed_form_coordinates) {
    std::vector<GiNaC::ex> acc;
    try {
      if (auto x = solve_symbolic(d.mass_matrix, d.forcing)) acc = std::move(*x);
    } catch (const std::exception&) {
      acc.clear();  // e.g. a division by zero: no closed form, the runtime solves
    }
    std::size_t size_mf = 0, size_acc = 0;
    for (std::size_t k = 0; k < n; ++k) {
      size_mf += expression_size(d.forcing[k]);
      for (std::size_t j = 0; j < n; ++j) size_mf += expression_size(d.mass_matrix(k, j));
      if (k < acc.size()) size_acc += expression_size(acc[k]);
    }
    if (acc.size() == n && static_cast<double>(size_acc) <= options.acceleration_size_factor * static_cast<double>(size_mf))
      d.accelerations = std::move(acc);
  }
  return d;
}

void check_mass_matrix(const model& m, const derivation& d) {
  const std::size_t n = m.n();
  const GiNaC::exmap point = initial_point(m);
  Eigen::MatrixXd M(n, n);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) {
      try {
        M(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) =
            to_double(d.mass_matrix(i, j).subs(point));
      } catch (const std::exception&) {
        M(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = std::nan("");
      }
    }
  const int line = m.lagrangian_line > 0 ? m.lagrangian_line
                   : m.bodies.empty()    ? 1
                                         : m.bodies.front().line;
  for (std::size_t i = 0; i < n; ++i) {
    bool zero_row = true;
    for (std::size_t j = 0; j < n; ++j) zero_row = zero_row && M(i, j) == 0.0;
    if (zero_row)
      throw model_error(m.file, line, "mass matrix",
                        "singular at the initial state: coordinate '" + m.coordinates[i].name +
                            "' has no kinetic energy (row " + std::to_string(i + 1) +
                            " of M is zero)");
  }
  if (!M.allFinite())
    throw model_error(m.file, line, "mass matrix",
                      "is not finite at the initial state with the default parameters");
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(M);
  const double largest = eig.eigenvalues().cwiseAbs().maxCoeff();
  const double smallest = eig.eigenvalues().minCoeff();
  if (smallest <= 1e-12 * largest) {
    std::ostringstream s;
    s << "singular at the initial state (smallest eigenvalue " << smallest << ", largest "
      << largest << "): the kinetic energy must be positive definite in the velocities";
    throw model_error(m.file, line, "mass matrix", s.str());
  }
}

}  // namespace elgen
