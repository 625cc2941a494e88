#include "constraints.hpp"

#include "polynomial.hpp"

namespace elgen {
namespace {

// The relaxed model's Lagrangian: each body's velocity gains dx/dr r_dot.
GiNaC::ex relaxed_lagrangian(const model& m, const GiNaC::ex& relaxed, const GiNaC::ex& r_dot) {
  GiNaC::ex T = 0;
  for (const body& b : m.bodies) {
    GiNaC::ex speed2 = 0;
    for (const GiNaC::ex& x : b.position) {
      const GiNaC::ex v = total_time_derivative(m, x) + x.diff(GiNaC::ex_to<GiNaC::symbol>(relaxed)) * r_dot;
      speed2 += v * v;
    }
    T += b.mass * speed2 / 2;
  }
  return T - m.potential;
}

}  // namespace

std::optional<GiNaC::ex> constraint_force(const model& m, const derivation& d, const GiNaC::ex& relaxed) {
  if (m.form != lagrangian_form::bodies || !GiNaC::is_a<GiNaC::symbol>(relaxed)) return std::nullopt;
  const GiNaC::symbol& r = GiNaC::ex_to<GiNaC::symbol>(relaxed);
  const GiNaC::realsymbol r_dot("r_dot"), r_ddot("r_ddot");
  const GiNaC::ex L = relaxed_lagrangian(m, relaxed, r_dot);
  const GiNaC::ex p_r = L.diff(r_dot);
  const GiNaC::ex ddt_p_r = total_time_derivative(m, p_r) + p_r.diff(r) * r_dot + p_r.diff(r_dot) * r_ddot;
  GiNaC::exmap held{{r_dot, 0}, {r_ddot, 0}};
  for (const auto& c : m.controls) held[c.u_dot] = 0, held[c.u_ddot] = 0;
  GiNaC::ex force = -(ddt_p_r - L.diff(r)).subs(held);
  if (d.accelerations) {
    GiNaC::exmap motion;
    for (std::size_t k = 0; k < m.n(); ++k) motion[m.coordinates[k].q_ddot] = (*d.accelerations)[k];
    force = force.subs(motion);
  }
  return simplify_trigonometry(GiNaC::normal(force));
}

}  // namespace elgen
