#include "equation_match.hpp"

#include <map>

#include "trig_forms.hpp"

namespace elgen {
namespace {

GiNaC::exmap constant_controls(const model& m) {
  GiNaC::exmap s;
  for (const auto& c : m.controls) s[c.u_dot] = 0, s[c.u_ddot] = 0;
  return s;
}

// A term split into its parameter part (numbers, parameters) and its state part.
std::pair<GiNaC::ex, GiNaC::ex> split_term(const model& m, const GiNaC::ex& t) {
  GiNaC::ex coefficient = 1, state = 1;
  if (GiNaC::is_a<GiNaC::mul>(t)) {
    for (std::size_t i = 0; i < t.nops(); ++i) (depends_on_state(m, t.op(i)) ? state : coefficient) *= t.op(i);
  } else {
    (depends_on_state(m, t) ? state : coefficient) = t;
  }
  return {coefficient, state};
}

using term_map = std::map<GiNaC::ex, GiNaC::ex, GiNaC::ex_is_less>;

term_map terms_by_state(const model& m, const GiNaC::ex& canonical) {
  term_map out;
  const GiNaC::ex x = GiNaC::expand(canonical);
  auto put = [&](const GiNaC::ex& t) {
    const auto [c, s] = split_term(m, t);
    out[s] += c;
  };
  if (GiNaC::is_a<GiNaC::add>(x))
    for (std::size_t i = 0; i < x.nops(); ++i) put(x.op(i));
  else if (!x.is_zero())
    put(x);
  return out;
}

// The factor c for which hand - c * derived has the fewest terms: the ratio of coefficients most
// state monomials share (ties: the one of the acceleration q_ddot).
GiNaC::ex best_factor(const model& m, std::size_t q, const GiNaC::ex& hand, const GiNaC::ex& derived) {
  const term_map h = terms_by_state(m, hand), e = terms_by_state(m, derived);
  std::vector<std::pair<GiNaC::ex, int>> votes;
  GiNaC::ex preferred;
  for (const auto& [state, coefficient] : h) {
    const auto it = e.find(state);
    if (it == e.end() || it->second.is_zero()) continue;
    const GiNaC::ex ratio = GiNaC::normal(coefficient / it->second);
    if (ratio.is_zero()) continue;
    if (state.is_equal(m.coordinates[q].q_ddot)) preferred = ratio;
    bool counted = false;
    for (auto& [candidate, count] : votes)
      if (GiNaC::normal(candidate - ratio).is_zero()) ++count, counted = true;
    if (!counted) votes.emplace_back(ratio, 1);
  }
  if (votes.empty()) return 1;
  GiNaC::ex best = votes[0].first;
  int most = 0;
  for (const auto& [candidate, count] : votes) {
    const bool is_preferred = !preferred.is_zero() && GiNaC::normal(candidate - preferred).is_zero();
    if (count > most || (count == most && is_preferred)) best = candidate, most = count;
  }
  return best;
}

}  // namespace

bool depends_on_state(const model& m, const GiNaC::ex& e) {
  if (e.has(m.t)) return true;
  for (const auto& c : m.coordinates)
    if (e.has(c.q) || e.has(c.q_dot) || e.has(c.q_ddot)) return true;
  for (const auto& c : m.controls)
    if (e.has(c.u) || e.has(c.u_dot) || e.has(c.u_ddot)) return true;
  return false;
}

GiNaC::ex euler_lagrange_residual(const model& m, const derivation& d, std::size_t j) {
  GiNaC::ex r = -d.forcing[j];
  for (std::size_t k = 0; k < m.n(); ++k) r += d.mass_matrix(j, k) * m.coordinates[k].q_ddot;
  return r;
}

equation_match match_equation(const model& m, const derivation& d, std::size_t q, const GiNaC::ex& hand) {
  equation_match out;
  const std::size_t n = m.n();
  const GiNaC::ex H = expand_angles(hand.subs(constant_controls(m)));
  const GiNaC::ex nd = GiNaC::numer_denom(GiNaC::normal(H));
  const GiNaC::ex N = GiNaC::expand(nd.op(0)), D = nd.op(1);
  // Linear in the accelerations, with a denominator free of them.
  for (std::size_t j = 0; j < n; ++j) {
    const GiNaC::ex& a = m.coordinates[j].q_ddot;
    if (D.has(a) || N.degree(a) > 1) {
      out.result = equation_match::kind::not_linear;
      return out;
    }
    for (std::size_t k = j + 1; k < n; ++k)
      if (!N.coeff(a, 1).coeff(m.coordinates[k].q_ddot, 1).is_zero()) {
        out.result = equation_match::kind::not_linear;
        return out;
      }
  }
  std::vector<GiNaC::ex> a(n);
  GiNaC::exmap no_accelerations;
  bool any = false;
  for (std::size_t j = 0; j < n; ++j) {
    a[j] = N.coeff(m.coordinates[j].q_ddot, 1) / D;
    no_accelerations[m.coordinates[j].q_ddot] = 0;
    any = any || !vanishes_identically(a[j]);
  }
  const GiNaC::ex b = N.subs(no_accelerations) / D;
  if (!any) {
    out.result = vanishes_identically(N) ? equation_match::kind::vacuous : equation_match::kind::no_acceleration;
    return out;
  }
  const auto c = solve_symbolic(d.mass_matrix, a);
  if (!c) return out;  // undecided: left to the numerical decision
  GiNaC::ex rest = b;
  for (std::size_t j = 0; j < n; ++j) rest += (*c)[j] * d.forcing[j];
  if (vanishes_identically(rest)) {
    out.factors.resize(n);
    std::size_t nonzero = 0;
    bool only_q = true;
    for (std::size_t j = 0; j < n; ++j) {
      out.factors[j] = vanishes_identically((*c)[j]) ? GiNaC::ex(0) : GiNaC::normal((*c)[j]);
      if (!out.factors[j].is_zero()) {
        ++nonzero;
        only_q = only_q && j == q;
      }
    }
    if (nonzero == 1 && only_q) {
      // a = M c with c = c_q e_q: c_q = a_q / M_qq, usually the simpler form of the same factor.
      if (!vanishes_identically(d.mass_matrix(q, q)))
        out.factors[q] = combine_angles(trig_canonical(GiNaC::normal(a[q] / d.mass_matrix(q, q))));
      out.result = equation_match::kind::proportional;
      out.constant_factor = !depends_on_state(m, trig_canonical(out.factors[q]));
    } else {
      out.result = equation_match::kind::combination;
    }
    return out;
  }
  out.result = equation_match::kind::differs;
  const GiNaC::ex R = euler_lagrange_residual(m, d, q);
  const GiNaC::ex hand_canonical = trig_canonical(H), derived_canonical = trig_canonical(R);
  out.factor = best_factor(m, q, hand_canonical, derived_canonical);
  out.difference = combine_angles(trig_canonical(hand_canonical - out.factor * derived_canonical));
  return out;
}

}  // namespace elgen
