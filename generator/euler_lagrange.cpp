#include "euler_lagrange.hpp"

#include <algorithm>
#include <map>
#include <stdexcept>

#include <Eigen/Dense>
#include <cmath>
#include <sstream>

#include "canonical.hpp"
#include "expression.hpp"
#include "model_error.hpp"

namespace elgen {

GiNaC::ex total_time_derivative(const model& m, const GiNaC::ex& e) {
  // Only the symbols e contains: differentiating by the others builds zeros for nothing.
  GiNaC::ex d = e.has(m.t) ? e.diff(m.t) : GiNaC::ex(0);
  auto add = [&](const GiNaC::realsymbol& x, const GiNaC::ex& rate) {
    if (e.has(x)) d += e.diff(x) * rate;
  };
  for (const auto& c : m.coordinates) add(c.q, c.q_dot), add(c.q_dot, c.q_ddot);
  for (const auto& c : m.controls) add(c.u, c.u_dot), add(c.u_dot, c.u_ddot);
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
  bool changed = false;
  GiNaC::ex operator()(const GiNaC::ex& e) override {
    if (GiNaC::is_a<GiNaC::symbol>(e) || GiNaC::is_a<GiNaC::numeric>(e)) return e;
    if (GiNaC::is_a<GiNaC::power>(e) && GiNaC::is_a<GiNaC::numeric>(e.op(1)) &&
        GiNaC::ex_to<GiNaC::numeric>(e.op(1)).is_pos_integer() && GiNaC::is_a<GiNaC::function>(e.op(0)) &&
        GiNaC::ex_to<GiNaC::function>(e.op(0)).get_name() == "cos") {
      const int n = GiNaC::ex_to<GiNaC::numeric>(e.op(1)).to_int();
      const GiNaC::ex arg = e.op(0).op(0).map(*this);
      changed = true;
      return GiNaC::pow(GiNaC::cos(arg), n % 2) * GiNaC::pow(1 - GiNaC::pow(GiNaC::sin(arg), 2), n / 2);
    }
    return e.map(*this);
  }
};

}  // namespace

GiNaC::ex simplify_trigonometry(const GiNaC::ex& e) {
  const GiNaC::ex expanded = GiNaC::expand(e);
  reduce_cosine_powers reduce;
  const GiNaC::ex reduced = reduce(expanded);
  if (!reduce.changed) return expanded;  // no power of a cosine: nothing to rewrite
  const GiNaC::ex rewritten = GiNaC::expand(reduced);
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

}  // namespace

// num / den with their common monomial and integer content cancelled, each side expanded.
GiNaC::ex cancel_content(const GiNaC::ex& num, const GiNaC::ex& den) {
  if (num.is_zero()) return 0;
  const auto terms = [](const GiNaC::ex& e) {
    std::vector<GiNaC::ex> t;
    if (GiNaC::is_a<GiNaC::add>(e))
      for (std::size_t i = 0; i < e.nops(); ++i) t.push_back(e.op(i));
    else
      t.push_back(e);
    return t;
  };
  const factor_powers a = common_factors(terms(num)), b = common_factors(terms(den));
  GiNaC::ex common = 1;
  for (const auto& [base, power] : a) {
    const auto it = b.find(base);
    if (it != b.end()) common *= GiNaC::pow(base, std::min(power, it->second));
  }
  const GiNaC::numeric content = GiNaC::gcd(num.integer_content(), den.integer_content());
  const GiNaC::ex c = common * content;
  return simplify_trigonometry(GiNaC::expand(num / c)) / simplify_trigonometry(GiNaC::expand(den / c));
}

namespace {

// n/d with numerator and denominator simplified separately.
GiNaC::ex canonical_fraction(const GiNaC::ex& fraction) {
  const GiNaC::ex nd = GiNaC::numer_denom(fraction);
  return simplify_trigonometry(nd.op(0)) / simplify_trigonometry(nd.op(1));
}


}  // namespace

std::optional<std::vector<GiNaC::ex>> solve_symbolic(const GiNaC::matrix& M, const std::vector<GiNaC::ex>& b) {
  const std::size_t n = M.rows();
  if (n > 3) return std::nullopt;
  const GiNaC::ex det = simplify_trigonometry(M.determinant(GiNaC::determinant_algo::laplace));
  if (GiNaC::normal(det).is_zero()) return std::nullopt;  // singular everywhere
  // With entries polynomial in the coordinates' sines and cosines (expanded), det_k / det needs
  // no polynomial gcd (which costs most of a derivation): the monomial and integer content
  // common to numerator and denominator is cancelled, which is what the gcd finds for
  // mechanical systems. Anything else (rational entries) goes through normal().
  const auto polynomial = [](const GiNaC::ex& e) {
    const GiNaC::ex nd = GiNaC::numer_denom(e);
    return nd.op(1).is_equal(1) || GiNaC::is_a<GiNaC::numeric>(nd.op(1));
  };
  bool plain = polynomial(det);
  for (std::size_t i = 0; i < n && plain; ++i) plain = polynomial(b[i]);
  std::vector<GiNaC::ex> x(n);
  for (std::size_t k = 0; k < n; ++k) {
    GiNaC::matrix Mk = M;
    for (std::size_t i = 0; i < n; ++i) Mk(i, k) = b[i];
    const GiNaC::ex num = simplify_trigonometry(Mk.determinant(GiNaC::determinant_algo::laplace));
    x[k] = plain ? cancel_content(num, det) : canonical_fraction(GiNaC::normal(num / det));
  }
  return x;
}

derivation derive(const model& m, const derive_options& options) {
  derivation d;
  const std::size_t n = m.n();
  const GiNaC::exmap still = constant_controls(m);
  const bool bodies = m.form == lagrangian_form::bodies;
  // The expanded L is shown (steps) and differentiated (L given as an expression); point-mass
  // models get their equations from the positions instead.
  d.lagrangian = options.steps || !bodies ? simplify_trigonometry(m.lagrangian) : m.lagrangian;
  const GiNaC::ex& L = d.lagrangian;

  // The Euler-Lagrange residual d/dt dL/dq_dot - dL/dq + dD/dq_dot - Q with the controls' rates
  // kept, and the momenta. For point masses, T = sum m |r_dot|^2 / 2 gives
  //   d/dt dT/dq_dot_k - dT/dq_k = sum m (dr/dq_k) . r_ddot,   dT/dq_dot_k = sum m (dr/dq_k) . r_dot
  // (Lagrange's form of Newton's law), far smaller intermediate expressions than expanding T.
  std::vector<GiNaC::ex> residual_moving(n), momenta(n);
  std::vector<GiNaC::ex> ddt_p(n), dL_dq(n);  // the steps, when L itself is differentiated
  if (bodies) {
    const GiNaC::ex rest = -m.potential;  // L = T + rest
    for (std::size_t k = 0; k < n; ++k) {
      const auto& c = m.coordinates[k];
      residual_moving[k] = total_time_derivative(m, rest.diff(c.q_dot)) - rest.diff(c.q);
      momenta[k] = rest.diff(c.q_dot);
    }
    for (const auto& b : m.bodies) {
      std::vector<GiNaC::ex> velocity, acceleration;
      for (const auto& x : b.position) {
        velocity.push_back(total_time_derivative(m, x));
        acceleration.push_back(total_time_derivative(m, velocity.back()));
      }
      for (std::size_t k = 0; k < n; ++k) {
        GiNaC::ex along_a = 0, along_v = 0;
        for (std::size_t i = 0; i < b.position.size(); ++i) {
          const GiNaC::ex J = b.position[i].diff(m.coordinates[k].q);
          if (J.is_zero()) continue;
          along_a += J * acceleration[i];
          along_v += J * velocity[i];
        }
        residual_moving[k] += b.mass * along_a;
        momenta[k] += b.mass * along_v;
      }
    }
  } else {
    for (std::size_t k = 0; k < n; ++k) {
      const auto& c = m.coordinates[k];
      momenta[k] = L.diff(c.q_dot);
      ddt_p[k] = total_time_derivative(m, momenta[k]);
      dL_dq[k] = L.diff(c.q);
      residual_moving[k] = ddt_p[k] - dL_dq[k];
    }
  }
  for (std::size_t k = 0; k < n; ++k) {
    const auto& c = m.coordinates[k];
    residual_moving[k] += m.dissipation.diff(c.q_dot) - m.generalized_forces[k];
    d.residual.push_back(simplify_trigonometry(residual_moving[k].subs(still)));
    d.momenta.push_back(simplify_trigonometry(momenta[k].subs(still)));
  }
  // The steps, for display: every one expanded and rewritten, so that polynomials in sin and cos
  // print the same way in every process, whatever grouping the chain rule left.
  if (options.steps)
    for (std::size_t k = 0; k < n; ++k) {
      const auto& c = m.coordinates[k];
      if (bodies) {  // the residual came from the positions: the steps of L are extra work
        ddt_p[k] = total_time_derivative(m, L.diff(c.q_dot));
        dL_dq[k] = L.diff(c.q);
      }
      d.dL_dqdot.push_back(d.momenta[k]);
      d.ddt_dL_dqdot.push_back(simplify_trigonometry(ddt_p[k].subs(still)));
      d.dL_dq.push_back(simplify_trigonometry(dL_dq[k].subs(still)));
      d.dD_dqdot.push_back(simplify_trigonometry(m.dissipation.diff(c.q_dot).subs(still)));
    }
  // M_kj is the coefficient of q_ddot_j in residual k (the residual is linear in q_ddot), and
  // f = M q_ddot - residual is the residual at q_ddot = 0 with its sign changed: exact.
  // One pass over the terms of each (expanded) residual sorts them by the q_ddot they contain.
  std::map<GiNaC::ex, std::size_t, GiNaC::ex_is_less> acceleration_index;
  for (std::size_t j = 0; j < n; ++j) acceleration_index[m.coordinates[j].q_ddot] = j;
  auto acceleration_of = [&](const GiNaC::ex& term) -> long {
    if (GiNaC::is_a<GiNaC::symbol>(term)) {
      const auto it = acceleration_index.find(term);
      return it == acceleration_index.end() ? -1 : static_cast<long>(it->second);
    }
    if (GiNaC::is_a<GiNaC::mul>(term))
      for (std::size_t i = 0; i < term.nops(); ++i) {
        const auto it = acceleration_index.find(term.op(i));
        if (it != acceleration_index.end()) return static_cast<long>(it->second);
      }
    return -1;
  };
  GiNaC::exmap no_acceleration;
  for (const auto& c : m.coordinates) no_acceleration[c.q_ddot] = 0;
  d.mass_matrix = GiNaC::matrix(n, n);
  for (std::size_t k = 0; k < n; ++k) {
    const GiNaC::ex& r = d.residual[k];
    const bool linear_terms = GiNaC::is_a<GiNaC::add>(r);
    std::vector<GiNaC::exvector> row(n);
    GiNaC::exvector rest;
    for (std::size_t i = 0; i < (linear_terms ? r.nops() : 1); ++i) {
      const GiNaC::ex term = linear_terms ? r.op(i) : r;
      const long j = acceleration_of(term);
      if (j < 0) {
        rest.push_back(term);
      } else {
        const GiNaC::ex& a = m.coordinates[static_cast<std::size_t>(j)].q_ddot;
        row[static_cast<std::size_t>(j)].push_back(term / a);
      }
    }
    for (std::size_t j = 0; j < n; ++j) d.mass_matrix(k, j) = simplify_trigonometry(GiNaC::add(row[j]));
    const GiNaC::ex f = -GiNaC::add(rest);
    // Terms not linear in a single q_ddot (never for an Euler-Lagrange residual) would break the
    // split; check it.
    for (const auto& c : m.coordinates)
      if (f.has(c.q_ddot)) throw std::logic_error("residual not linear in q_ddot");
    d.forcing.push_back(simplify_trigonometry(f));
  }
  // With moving controls (finite-time moves) the u_dot and u_ddot terms stay.
  for (std::size_t k = 0; k < n; ++k)
    d.forcing_moving.push_back(m.controls.empty() ? d.forcing[k]
                                                  : simplify_trigonometry(-residual_moving[k].subs(no_acceleration)));

  GiNaC::ex E = -m.lagrangian;
  for (std::size_t k = 0; k < n; ++k) E += m.coordinates[k].q_dot * momenta[k];
  d.energy = simplify_trigonometry(E.subs(still));

  // Cyclic: dL/dq_k vanishes identically (and no force or dissipation acts on q_k). A value at
  // an arbitrary point that is not zero settles "not cyclic" without expanding dL/dq_k.
  const GiNaC::exmap probe = [&] {
    GiNaC::exmap at;
    int i = 0;
    auto next = [&] { return GiNaC::numeric(37 + 11 * (i++), 97); };
    for (const auto& p : m.parameters) at[p.symbol] = next();
    for (const auto& c : m.coordinates) at[c.q] = next(), at[c.q_dot] = next();
    for (const auto& c : m.controls) at[c.u] = next(), at[c.u_dot] = 0, at[c.u_ddot] = 0;
    at[m.t] = next();
    return at;
  }();
  for (std::size_t k = 0; k < n; ++k) {
    const auto& c = m.coordinates[k];
    if (!m.generalized_forces[k].is_zero() || !m.dissipation.diff(c.q_dot).is_zero()) continue;
    // L independent of q_k leaves every residual independent of it: one that is not settles it.
    if (std::any_of(d.residual.begin(), d.residual.end(), [&](const GiNaC::ex& r) { return r.has(c.q); })) continue;
    const GiNaC::ex dLdq = m.lagrangian.diff(c.q).subs(still);
    const GiNaC::ex value = GiNaC::evalf(dLdq.subs(probe));
    if (GiNaC::is_a<GiNaC::numeric>(value) && !value.is_zero()) continue;
    if (GiNaC::normal(simplify_trigonometry(dLdq)).is_zero()) d.cyclic.push_back(k);
  }

  std::size_t input_size = 0;
  for (std::size_t k = 0; k < n; ++k) {
    input_size += expression_size(d.forcing[k]);
    for (std::size_t j = 0; j < n; ++j) input_size += expression_size(d.mass_matrix(k, j));
  }
  if (n <= options.max_closed_form_coordinates && input_size <= options.max_closed_form_input_size) {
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
