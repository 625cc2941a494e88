#include "linearization.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>

#include "expression.hpp"
#include "model_reader.hpp"
#include "polynomial.hpp"
#include "printer.hpp"

namespace elgen {
namespace {

GiNaC::ex simplified(const GiNaC::ex& e) { return simplify_trigonometry(GiNaC::normal(e)); }

// The point: each coordinate at its --linearize value or its initial value, velocities 0, each
// control at its value or its default (and at rest); the list `about` says which, in file order.
GiNaC::exmap point_of(const model& m, const std::vector<std::string>& given,
                      std::vector<std::pair<std::string, GiNaC::ex>>& about) {
  std::map<std::string, GiNaC::ex> named;
  for (const std::string& item : given) {
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos) throw linearization_error("--linearize " + item + ": write NAME=VALUE");
    const std::string name = item.substr(0, eq);
    bool known = false;
    for (const auto& c : m.coordinates) known = known || c.name == name;
    for (const auto& c : m.controls) known = known || c.name == name;
    if (!known) throw linearization_error("--linearize " + item + ": '" + name + "' is not a coordinate or a control");
    GiNaC::symtab parameters;
    for (const auto& p : m.parameters) parameters[p.name] = p.symbol;
    try {
      named[name] = parse_expression(item.substr(eq + 1), parameters);
    } catch (const std::exception& e) {
      throw linearization_error("--linearize " + item + ": " + e.what() +
                                " (a value is an expression of the parameters)");
    }
  }
  GiNaC::exmap at;
  for (const auto& c : m.coordinates) {
    const auto it = named.find(c.name);
    const GiNaC::ex value = it != named.end() ? it->second : GiNaC::ex(GiNaC::numeric(c.initial));
    about.emplace_back(c.name, value);
    at[c.q] = value;
    at[c.q_dot] = 0;
  }
  for (const auto& c : m.controls) {
    const auto it = named.find(c.name);
    at[c.u] = it != named.end() ? it->second : GiNaC::ex(GiNaC::numeric(c.initial));
    if (it != named.end()) about.emplace_back(c.name, it->second);
    at[c.u_dot] = 0;
    at[c.u_ddot] = 0;
  }
  return at;
}

double value_at_defaults(const model& m, const GiNaC::ex& e) {
  const std::optional<double> v = reading::at_defaults(m, e);
  if (!v) throw linearization_error("the linearization does not evaluate to a number at the defaults: " + to_text(e));
  return *v;
}

// Refuses a point where a force is left: f(q0, 0) must vanish (exactly, or at the defaults).
void require_equilibrium(const model& m, const derivation& d, const GiNaC::exmap& at) {
  for (std::size_t k = 0; k < m.n(); ++k) {
    const GiNaC::ex f = simplified(d.forcing[k].subs(at));
    if (f.is_zero()) continue;
    if (f.has(m.t))
      throw linearization_error("not an equilibrium: the force on " + m.coordinates[k].name + " there depends on t (" +
                                to_text(f) + "): a driven model has no fixed point to linearize about");
    const double v = value_at_defaults(m, f);
    if (std::abs(v) > 1e-12 * std::max(1.0, std::abs(value_at_defaults(m, d.mass_matrix(k, k).subs(at)))))
      throw linearization_error("not an equilibrium: the force on " + m.coordinates[k].name + " there is " +
                                to_text(f) + " (" + std::to_string(v) + " at the defaults)");
  }
}

bool diagonal(const GiNaC::matrix& a) {
  for (unsigned i = 0; i < a.rows(); ++i)
    for (unsigned j = 0; j < a.cols(); ++j)
      if (i != j && !a(i, j).is_zero()) return false;
  return true;
}

// omega^2 in closed form: K_ii / M_ii where both are diagonal, the roots of det(K - w M) for
// n = 2; none otherwise.
std::vector<GiNaC::ex> closed_form_squares(const small_oscillations& s) {
  const unsigned n = s.mass.rows();
  std::vector<GiNaC::ex> out;
  if (diagonal(s.mass) && diagonal(s.stiffness)) {
    for (unsigned i = 0; i < n; ++i) out.push_back(simplified(s.stiffness(i, i) / s.mass(i, i)));
  } else if (n == 2) {
    const GiNaC::symbol w("w");
    const GiNaC::ex p = GiNaC::expand((s.stiffness(0, 0) - w * s.mass(0, 0)) * (s.stiffness(1, 1) - w * s.mass(1, 1)) -
                                      (s.stiffness(0, 1) - w * s.mass(0, 1)) * (s.stiffness(1, 0) - w * s.mass(1, 0)));
    const GiNaC::ex a = p.coeff(w, 2), b = p.coeff(w, 1), c = p.coeff(w, 0);
    if (a.is_zero()) return {};
    const GiNaC::ex root = GiNaC::sqrt(simplified(b * b - 4 * a * c));
    out.push_back(simplified((-b - root) / (2 * a)));
    out.push_back(simplified((-b + root) / (2 * a)));
  }
  return out;
}

// The modes at the defaults (K v = omega^2 M v), with closed forms matched to them by value.
void normal_modes(const model& m, small_oscillations& s) {
  const Eigen::Index n = static_cast<Eigen::Index>(m.n());
  Eigen::MatrixXd M(n, n), K(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) {
      M(i, j) = value_at_defaults(m, s.mass(static_cast<unsigned>(i), static_cast<unsigned>(j)));
      K(i, j) = value_at_defaults(m, s.stiffness(static_cast<unsigned>(i), static_cast<unsigned>(j)));
    }
  if ((K - K.transpose()).cwiseAbs().maxCoeff() > 1e-12 * std::max(1.0, K.cwiseAbs().maxCoeff()))
    throw linearization_error(
        "the stiffness K0 is not symmetric (forces that no potential gives): elgen gives "
        "normal modes of a symmetric K0 only");
  const Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> solver(K, M);
  if (solver.info() != Eigen::Success)
    throw linearization_error("the mass matrix is not positive definite at the point (no normal modes)");
  std::vector<GiNaC::ex> squares = closed_form_squares(s);
  for (Eigen::Index k = 0; k < n; ++k) {
    normal_mode mode;
    mode.omega_squared = solver.eigenvalues()(k);
    const Eigen::VectorXd v = solver.eigenvectors().col(k);
    Eigen::Index largest = 0;
    v.cwiseAbs().maxCoeff(&largest);
    for (Eigen::Index i = 0; i < n; ++i) mode.shape.push_back(v(i) / v(largest));
    const double scale = std::max(1.0, std::abs(mode.omega_squared));
    for (auto it = squares.begin(); it != squares.end(); ++it) {
      double w2 = 0;
      try {
        w2 = value_at_defaults(m, *it);
      } catch (const linearization_error&) {
        continue;
      }
      if (std::abs(w2 - mode.omega_squared) > 1e-9 * scale) continue;
      mode.omega = simplified(GiNaC::sqrt(*it));
      mode.omega_squared_expression = *it;
      squares.erase(it);
      break;
    }
    s.modes.push_back(mode);
  }
}

}  // namespace

small_oscillations linearize(const model& m, const derivation& d, const std::vector<std::string>& about) {
  small_oscillations s;
  const GiNaC::exmap at = point_of(m, about, s.about);
  require_equilibrium(m, d, at);
  const unsigned n = static_cast<unsigned>(m.n());
  s.mass = GiNaC::matrix(n, n);
  s.damping = GiNaC::matrix(n, n);
  s.stiffness = GiNaC::matrix(n, n);
  for (unsigned i = 0; i < n; ++i)
    for (unsigned j = 0; j < n; ++j) {
      const coordinate& c = m.coordinates[j];
      s.mass(i, j) = simplified(d.mass_matrix(i, j).subs(at));
      s.damping(i, j) = simplified(-d.forcing[i].diff(c.q_dot).subs(at));
      s.stiffness(i, j) = simplified(-d.forcing[i].diff(c.q).subs(at));
      s.damped = s.damped || !s.damping(i, j).is_zero();
    }
  normal_modes(m, s);
  return s;
}

}  // namespace elgen
