#include "euler_lagrange.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <sstream>
#include <stdexcept>

#include "canonical.hpp"
#include "expression.hpp"
#include "model_error.hpp"
#include "polynomial.hpp"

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
    if (is_kind<GiNaC::add>(e))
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

// Cramer's rule through GiNaC, for entries that are not polynomials (negative powers): each
// x_k = det_k / det through normal() unless the determinants turn out polynomial after all.
std::optional<std::vector<GiNaC::ex>> solve_rational(const GiNaC::matrix& M, const std::vector<GiNaC::ex>& b) {
  const std::size_t n = M.rows();
  const GiNaC::ex det = simplify_trigonometry(M.determinant(GiNaC::determinant_algo::laplace));
  if (GiNaC::normal(det).is_zero()) return std::nullopt;  // singular everywhere
  const auto polynomial = [](const GiNaC::ex& e) {
    const GiNaC::ex nd = GiNaC::numer_denom(e);
    return nd.op(1).is_equal(1) || is_kind<GiNaC::numeric>(nd.op(1));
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

// The integer content of a polynomial as GiNaC::ex::integer_content computes it: the gcd of the
// coefficients' numerators over the lcm of their denominators.
GiNaC::numeric integer_content(const polynomial& p) {
  GiNaC::numeric c = 0, l = 1;
  for (const auto& [mono, coefficient] : p) {
    c = GiNaC::gcd(coefficient.numer(), c);
    l = GiNaC::lcm(coefficient.denom(), l);
  }
  return c / l;
}

// The factors (positive exponents) every monomial of p has, with their least exponents.
monomial common_monomial(const polynomial& p) {
  if (p.empty()) return {};
  monomial common = p.begin()->first;
  for (const auto& [mono, coefficient] : p) {
    common = common_factors(common, mono);
    if (common.empty()) break;
  }
  return common;
}

// p / (c x^common), term by term.
polynomial divide(const polynomial& p, const monomial& common, const GiNaC::numeric& c) {
  polynomial out;
  for (const auto& [mono, coefficient] : p) {
    monomial m;
    std::size_t j = 0;
    for (const auto& f : mono) {
      while (j < common.size() && common[j].first < f.first) ++j;
      const std::int32_t e = j < common.size() && common[j].first == f.first ? f.second - common[j].second : f.second;
      if (e != 0) m.emplace_back(f.first, e);
    }
    out.emplace(std::move(m), coefficient / c);
  }
  return out;
}

bool has_negative_powers(const polynomial& p) {
  for (const auto& [mono, coefficient] : p)
    for (const auto& f : mono)
      if (f.second < 0) return true;
  return false;
}

// The entries of M, row-major.
std::vector<GiNaC::ex> entries_of(const GiNaC::matrix& M) {
  std::vector<GiNaC::ex> out;
  for (unsigned i = 0; i < M.rows(); ++i)
    for (unsigned j = 0; j < M.cols(); ++j) out.push_back(M(i, j));
  return out;
}

// The expressions as polynomials of `ring`; nothing when one has negative powers (rational).
std::optional<std::vector<polynomial>> polynomials_of(polynomial_ring& ring, const std::vector<GiNaC::ex>& es) {
  std::vector<polynomial> out;
  for (const auto& e : es) {
    out.push_back(ring.from_ex(e));
    if (has_negative_powers(out.back())) return std::nullopt;
  }
  return out;
}

// det A (n <= 3, Laplace expansion along the first row) with column k replaced by rhs when
// k < n (Cramer's numerators); A row-major.
polynomial determinant(polynomial_ring& ring, std::size_t n, const std::vector<polynomial>& A,
                       const std::vector<polynomial>& rhs, std::size_t k) {
  const auto at = [&](std::size_t i, std::size_t j) -> const polynomial& { return j == k ? rhs[i] : A[i * n + j]; };
  const auto minor2 = [&](std::size_t r0, std::size_t r1, std::size_t c0, std::size_t c1) {
    polynomial d = ring.multiply(at(r0, c0), at(r1, c1));
    ring.add_to(d, ring.multiply(at(r0, c1), at(r1, c0)), -1);
    return d;
  };
  if (n == 1) return at(0, 0);
  if (n == 2) return minor2(0, 1, 0, 1);
  polynomial d = ring.multiply(at(0, 0), minor2(1, 2, 1, 2));
  ring.add_to(d, ring.multiply(at(0, 1), minor2(1, 2, 0, 2)), -1);
  ring.add_to(d, ring.multiply(at(0, 2), minor2(1, 2, 0, 1)));
  return d;
}

}  // namespace

bool singular_everywhere(const GiNaC::matrix& M) {
  const std::size_t n = M.rows();
  if (n > 3) throw std::invalid_argument("singular_everywhere: n > 3");
  polynomial_ring ring;
  const auto A = polynomials_of(ring, entries_of(M));
  if (!A) return GiNaC::normal(M.determinant(GiNaC::determinant_algo::laplace)).is_zero();
  return ring.vanishes(determinant(ring, n, *A, {}, n));
}

std::optional<std::vector<GiNaC::ex>> solve_symbolic(const GiNaC::matrix& M, const std::vector<GiNaC::ex>& b) {
  const std::size_t n = M.rows();
  if (n > 3) return std::nullopt;
  // With entries polynomial in the coordinates' sines and cosines, det_k / det needs no
  // polynomial gcd (which costs most of a derivation): the monomial and integer content common
  // to numerator and denominator is cancelled, which is what the gcd finds for mechanical
  // systems. All of it on polynomials; anything else (rational entries) goes through GiNaC.
  polynomial_ring ring;
  const auto A_entries = polynomials_of(ring, entries_of(M));
  const auto rhs_entries = polynomials_of(ring, b);
  if (!A_entries || !rhs_entries) return solve_rational(M, b);
  const std::vector<polynomial>& A = *A_entries;
  const std::vector<polynomial>& rhs = *rhs_entries;
  const polynomial det = ring.simplified(determinant(ring, n, A, rhs, n));
  if (ring.vanishes(det)) return std::nullopt;  // singular everywhere
  const monomial det_common = common_monomial(det);
  const GiNaC::numeric det_content = integer_content(det);
  std::vector<GiNaC::ex> x(n);
  for (std::size_t k = 0; k < n; ++k) {
    const polynomial num = ring.simplified(determinant(ring, n, A, rhs, k));
    if (num.empty()) {
      x[k] = 0;
      continue;
    }
    // The common monomial of numerator and denominator, and their integer contents' gcd.
    const monomial common = common_factors(common_monomial(num), det_common);
    const GiNaC::numeric content = GiNaC::gcd(integer_content(num), det_content);
    x[k] = ring.to_ex(ring.simplified(divide(num, common, content))) /
           ring.to_ex(ring.simplified(divide(det, common, content)));
  }
  return x;
}

derivation derive(const model& m, const derive_options& options) {
  derivation d;
  const std::size_t n = m.n();
  const GiNaC::exmap still = constant_controls(m);
  const bool bodies = m.form == lagrangian_form::bodies;
  // Every expression of the derivation is an expanded polynomial in its atoms (sin q, cos q,
  // q_dot, parameters, ...): derivatives by the Leibniz rule on atoms, products by monomials.
  // GiNaC builds only the results.
  polynomial_ring ring;
  std::vector<atom_rule> by_q, by_q_dot;
  for (const auto& c : m.coordinates) {
    const GiNaC::ex q = c.q, q_dot = c.q_dot;
    by_q.emplace_back([q](const GiNaC::ex& a) { return a.diff(GiNaC::ex_to<GiNaC::symbol>(q)); });
    by_q_dot.emplace_back([q_dot](const GiNaC::ex& a) { return a.diff(GiNaC::ex_to<GiNaC::symbol>(q_dot)); });
  }
  atom_rule by_t([&m](const GiNaC::ex& a) { return total_time_derivative(m, a); });
  atom_rule hold_controls([&still](const GiNaC::ex& a) { return still.empty() ? a : a.subs(still); });
  const auto held = [&](const polynomial& p) { return still.empty() ? p : ring.substitute(p, hold_controls); };
  const auto simplified = [&](const polynomial& p) { return ring.to_ex(ring.simplified(p)); };

  // The expanded L is shown (steps) and differentiated (L given as an expression); point-mass
  // models get their equations from the positions instead.
  const polynomial L = ring.from_ex(m.lagrangian);
  d.lagrangian = options.steps || !bodies ? simplified(L) : m.lagrangian;

  // The Euler-Lagrange residual d/dt dL/dq_dot - dL/dq + dD/dq_dot - Q with the controls' rates
  // kept, and the momenta. For point masses, T = sum m |r_dot|^2 / 2 gives
  //   d/dt dT/dq_dot_k - dT/dq_k = sum m (dr/dq_k) . r_ddot,   dT/dq_dot_k = sum m (dr/dq_k) . r_dot
  // (Lagrange's form of Newton's law), far smaller intermediate expressions than expanding T.
  std::vector<polynomial> residual_moving(n), momenta(n);
  std::vector<polynomial> ddt_p(n), dL_dq(n);  // the steps, when L itself is differentiated
  if (bodies) {
    const polynomial rest = ring.from_ex(-m.potential);  // L = T + rest
    for (std::size_t k = 0; k < n; ++k) {
      momenta[k] = ring.derivative(rest, by_q_dot[k]);
      residual_moving[k] = ring.derivative(momenta[k], by_t);
      ring.add_to(residual_moving[k], ring.derivative(rest, by_q[k]), -1);
    }
    for (const auto& b : m.bodies) {
      const polynomial mass = ring.from_ex(b.mass);
      std::vector<polynomial> position, velocity, acceleration;
      for (const auto& x : b.position) {
        position.push_back(ring.from_ex(x));
        velocity.push_back(ring.derivative(position.back(), by_t));
        acceleration.push_back(ring.derivative(velocity.back(), by_t));
      }
      for (std::size_t k = 0; k < n; ++k) {
        polynomial along_a, along_v;
        for (std::size_t i = 0; i < position.size(); ++i) {
          const polynomial J = ring.derivative(position[i], by_q[k]);
          if (J.empty()) continue;
          ring.add_to(along_a, ring.multiply(J, acceleration[i]));
          ring.add_to(along_v, ring.multiply(J, velocity[i]));
        }
        ring.add_to(residual_moving[k], ring.multiply(mass, along_a));
        ring.add_to(momenta[k], ring.multiply(mass, along_v));
      }
    }
  } else {
    for (std::size_t k = 0; k < n; ++k) {
      momenta[k] = ring.derivative(L, by_q_dot[k]);
      ddt_p[k] = ring.derivative(momenta[k], by_t);
      dL_dq[k] = ring.derivative(L, by_q[k]);
      residual_moving[k] = ddt_p[k];
      ring.add_to(residual_moving[k], dL_dq[k], -1);
    }
  }
  const polynomial D = ring.from_ex(m.dissipation);
  std::vector<polynomial> residual(n);
  for (std::size_t k = 0; k < n; ++k) {
    ring.add_to(residual_moving[k], ring.derivative(D, by_q_dot[k]));
    ring.add_to(residual_moving[k], ring.from_ex(m.generalized_forces[k]), -1);
    residual[k] = ring.simplified(held(residual_moving[k]));
    if (options.steps) d.residual.push_back(ring.to_ex(residual[k]));
    d.momenta.push_back(simplified(held(momenta[k])));
  }
  // The steps, for display: every one expanded and rewritten, so that polynomials in sin and cos
  // print the same way in every process, whatever grouping the chain rule left.
  if (options.steps)
    for (std::size_t k = 0; k < n; ++k) {
      if (bodies) {  // the residual came from the positions: the steps of L are extra work
        ddt_p[k] = ring.derivative(ring.derivative(L, by_q_dot[k]), by_t);
        dL_dq[k] = ring.derivative(L, by_q[k]);
      }
      d.dL_dqdot.push_back(d.momenta[k]);
      d.ddt_dL_dqdot.push_back(simplified(held(ddt_p[k])));
      d.dL_dq.push_back(simplified(held(dL_dq[k])));
      d.dD_dqdot.push_back(simplified(held(ring.derivative(D, by_q_dot[k]))));
    }
  // M_kj is the coefficient of q_ddot_j in residual k (the residual is linear in q_ddot), and
  // f = M q_ddot - residual is the residual at q_ddot = 0 with its sign changed: exact.
  // One pass over the monomials of each residual sorts them by the q_ddot they contain.
  std::map<std::uint32_t, std::size_t> acceleration_index;
  for (std::size_t j = 0; j < n; ++j)
    if (const auto a = ring.find(m.coordinates[j].q_ddot)) acceleration_index[*a] = j;
  // The index of the q_ddot in m (n for none); m removed from it.
  auto split = [&](monomial& mono) -> std::size_t {
    std::size_t found = n;
    for (auto it = mono.begin(); it != mono.end(); ++it) {
      const auto a = acceleration_index.find(it->first);
      if (a == acceleration_index.end()) continue;
      if (found != n || it->second != 1) throw std::logic_error("residual not linear in q_ddot");
      found = a->second;
      mono.erase(it);
      break;
    }
    for (const auto& f : mono)
      if (acceleration_index.count(f.first)) throw std::logic_error("residual not linear in q_ddot");
    return found;
  };
  d.mass_matrix = GiNaC::matrix(n, n);
  for (std::size_t k = 0; k < n; ++k) {
    std::vector<polynomial> row(n + 1);
    for (const auto& [mono, c] : residual[k]) {
      monomial rest = mono;
      const std::size_t j = split(rest);
      row[j].emplace(std::move(rest), j == n ? GiNaC::numeric(-c) : c);
    }
    for (std::size_t j = 0; j < n; ++j) d.mass_matrix(k, j) = simplified(row[j]);
    d.forcing.push_back(simplified(row[n]));
  }
  // With moving controls (finite-time moves) the u_dot and u_ddot terms stay.
  for (std::size_t k = 0; k < n; ++k) {
    if (m.controls.empty()) {
      d.forcing_moving.push_back(d.forcing[k]);
      continue;
    }
    polynomial f;
    for (const auto& [mono, c] : residual_moving[k]) {
      monomial rest = mono;
      if (split(rest) == n) f.emplace(mono, -c);
    }
    d.forcing_moving.push_back(simplified(f));
  }

  polynomial E;
  ring.add_to(E, L, -1);
  for (std::size_t k = 0; k < n; ++k) ring.add_to(E, ring.multiply(ring.from_ex(m.coordinates[k].q_dot), momenta[k]));
  d.energy = simplified(held(E));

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
    const auto depends = [&](const polynomial& r) {
      for (const auto& [mono, coefficient] : r)
        for (const auto& f : mono)
          if (ring.atom(f.first).has(c.q)) return true;
      return false;
    };
    if (std::any_of(residual.begin(), residual.end(), depends)) continue;
    const GiNaC::ex dLdq = m.lagrangian.diff(c.q).subs(still);
    const GiNaC::ex value = GiNaC::evalf(dLdq.subs(probe));
    if (is_kind<GiNaC::numeric>(value) && !value.is_zero()) continue;
    if (GiNaC::normal(simplify_trigonometry(dLdq)).is_zero()) d.cyclic.push_back(k);
  }

  std::size_t input_size = 0;
  for (std::size_t k = 0; k < n; ++k) {
    input_size += expression_size(d.forcing[k]);
    for (std::size_t j = 0; j < n; ++j) input_size += expression_size(d.mass_matrix(k, j));
  }
  if (n > options.max_closed_form_coordinates || input_size > options.max_closed_form_input_size) return d;
  // The generated code solves by Cramer's rule on M and f unless det M vanishes identically.
  bool singular = false;
  try {
    singular = singular_everywhere(d.mass_matrix);
  } catch (const std::exception&) {
    singular = true;  // e.g. a division by zero: no closed form, the runtime solves
  }
  d.closed_form_accelerations = !singular;
  // The quotient itself, expanded and simplified, is for display (steps) and checks.
  if (singular || !options.steps) return d;
  std::vector<GiNaC::ex> acc;
  try {
    if (auto x = solve_symbolic(d.mass_matrix, d.forcing)) acc = std::move(*x);
  } catch (const std::exception&) {
    acc.clear();
  }
  std::size_t size_acc = 0;
  for (std::size_t k = 0; k < acc.size(); ++k) size_acc += expression_size(acc[k]);
  if (acc.size() == n &&
      static_cast<double>(size_acc) <= options.acceleration_size_factor * static_cast<double>(input_size))
    d.accelerations = std::move(acc);
  return d;
}

void check_mass_matrix(const model& m, const derivation& d) {
  const std::size_t n = m.n();
  const GiNaC::exmap point = initial_point(m);
  symbol_values values;
  for (const auto& [symbol, value] : point) values[symbol] = to_double(value);
  Eigen::MatrixXd M(n, n);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) {
      double& entry = M(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
      if (const auto v = evaluate(d.mass_matrix(i, j), values)) {
        entry = *v;
        continue;
      }
      try {  // a function the direct evaluation does not know, or not finite there
        entry = to_double(d.mass_matrix(i, j).subs(point));
      } catch (const std::exception&) {
        entry = std::nan("");
      }
    }
  const int line = m.lagrangian_line > 0 ? m.lagrangian_line : m.bodies.empty() ? 1 : m.bodies.front().line;
  for (std::size_t i = 0; i < n; ++i) {
    bool zero_row = true;
    for (std::size_t j = 0; j < n; ++j) zero_row = zero_row && M(i, j) == 0.0;
    if (zero_row)
      throw model_error(m.file, line, "mass matrix",
                        "singular at the initial state: coordinate '" + m.coordinates[i].name +
                            "' has no kinetic energy (row " + std::to_string(i + 1) + " of M is zero)");
  }
  if (!M.allFinite())
    throw model_error(m.file, line, "mass matrix", "is not finite at the initial state with the default parameters");
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(M);
  const double largest = eig.eigenvalues().cwiseAbs().maxCoeff();
  const double smallest = eig.eigenvalues().minCoeff();
  if (smallest <= 1e-12 * largest) {
    std::ostringstream s;
    s << "singular at the initial state (smallest eigenvalue " << smallest << ", largest " << largest
      << "): the kinetic energy must be positive definite in the velocities";
    throw model_error(m.file, line, "mass matrix", s.str());
  }
}

bool depends_on_time_explicitly(const model& m) {
  if (!m.lagrangian.has(m.t)) return false;
  // Decided on dL/dt simplified, not on how L is written: a hoop turned at omega has t in its
  // positions and none in L = 1/2 m R^2 (theta_dot^2 + omega^2 sin(theta)^2) + ...
  const GiNaC::ex dLdt = m.lagrangian.diff(m.t).subs(constant_controls(m));
  return !simplify_trigonometry(GiNaC::normal(GiNaC::expand(dLdt))).is_zero();
}

bool has_explicit_time(const model& m, const derivation& d) {
  const auto has_t = [&](const GiNaC::ex& e) { return e.has(m.t); };
  for (std::size_t i = 0; i < m.n(); ++i) {
    if (has_t(d.forcing_moving[i])) return true;
    for (std::size_t k = 0; k < m.n(); ++k)
      if (has_t(d.mass_matrix(i, k))) return true;
  }
  std::function<bool(const condition&)> condition_has_t = [&](const condition& c) {
    if (c.type == condition::kind::compare) return has_t(c.lhs) || has_t(c.rhs);
    return std::any_of(c.parts.begin(), c.parts.end(), condition_has_t);
  };
  for (const auto& ev : m.events) {
    if (has_t(ev.guard) || (ev.has_impact && has_t(ev.restitution))) return true;
    if (ev.has_move && has_t(ev.move_duration)) return true;
    if (ev.has_condition && condition_has_t(ev.when)) return true;
    for (const auto& r : ev.reset)
      if (has_t(r.second)) return true;
    for (const auto& s : ev.set)
      if (has_t(s.second)) return true;
  }
  return false;
}

std::vector<std::string> energy_changes_because(const model& m) {
  std::vector<std::string> why;
  if (depends_on_time_explicitly(m)) why.push_back("L depends on t explicitly");
  bool forced = false;
  for (const auto& q : m.generalized_forces) forced = forced || !q.is_zero();
  if (forced) why.push_back("generalized forces act");
  if (!m.dissipation.is_zero()) why.push_back("dissipation");
  return why;
}

bool events_change_the_state(const model& m) {
  return std::any_of(m.events.begin(), m.events.end(),
                     [](const event& ev) { return ev.has_impact || !ev.reset.empty() || !ev.set.empty(); });
}

}  // namespace elgen
