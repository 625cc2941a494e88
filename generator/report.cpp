#include "report.hpp"

#include <cmath>
#include <sstream>

#include "constraints.hpp"
#include "display.hpp"
#include "escape.hpp"
#include "printer.hpp"

namespace elgen {

namespace {

std::string str(const GiNaC::ex& e) { return to_text(e); }

const char* direction_name(crossing c) {
  return c == crossing::rising ? "rising" : c == crossing::falling ? "falling" : "both";
}

// Each [[constraint]]'s derived force (none where the model cannot give it: the reader refuses
// such a model, so this is never empty for one it accepted).
std::vector<std::pair<const constraint*, GiNaC::ex>> constraint_forces(const model& m, const derivation& d) {
  std::vector<std::pair<const constraint*, GiNaC::ex>> out;
  for (const constraint& k : m.constraints)
    if (const auto f = constraint_force(m, d, k.relaxed)) out.emplace_back(&k, *f);
  return out;
}

std::string constraint_kind(const constraint& k) { return k.unilateral ? "unilateral: a rope" : "a rod"; }

// ---- small oscillations (--linearize) ---------------------------------------------------------

// A number in JSON: 17 significant digits (finite: the modes at the defaults are).
std::string json_number(double x) {
  std::ostringstream o;
  o.precision(17);
  o << (std::abs(x) < 1e-300 ? 0.0 : x);
  return o.str();
}

std::string about_text(const small_oscillations& s) {
  std::string out;
  for (const auto& [name, value] : s.about) out += (out.empty() ? "" : ", ") + name + " = " + str(value);
  return out;
}

std::string shape_text(const model& m, const normal_mode& mode) {
  std::ostringstream o;
  o.precision(6);
  for (std::size_t i = 0; i < mode.shape.size(); ++i)
    o << (i ? ", " : "") << m.coordinates[i].name << ": " << (std::abs(mode.shape[i]) < 1e-12 ? 0.0 : mode.shape[i]);
  return o.str();
}

// omega at the defaults, 8 digits (a stable mode's: omega^2 >= 0).
std::string omega_value(const normal_mode& mode) {
  std::ostringstream o;
  o.precision(8);
  o << std::sqrt(mode.omega_squared);
  return o.str();
}

// A number in LaTeX, 8 digits: 1.2 \times 10^{-5} for 1.2e-05.
std::string number_latex_text(double x) {
  std::ostringstream o;
  o.precision(8);
  o << x;
  return latex_number(o.str());
}

}  // namespace

std::string matrix_latex(const model& m, const GiNaC::matrix& a) {
  std::ostringstream o;
  o << "\\begin{pmatrix}";
  for (unsigned i = 0; i < a.rows(); ++i) {
    for (unsigned j = 0; j < a.cols(); ++j) o << (j ? " & " : " ") << display_latex(m, a(i, j));
    o << (i + 1 < a.rows() ? " \\\\" : " ");
  }
  o << "\\end{pmatrix}";
  return o.str();
}

namespace {

void linearization_text(std::ostream& o, const model& m, const small_oscillations& s) {
  const std::size_t n = m.n();
  o << "\nsmall oscillations about " << about_text(s)
    << " (velocities 0): M0 dq_ddot + C0 dq_dot + K0 dq = 0 for the displacement dq\n";
  const auto matrix = [&](const char* name, const GiNaC::matrix& a) {
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j)
        o << "  " << name << "[" << m.coordinates[i].name << "," << m.coordinates[j].name
          << "] = " << display_text(m, a(static_cast<unsigned>(i), static_cast<unsigned>(j))) << "\n";
  };
  matrix("M0", s.mass);
  if (s.damped)
    matrix("C0", s.damping);
  else
    o << "  C0 = 0\n";
  matrix("K0", s.stiffness);
  o << "  normal modes (K0 v = omega^2 M0 v" << (s.damped ? "; C0 left out" : "") << "):\n";
  for (std::size_t k = 0; k < s.modes.size(); ++k) {
    const normal_mode& mode = s.modes[k];
    if (mode.omega_squared < 0)  // (no real frequency: the displacement along it grows)
      o << "    omega_" << k + 1 << "^2 = "
        << (mode.omega_squared_expression ? display_quotient(m, *mode.omega_squared_expression, dialect::ginac) + " = "
                                          : "")
        << mode.omega_squared << " at the defaults: unstable; shape " << shape_text(m, mode) << "\n";
    else
      o << "    omega_" << k + 1 << " = "
        << (mode.omega ? display_quotient(m, *mode.omega, dialect::ginac) + " = " : "") << omega_value(mode)
        << " at the defaults; shape " << shape_text(m, mode) << "\n";
  }
}

void linearization_latex(std::ostream& o, const model& m, const small_oscillations& s) {
  std::string about;
  for (const auto& [name, value] : s.about)
    about += (about.empty() ? "" : ",\\ ") + expression_printer::latex_name(name) + " = " + to_latex(value);
  o << "Small oscillations about $" << about
    << "$, $M_0\\,\\delta\\ddot q + C_0\\,\\delta\\dot q + K_0\\,\\delta q = 0$:\n"
    << "\\begin{align*}\n";
  const auto matrix = [&](const char* name, const GiNaC::matrix& a, bool last) {
    o << "  " << name << " &= " << matrix_latex(m, a) << (last ? "" : " \\\\") << "\n";
  };
  matrix("M_0", s.mass, false);
  matrix("C_0", s.damping, false);
  matrix("K_0", s.stiffness, s.modes.empty());
  for (std::size_t k = 0; k < s.modes.size(); ++k) {
    const normal_mode& mode = s.modes[k];
    if (mode.omega_squared < 0)
      o << "  \\omega_{" << k + 1 << "}^{2} &= "
        << (mode.omega_squared_expression ? display_quotient(m, *mode.omega_squared_expression, dialect::latex) + " = "
                                          : "")
        << number_latex_text(mode.omega_squared) << " \\quad\\text{(unstable)}";
    else
      o << "  \\omega_{" << k + 1
        << "} &= " << (mode.omega ? display_quotient(m, *mode.omega, dialect::latex) + " = " : "")
        << number_latex_text(std::sqrt(mode.omega_squared));
    o << (k + 1 < s.modes.size() ? " \\\\" : "") << "\n";
  }
  o << "\\end{align*}\n";
}

void linearization_json(std::ostream& o, const model& m, const small_oscillations& s) {
  const std::size_t n = m.n();
  o << "  \"linearization\": {\"about\": {";
  for (std::size_t i = 0; i < s.about.size(); ++i)
    o << (i ? ", " : "") << json_string(s.about[i].first) << ": " << json_string(str(s.about[i].second));
  o << "}";
  const auto matrix = [&](const char* key, const GiNaC::matrix& a) {
    o << ", " << json_string(key) << ": [";
    for (std::size_t i = 0; i < n; ++i) {
      o << (i ? ", [" : "[");
      for (std::size_t j = 0; j < n; ++j)
        o << (j ? ", " : "") << json_string(str(a(static_cast<unsigned>(i), static_cast<unsigned>(j))));
      o << "]";
    }
    o << "]";
  };
  matrix("mass", s.mass);
  matrix("damping", s.damping);
  matrix("stiffness", s.stiffness);
  o << ", \"frequencies\": [";
  for (std::size_t k = 0; k < s.modes.size(); ++k) {
    const normal_mode& mode = s.modes[k];
    std::ostringstream v;
    v.precision(17);
    v << std::sqrt(std::max(mode.omega_squared, 0.0));
    o << (k ? ", " : "") << "{\"expression\": " << (mode.omega ? json_string(str(*mode.omega)) : "null")
      << ", \"value\": " << (mode.omega_squared < 0 ? "null" : v.str())
      << ", \"omega_squared\": " << json_number(mode.omega_squared)
      << ", \"stable\": " << (mode.omega_squared >= 0 ? "true" : "false") << "}";
  }
  o << "], \"modes\": [";
  for (std::size_t k = 0; k < s.modes.size(); ++k) {
    o << (k ? ", [" : "[");
    for (std::size_t i = 0; i < n; ++i) o << (i ? ", " : "") << json_number(s.modes[k].shape[i]);
    o << "]";
  }
  o << "]},\n";
}

std::string text_report(const model& m, const derivation& d, const events_derivation& e,
                        const small_oscillations* lin) {
  std::ostringstream o;
  const std::size_t n = m.n();
  o << m.name << ": " << plain_line(m.title) << "\n";
  if (!m.description.empty()) o << plain_line(m.description) << "\n";
  o << "\ncoordinates:";
  for (const auto& c : m.coordinates) o << " " << c.name;
  o << "\n";
  if (!m.controls.empty()) {
    o << "controls (constant between events):";
    for (const auto& c : m.controls) o << " " << c.name;
    o << "\n";
  }
  o << "parameters:";
  for (const auto& p : m.parameters) o << " " << p.name << " = " << p.value;
  o << "\n\nLagrangian:\n  L = " << display_text(m, d.lagrangian) << "\n";
  o << "\nEuler-Lagrange equations (d/dt dL/dq_dot - dL/dq + dD/dq_dot - Q = 0):\n";
  for (std::size_t k = 0; k < n; ++k)
    o << "  " << m.coordinates[k].name << ": " << display_text(m, d.residual[k]) << " = 0\n";
  o << "\nM q_ddot = f with\n";
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j)
      o << "  M[" << m.coordinates[i].name << "," << m.coordinates[j].name
        << "] = " << display_text(m, d.mass_matrix(i, j)) << "\n";
  for (std::size_t k = 0; k < n; ++k)
    o << "  f[" << m.coordinates[k].name << "] = " << display_text(m, d.forcing[k]) << "\n";
  if (d.accelerations) {
    o << "\naccelerations:\n";
    for (std::size_t k = 0; k < n; ++k)
      o << "  " << m.coordinates[k].name << "_ddot = " << display_quotient(m, (*d.accelerations)[k], dialect::ginac)
        << "\n";
  } else if (d.closed_form_accelerations) {
    o << "\naccelerations: by Cramer's rule on M and f in the generated code (the expanded quotient is "
         "too large to show)\n";
  } else {
    o << "\naccelerations: not in closed form (tried for at most 3 coordinates and a small M and f; the runtime "
         "solves M q_ddot = f)\n";
  }
  o << "\nmomenta (dL/dq_dot with the controls at rest, u_dot = 0, as between events):\n";
  for (std::size_t k = 0; k < n; ++k)
    o << "  p_" << m.coordinates[k].name << " = " << display_text(m, d.momenta[k]) << "\n";
  o << "\nenergy (the Jacobi integral sum q_dot dL/dq_dot - L):\n  E = " << display_text(m, d.energy) << "\n";
  if (const auto why = energy_changes_because(m); !why.empty()) {
    std::string reasons;
    for (std::size_t i = 0; i < why.size(); ++i) reasons += (i ? ", " : "") + why[i];
    o << "  not conserved: " << reasons << "\n";
  } else {
    o << "  conserved between events\n";
  }
  o << "\ncyclic coordinates:";
  if (d.cyclic.empty()) o << " none";
  o << "\n";
  for (std::size_t k : d.cyclic)
    o << "  " << m.coordinates[k].name << ": p_" << m.coordinates[k].name << " = " << display_text(m, d.momenta[k])
      << " is conserved" << (events_change_the_state(m) ? " between events" : "") << "\n";
  o << "\nevents:";
  if (m.events.empty()) o << " none";
  o << "\n";
  for (std::size_t k = 0; k < m.events.size(); ++k) {
    const event& ev = m.events[k];
    o << "  " << ev.name << ": when " << str(ev.guard) << " crosses 0 (" << direction_name(ev.direction) << ")";
    if (ev.has_condition) o << " if " << ev.condition_text;
    o << (ev.terminal ? ", terminal" : "") << (ev.is_observer() ? ", observer" : "") << "\n";
    for (const auto& [var, value] : e.events[k].jump)  // (in book form, as the worksheets show them)
      o << "    " << var << "+ = " << display_quotient(m, value, dialect::ginac) << "\n";
    for (const auto& note : e.events[k].notes) o << "    (" << note << ")\n";
  }
  if (!m.constraints.empty()) {
    o << "\nconstraint forces (each holds a parameter or a control at its value on this motion, between moves; a pull "
         "is positive):\n";
    for (const auto& [k, force] : constraint_forces(m, d))
      o << "  " << k->name << " (holds " << k->relax << ", " << constraint_kind(*k) << ") = " << display_text(m, force)
        << "\n";
  }
  if (lin) linearization_text(o, m, *lin);
  return o.str();
}

std::string latex_report(const model& m, const derivation& d, const events_derivation& e,
                         const small_oscillations* lin) {
  std::ostringstream o;
  const std::size_t n = m.n();
  o << "% " << m.name << ": " << latex_comment_text(m.title) << " (elgen derive)\n";
  o << "\\begin{align*}\n  L &= " << display_latex(m, d.lagrangian) << "\n\\end{align*}\n";
  o << "Euler--Lagrange equations:\n\\begin{align*}\n";
  for (std::size_t k = 0; k < n; ++k)
    o << "  " << display_latex(m, d.residual[k]) << " &= 0" << (k + 1 < n ? " \\\\" : "") << "\n";
  o << "\\end{align*}\n";
  o << "Mass matrix and forcing, $M\\ddot q = f$:\n\\begin{align*}\n  M &= \\begin{pmatrix}\n";
  for (std::size_t i = 0; i < n; ++i) {
    o << "    ";
    for (std::size_t j = 0; j < n; ++j) o << (j ? " & " : "") << display_latex(m, d.mass_matrix(i, j));
    o << (i + 1 < n ? " \\\\" : "") << "\n";
  }
  o << "  \\end{pmatrix} \\\\\n  f &= \\begin{pmatrix}\n";
  for (std::size_t k = 0; k < n; ++k)
    o << "    " << display_latex(m, d.forcing[k]) << (k + 1 < n ? " \\\\" : "") << "\n";
  o << "  \\end{pmatrix}\n\\end{align*}\n";
  if (d.accelerations) {
    o << "Accelerations:\n\\begin{align*}\n";
    for (std::size_t k = 0; k < n; ++k)
      o << "  " << to_latex(m.coordinates[k].q_ddot)
        << " &= " << display_quotient(m, (*d.accelerations)[k], dialect::latex) << (k + 1 < n ? " \\\\" : "") << "\n";
    o << "\\end{align*}\n";
  }
  o << "Momenta and energy:\n\\begin{align*}\n";
  for (std::size_t k = 0; k < n; ++k)
    o << "  p_{" << to_latex(m.coordinates[k].q) << "} &= " << display_latex(m, d.momenta[k]) << " \\\\\n";
  o << "  E &= " << display_latex(m, d.energy) << "\n\\end{align*}\n";
  for (std::size_t k = 0; k < m.events.size(); ++k) {
    o << "Event " << latex_text(m.events[k].name) << ": $" << to_latex(m.events[k].guard) << " = 0$";
    if (e.events[k].jump.empty()) {
      o << ".\n";
      continue;
    }
    o << "\n\\begin{align*}\n";
    const auto& jump = e.events[k].jump;
    for (std::size_t i = 0; i < jump.size(); ++i)
      o << "  " << expression_printer::latex_name(jump[i].first)
        << "^{+} &= " << display_quotient(m, jump[i].second, dialect::latex) << (i + 1 < jump.size() ? " \\\\" : "")
        << "\n";
    o << "\\end{align*}\n";
  }
  for (std::size_t k : d.cyclic)
    o << "Cyclic coordinate $" << to_latex(m.coordinates[k].q) << "$: $p_{" << to_latex(m.coordinates[k].q)
      << "}$ is conserved" << (events_change_the_state(m) ? " between events" : "") << ".\n";
  for (const auto& [k, force] : constraint_forces(m, d))
    o << "Constraint force, holding $" << to_latex(k->relaxed) << "$:\n\\begin{align*}\n  "
      << expression_printer::latex_name(k->name) << " &= " << display_latex(m, force) << "\n\\end{align*}\n";
  if (lin) linearization_latex(o, m, *lin);
  return o.str();
}

// The display forms (display.hpp) beside the derived ones: the same keys, in GiNaC syntax.
std::string json_display(const model& m, const derivation& d) {
  const std::size_t n = m.n();
  const auto text = [&](const GiNaC::ex& e) { return json_string(display_text(m, e)); };
  std::ostringstream o;
  o << "{\"lagrangian\": " << text(d.lagrangian) << ", \"mass_matrix\": [";
  for (std::size_t i = 0; i < n; ++i) {
    o << (i ? ", [" : "[");
    for (std::size_t j = 0; j < n; ++j) o << (j ? ", " : "") << text(d.mass_matrix(i, j));
    o << "]";
  }
  o << "], \"forcing\": [";
  for (std::size_t k = 0; k < n; ++k) o << (k ? ", " : "") << text(d.forcing[k]);
  o << "], \"euler_lagrange\": [";
  for (std::size_t k = 0; k < n; ++k) o << (k ? ", " : "") << text(d.residual[k]);
  o << "]";
  if (d.accelerations) {
    o << ", \"accelerations\": {";
    for (std::size_t k = 0; k < n; ++k)
      o << (k ? ", " : "") << json_string(m.coordinates[k].name) << ": "
        << json_string(display_quotient(m, (*d.accelerations)[k], dialect::ginac));
    o << "}";
  }
  o << ", \"momenta\": {";
  for (std::size_t k = 0; k < n; ++k)
    o << (k ? ", " : "") << json_string(m.coordinates[k].name) << ": " << text(d.momenta[k]);
  o << "}, \"energy\": " << text(d.energy) << "}";
  return o.str();
}

std::string json_report(const model& m, const derivation& d, const events_derivation& e,
                        const small_oscillations* lin) {
  std::ostringstream o;
  const std::size_t n = m.n();
  auto list = [&](const std::vector<std::string>& items) {
    std::string s = "[";
    for (std::size_t i = 0; i < items.size(); ++i) s += (i ? ", " : "") + json_string(items[i]);
    return s + "]";
  };
  std::vector<std::string> coords, controls;
  for (const auto& c : m.coordinates) coords.push_back(c.name);
  for (const auto& c : m.controls) controls.push_back(c.name);
  o << "{\n  \"name\": " << json_string(m.name) << ",\n";
  o << "  \"title\": " << json_string(m.title) << ",\n";
  o << "  \"coordinates\": " << list(coords) << ",\n";
  o << "  \"controls\": " << list(controls) << ",\n";
  o << "  \"parameters\": {";
  for (std::size_t i = 0; i < m.parameters.size(); ++i) {
    std::ostringstream v;
    v.precision(17);
    v << m.parameters[i].value;
    o << (i ? ", " : "") << json_string(m.parameters[i].name) << ": " << v.str();
  }
  o << "},\n  \"lagrangian\": " << json_string(str(d.lagrangian)) << ",\n";
  o << "  \"mass_matrix\": [";
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<std::string> row;
    for (std::size_t j = 0; j < n; ++j) row.push_back(str(d.mass_matrix(i, j)));
    o << (i ? ", " : "") << list(row);
  }
  o << "],\n";
  std::vector<std::string> f, p, el;
  for (std::size_t k = 0; k < n; ++k) {
    f.push_back(str(d.forcing[k]));
    p.push_back(str(d.momenta[k]));
    el.push_back(str(d.residual[k]));
  }
  o << "  \"forcing\": " << list(f) << ",\n";
  o << "  \"euler_lagrange\": " << list(el) << ",\n";
  if (d.accelerations) {
    o << "  \"accelerations\": {";
    for (std::size_t k = 0; k < n; ++k)
      o << (k ? ", " : "") << json_string(m.coordinates[k].name) << ": " << json_string(str((*d.accelerations)[k]));
    o << "},\n";
  }
  o << "  \"momenta\": {";
  for (std::size_t k = 0; k < n; ++k)
    o << (k ? ", " : "") << json_string(m.coordinates[k].name) << ": " << json_string(p[k]);
  o << "},\n  \"energy\": " << json_string(str(d.energy)) << ",\n";
  const auto why = energy_changes_because(m);
  o << "  \"energy_conserved\": " << (why.empty() ? "true" : "false")
    << ",\n  \"energy_changes_because\": " << list(why) << ",\n";
  std::vector<std::string> cyclic;
  for (std::size_t k : d.cyclic) cyclic.push_back(m.coordinates[k].name);
  o << "  \"cyclic\": " << list(cyclic) << ",\n";
  o << "  \"display\": " << json_display(m, d) << ",\n";
  o << "  \"constraints\": [";
  const auto forces = constraint_forces(m, d);
  for (std::size_t i = 0; i < forces.size(); ++i)
    o << (i ? ", " : "") << "{\"name\": " << json_string(forces[i].first->name)
      << ", \"relax\": " << json_string(forces[i].first->relax)
      << ", \"unilateral\": " << (forces[i].first->unilateral ? "true" : "false")
      << ", \"force\": " << json_string(str(forces[i].second)) << "}";
  o << "],\n";
  if (lin) linearization_json(o, m, *lin);
  o << "  \"events\": [";
  for (std::size_t k = 0; k < m.events.size(); ++k) {
    const event& ev = m.events[k];
    o << (k ? ",\n    " : "\n    ") << "{\"name\": " << json_string(ev.name)
      << ", \"guard\": " << json_string(str(ev.guard))
      << ", \"direction\": " << json_string(direction_name(ev.direction));
    if (ev.has_condition) o << ", \"if\": " << json_string(ev.condition_text);
    o << ", \"terminal\": " << (ev.terminal ? "true" : "false");
    // A configuration jump without a closed form: q+ comes from a quadrature in the runtime (and
    // `elgen check` verifies jump entries numerically along it).
    if (e.events[k].configuration_jumps && !e.events[k].closed_form) o << ", \"configuration_by_quadrature\": true";
    o << ", \"jump\": {";
    const auto& jump = e.events[k].jump;
    for (std::size_t i = 0; i < jump.size(); ++i)
      o << (i ? ", " : "") << json_string(jump[i].first) << ": " << json_string(str(jump[i].second));
    o << "}}";
  }
  o << (m.events.empty() ? "]\n}\n" : "\n  ]\n}\n");
  return o.str();
}

}  // namespace

// The LaTeX report as a document of its own (pdflatex compiles it: amsmath only), titled with the
// model's title as LaTeX text.
std::string latex_document(const model& m, const derivation& d, const events_derivation& e,
                           const small_oscillations* lin) {
  std::ostringstream o;
  o << "% " << m.name << ": generated by elgen derive --format latex --standalone\n"
    << "\\documentclass{article}\n\\usepackage{amsmath}\n"
    << "\\allowdisplaybreaks\n\\begin{document}\n\\section*{" << latex_text(m.title.empty() ? m.name : m.title)
    << "}\n\n"
    << latex_report(m, d, e, lin) << "\n\\end{document}\n";
  return o.str();
}

std::string derivation_report(const model& m, const derivation& d, const events_derivation& e, report_format format,
                              const small_oscillations* lin) {
  switch (format) {
    case report_format::latex_document:
      return latex_document(m, d, e, lin);
    case report_format::text:
      return text_report(m, d, e, lin);
    case report_format::latex:
      return latex_report(m, d, e, lin);
    case report_format::json:
      return json_report(m, d, e, lin);
  }
  return {};
}

}  // namespace elgen
