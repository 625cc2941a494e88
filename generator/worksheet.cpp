#include "worksheet.hpp"

#include <sys/wait.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include "codegen.hpp"
#include "constraints.hpp"
#include "display.hpp"
#include "escape.hpp"
#include "expression.hpp"
#include "figures.hpp"
#include "files.hpp"
#include "html.hpp"
#include "linearization.hpp"
#include "mechanism.hpp"
#include "printer.hpp"
#include "report.hpp"

namespace elgen {
namespace {

namespace fs = std::filesystem;

// ---- text helpers -----------------------------------------------------------------------

// Runs a shell command; returns its exit status (-1 when it could not run or was killed).
int run(const std::string& command) {
  const int status = std::system(command.c_str());
  if (status == -1 || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

std::string number(double x, int digits = 10) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, x);
  return buf;
}

// Inline math inside a Markdown table: '|' would end the cell.
std::string cell_math(const std::string& latex) {
  std::string out;
  for (char c : latex) {
    if (c == '|')
      out += "\\vert ";
    else
      out += c;
  }
  return "$" + out + "$";
}

std::string name_latex(const std::string& name) { return expression_printer::latex_name(name); }

// A plain-text block of `key = expression` lines, folded under the math.
class plain_block {
 public:
  void add(const std::string& key, const GiNaC::ex& e) { lines_.push_back(key + " = " + to_text(e)); }
  std::string str() const {
    if (lines_.empty()) return "";
    std::string s = "<details><summary>plain text</summary>\n\n```text\n";
    for (const auto& l : lines_) s += l + "\n";
    return s + "```\n\n</details>\n\n";
  }

 private:
  std::vector<std::string> lines_;
};

// ---- model names ------------------------------------------------------------------------

const char* direction_name(crossing c) {
  return c == crossing::rising ? "rising" : c == crossing::falling ? "falling" : "both";
}

// The generated side of an [[expect]] entry, in LaTeX (empty when there is none to show).
std::string generated_form(const model& m, const derivation& d, const events_derivation& e, const std::string& what) {
  const std::vector<std::string> p = split_what(what);
  const std::string& kind = p[0];
  const long k = p.size() > 1 ? coordinate_index(m, p[1]) : -1;
  if (kind == "lagrangian" && p.size() == 1) return display_equation(m, "L", d.lagrangian);
  if (kind == "energy" && p.size() == 1) return display_equation(m, "E", d.energy);
  if (kind == "acceleration" && k >= 0) {
    const std::string lhs = to_latex(m.coordinates[static_cast<std::size_t>(k)].q_ddot);
    if (d.accelerations) return display_quotient_equation(m, lhs, (*d.accelerations)[static_cast<std::size_t>(k)]);
    return lhs + " = (M^{-1} f)_{" + std::to_string(k + 1) + "}";
  }
  if (kind == "equation" && k >= 0) return display_equation(m, "", d.residual[static_cast<std::size_t>(k)]);
  if (kind == "momentum" && k >= 0)
    return display_equation(m, "p_{" + name_latex(m.coordinates[static_cast<std::size_t>(k)].name) + "}",
                            d.momenta[static_cast<std::size_t>(k)]);
  if (kind == "mass_matrix" && p.size() == 3) {
    const long j = coordinate_index(m, p[2]);
    if (k >= 0 && j >= 0)
      return display_equation(m, "M_{" + std::to_string(k + 1) + std::to_string(j + 1) + "}",
                              d.mass_matrix(static_cast<unsigned>(k), static_cast<unsigned>(j)));
  }
  if (kind == "output" && p.size() == 2)
    for (const auto& o : m.outputs)
      if (o.name == p[1]) return name_latex(o.name) + " = " + to_latex(o.value);
  if (kind == "jump" && (p.size() == 2 || p.size() == 3))
    for (std::size_t i = 0; i < m.events.size(); ++i) {
      if (m.events[i].name != p[1]) continue;
      std::string out;
      for (const auto& [var, value] : e.events[i].jump) {
        if (p.size() == 3 && var != p[2]) continue;
        out += (out.empty() ? "" : ",\\; ") + display_quotient_equation(m, name_latex(var) + "^{+}", value);
      }
      return out;
    }
  if (kind == "conserved") return "\\tfrac{d}{dt}(\\ldots) \\text{ on the derived motion}";
  return "";
}

// ---- sections ---------------------------------------------------------------------------

void model_section(std::ostream& o, const model& m) {
  o << "## 1. The model\n\n";
  // A unit column where the model gives units.
  const auto unit_cell = [](const std::string& unit) {
    return unit.empty() ? std::string(" |") : " " + markdown_text(unit) + " |";
  };
  const bool coordinate_units =
      std::any_of(m.coordinates.begin(), m.coordinates.end(), [](const coordinate& c) { return !c.unit.empty(); });
  const bool parameter_units =
      std::any_of(m.parameters.begin(), m.parameters.end(), [](const parameter& p) { return !p.unit.empty(); });
  o << "| coordinate | initial value | initial velocity |"
    << (coordinate_units ? " unit |\n|---|---|---|---|\n" : "\n|---|---|---|\n");
  for (const auto& c : m.coordinates)
    o << "| $" << name_latex(c.name) << "$ (`" << c.name << "`) | " << number(c.initial) << " | " << number(c.velocity)
      << " |" << (coordinate_units ? unit_cell(c.unit) : "") << "\n";
  o << "\n";
  if (!m.controls.empty()) {
    o << "Controls (prescribed, constant between events):\n\n| control | initial value |\n|---|---|\n";
    for (const auto& c : m.controls)
      o << "| $" << name_latex(c.name) << "$ (`" << c.name << "`) | " << number(c.initial) << " |\n";
    o << "\n";
  }
  if (!m.parameters.empty()) {
    o << "| parameter | value |" << (parameter_units ? " unit |\n|---|---|---|\n" : "\n|---|---|\n");
    for (const auto& p : m.parameters)
      o << "| $" << name_latex(p.name) << "$ (`" << p.name << "`) | " << number(p.value) << " |"
        << (parameter_units ? unit_cell(p.unit) : "") << "\n";
    o << "\n";
  }
  if (m.form == lagrangian_form::bodies) {
    o << "Point masses ($T = \\sum \\tfrac12 m |\\dot r|^2$, $V = \\sum m\\,g\\,z$ with $z$ the last component):\n\n";
    o << "| mass | position |\n|---|---|\n";
    for (const auto& b : m.bodies) {
      std::string pos;
      for (const auto& x : b.position) pos += (pos.empty() ? "" : ",\\; ") + to_latex(x);
      o << "| " << cell_math(to_latex(b.mass)) << " | " << cell_math("\\left(" + pos + "\\right)") << " |\n";
    }
    o << "\n";
  } else {
    std::string typed;
    for (const auto& l : m.lagrangian_text) typed += l + "\n";
    o << "As written in the model file:\n\n" << markdown_code_block(typed) << "\n";
  }
  if (!m.dissipation.is_zero() ||
      std::any_of(m.force_text.begin(), m.force_text.end(), [](const std::string& s) { return !s.empty(); })) {
    o << "Forces:\n\n";
    if (!m.dissipation.is_zero()) o << "$$D = " << to_latex(m.dissipation) << "$$\n\n";
    for (std::size_t k = 0; k < m.n(); ++k)
      if (!m.generalized_forces[k].is_zero())
        o << "$$Q_{" << name_latex(m.coordinates[k].name) << "} = " << to_latex(m.generalized_forces[k]) << "$$\n\n";
  }
  if (!m.outputs.empty()) {
    o << "| output | definition |\n|---|---|\n";
    for (const auto& x : m.outputs) o << "| `" << x.name << "` | " << cell_math(to_latex(x.value)) << " |\n";
    o << "\n";
  }
  if (!m.events.empty()) {
    o << "| event | guard $g$ | crossing | condition | effect |\n|---|---|---|---|---|\n";
    for (const auto& ev : m.events) {
      std::string effect;
      auto add = [&](const std::string& s) { effect += (effect.empty() ? "" : "; ") + s; };
      for (const auto& [k, value] : ev.set)
        add("set " + cell_math(name_latex(m.controls[k].name) + " \\to " + to_latex(value)));
      if (ev.has_move) add("over " + cell_math(to_latex(ev.move_duration)));
      if (ev.has_impact) add("impact, restitution " + cell_math(to_latex(ev.restitution)));
      for (const auto& [k, value] : ev.reset) {
        const std::string var = k < m.n() ? m.coordinates[k].name : m.coordinates[k - m.n()].name + "_dot";
        add("reset " + cell_math(name_latex(var) + " \\to " + to_latex(value)));
      }
      if (ev.terminal) add("stop");
      if (effect.empty()) add("recorded only");
      o << "| `" << ev.name << "` | " << cell_math(to_latex(ev.guard)) << " | " << direction_name(ev.direction) << " | "
        << (ev.has_condition ? markdown_table_code(ev.condition_text) : "") << " | " << effect << " |\n";
    }
    o << "\n";
  }
}

// Each [[constraint]]'s derived force (constraints.hpp), after the energy and momenta.
void constraint_forces_section(std::ostream& o, const model& m, const derivation& d) {
  if (m.constraints.empty()) return;
  o << "### Constraint forces\n\n"
    << "Each holds a parameter or a control at its value: relaxed into a coordinate $r$, the force is "
       "$-\\left(\\frac{d}{dt}\\frac{\\partial L}{\\partial\\dot r} - \\frac{\\partial L}{\\partial r}\\right)$ at "
       "$r$ equal to its value, on the constrained motion (a pull is positive).\n\n";
  plain_block forces;
  for (const constraint& k : m.constraints) {
    const std::optional<GiNaC::ex> f = constraint_force(m, d, k.relaxed);
    if (!f) continue;
    o << "**" << markdown_text(k.name) << "** (holds $" << name_latex(k.relax) << "$"
      << (k.unilateral ? "; a rope: the model is valid while it is positive" : "; a rod") << "):\n\n$$"
      << display_equation(m, name_latex(k.name), *f) << "$$\n\n";
    forces.add(k.name, *f);
  }
  o << forces.str();
}

// "Small oscillations" about each equilibrium a `frequencies` entry names (the model asks for
// it): M0 and K0 (and C0), each mode's frequency and shape; the entry's check is in section 3.
void small_oscillations_section(std::ostream& o, const model& m, const derivation& d) {
  std::vector<std::vector<std::pair<std::string, std::string>>> points;
  for (const expectation& x : m.expectations)
    if (x.what == "frequencies" && std::find(points.begin(), points.end(), x.about) == points.end())
      points.push_back(x.about);
  for (const auto& about : points) {
    std::vector<std::string> items;
    for (const auto& [name, value] : about) items.push_back(name + "=" + value);
    small_oscillations s;
    try {
      s = linearize(m, d, items);
    } catch (const std::exception& err) {
      o << "### Small oscillations\n\nNot derived: " << markdown_text(err.what()) << ".\n\n";
      continue;
    }
    std::string at;
    for (const auto& [name, value] : s.about)
      at += (at.empty() ? "" : ",\\; ") + name_latex(name) + " = " + to_latex(value);
    o << "### Small oscillations\n\nAbout $" << at << "$ (velocities zero) the displacement $\\delta q$ obeys "
      << "$M_0\\,\\delta\\ddot q + C_0\\,\\delta\\dot q + K_0\\,\\delta q = 0$ with\n\n";
    const auto matrix = [&](const std::string& name, const GiNaC::matrix& a) {
      o << "$$" << name << " = " << matrix_latex(m, a) << "$$\n\n";
    };
    matrix("M_0", s.mass);
    if (s.damped) matrix("C_0", s.damping);
    matrix("K_0", s.stiffness);
    o << "Normal modes ($K_0 v = \\omega^2 M_0 v$" << (s.damped ? ", without $C_0$" : "") << "):\n\n";
    plain_block modes;
    for (std::size_t k = 0; k < s.modes.size(); ++k) {
      const normal_mode& mode = s.modes[k];
      std::ostringstream value, shape;
      value.precision(8);
      shape.precision(6);
      for (std::size_t i = 0; i < mode.shape.size(); ++i)
        shape << (i ? ",\\; " : "") << name_latex(m.coordinates[i].name) << ": "
              << (std::abs(mode.shape[i]) < 1e-12 ? 0.0 : mode.shape[i]);
      const std::string w = "\\omega_{" + std::to_string(k + 1) + "}";
      if (mode.omega_squared < 0) {
        value << mode.omega_squared;
        o << "- $" << w << "^{2} = " << value.str() << "$ at the defaults: unstable; shape $" << shape.str() << "$\n";
      } else {
        value << std::sqrt(mode.omega_squared);
        o << "- $" << w << " = " << (mode.omega ? display_quotient(m, *mode.omega, dialect::latex) + " = " : "")
          << value.str() << "$ at the defaults; shape $" << shape.str() << "$\n";
      }
      if (mode.omega) modes.add("omega_" + std::to_string(k + 1), *mode.omega);
    }
    o << "\n" << modes.str();
  }
}

void derivation_section(std::ostream& o, const model& m, const derivation& d, const events_derivation& e) {
  o << "## 2. The derivation\n\n";
  o << "The Lagrangian $L = T - V$"
    << (m.controls.empty() ? ""
                           : " (the controls' rates are kept here; after differentiating they are zero between events)")
    << ":\n\n$$" << display_equation(m, "L", d.lagrangian) << "$$\n\n";
  plain_block lagrangian;
  lagrangian.add("L", d.lagrangian);
  o << lagrangian.str();
  for (std::size_t k = 0; k < m.n(); ++k) {
    const auto& c = m.coordinates[k];
    const std::string q = name_latex(c.name), qd = to_latex(c.q_dot);
    o << "### Coordinate $" << q << "$\n\n";
    o << "$$" << display_equation(m, "\\frac{\\partial L}{\\partial " + qd + "}", d.dL_dqdot[k]) << "$$\n\n";
    o << "$$" << display_equation(m, "\\frac{d}{dt}\\frac{\\partial L}{\\partial " + qd + "}", d.ddt_dL_dqdot[k])
      << "$$\n\n";
    o << "$$" << display_equation(m, "\\frac{\\partial L}{\\partial " + q + "}", d.dL_dq[k]) << "$$\n\n";
    plain_block b;
    b.add("dL/d" + c.name + "_dot", d.dL_dqdot[k]);
    b.add("d/dt dL/d" + c.name + "_dot", d.ddt_dL_dqdot[k]);
    b.add("dL/d" + c.name, d.dL_dq[k]);
    std::string extra;
    if (!d.dD_dqdot[k].is_zero()) {
      o << "$$" << display_equation(m, "\\frac{\\partial D}{\\partial " + qd + "}", d.dD_dqdot[k]) << "$$\n\n";
      b.add("dD/d" + c.name + "_dot", d.dD_dqdot[k]);
      extra += " + \\frac{\\partial D}{\\partial " + qd + "}";
    }
    if (!m.generalized_forces[k].is_zero()) {
      o << "$$" << display_equation(m, "Q_{" + q + "}", m.generalized_forces[k]) << "$$\n\n";
      b.add("Q_" + c.name, m.generalized_forces[k]);
      extra += " - Q_{" + q + "}";
    }
    o << "Euler–Lagrange equation $\\frac{d}{dt}\\frac{\\partial L}{\\partial " << qd
      << "} - \\frac{\\partial L}{\\partial " << q << "}" << extra << " = 0$:\n\n$$"
      << display_equation(m, "", d.residual[k]) << "$$\n\n";
    b.add("EL_" + c.name, d.residual[k]);
    o << b.str();
  }
  o << "### $M(q)\\,\\ddot q = f$\n\n";
  plain_block mf;
  for (std::size_t i = 0; i < m.n(); ++i)
    for (std::size_t j = i; j < m.n(); ++j) {
      o << "$$"
        << display_equation(m,
                            "M_{" + name_latex(m.coordinates[i].name) + "\\," + name_latex(m.coordinates[j].name) + "}",
                            d.mass_matrix(i, j))
        << "$$\n\n";
      mf.add("M[" + m.coordinates[i].name + "," + m.coordinates[j].name + "]", d.mass_matrix(i, j));
    }
  if (m.n() > 1) o << "($M$ is symmetric.)\n\n";
  for (std::size_t i = 0; i < m.n(); ++i) {
    o << "$$" << display_equation(m, "f_{" + name_latex(m.coordinates[i].name) + "}", d.forcing[i]) << "$$\n\n";
    mf.add("f[" + m.coordinates[i].name + "]", d.forcing[i]);
  }
  o << mf.str();
  o << "### Accelerations\n\n";
  if (d.accelerations) {
    plain_block acc;
    for (std::size_t k = 0; k < m.n(); ++k) {
      o << "$$" << display_quotient_equation(m, to_latex(m.coordinates[k].q_ddot), (*d.accelerations)[k]) << "$$\n\n";
      acc.add(m.coordinates[k].name + "_ddot", (*d.accelerations)[k]);
    }
    o << acc.str();
  } else {
    o << "Not written in closed form (too many coordinates or too large); the generated code solves "
         "$M\\ddot q = f$ at each evaluation.\n\n";
  }
  o << "### Energy and momenta\n\n";
  std::string reasons;
  for (const auto& why : energy_changes_because(m)) reasons += (reasons.empty() ? "" : ", ") + why;
  o << "Energy (Jacobi integral $E = \\sum_k \\dot q_k\\,\\partial L/\\partial\\dot q_k - L$"
    << (reasons.empty() ? ", conserved between events" : ", not conserved: " + reasons) << "):\n\n$$"
    << display_equation(m, "E", d.energy) << "$$\n\n";
  plain_block em;
  em.add("E", d.energy);
  for (std::size_t k = 0; k < m.n(); ++k) {
    o << "$$" << display_equation(m, "p_{" + name_latex(m.coordinates[k].name) + "}", d.momenta[k]) << "$$\n\n";
    em.add("p_" + m.coordinates[k].name, d.momenta[k]);
  }
  if (d.cyclic.empty()) {
    o << "No coordinate is cyclic, so no momentum is conserved by itself.\n\n";
  } else {
    o << "Cyclic coordinates (their momenta are conserved"
      << (events_change_the_state(m) ? " between events; an event may change them" : "") << "):";
    for (std::size_t k : d.cyclic) o << " $" << name_latex(m.coordinates[k].name) << "$";
    o << ".\n\n";
  }
  o << em.str();
  constraint_forces_section(o, m, d);
  small_oscillations_section(o, m, d);
  if (!m.events.empty()) {
    o << "### Events and their jump maps\n\n";
    o << "Values after an event ($^{+}$) as functions of the state before it; a sudden move of a "
         "control conserves the momenta, $[\\partial L/\\partial\\dot q] = 0$.\n\n";
    for (std::size_t i = 0; i < m.events.size(); ++i) {
      const auto& ev = m.events[i];
      o << "**" << ev.name << "**: when $" << to_latex(ev.guard) << "$ crosses zero (" << direction_name(ev.direction)
        << ")" << (ev.has_condition ? " if " + markdown_code(ev.condition_text) : "") << ".\n\n";
      plain_block jb;
      for (const auto& [var, value] : e.events[i].jump) {
        o << "$$" << display_quotient_equation(m, name_latex(var) + "^{+}", value) << "$$\n\n";
        jb.add("jump " + ev.name + " " + var, value);
      }
      if (e.events[i].jump.empty() && ev.is_observer()) o << "Nothing jumps (the event is recorded only).\n\n";
      for (const auto& note : e.events[i].notes) o << "Note: " << note << ".\n\n";
      o << jb.str();
    }
  }
}

// ---- the hand-derived forms as math -------------------------------------------------------

bool identifier_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_'; }

// The closing bracket matching the one at `open` (or npos).
std::size_t matching(const std::string& s, std::size_t open, char o, char c) {
  int depth = 0;
  for (std::size_t i = open; i < s.size(); ++i) {
    if (s[i] == o) ++depth;
    if (s[i] == c && --depth == 0) return i;
  }
  return std::string::npos;
}

// One side of a hand-typed equation, parsed as typed: dt(x) and [x] (the jump of x) become
// symbols standing for their LaTeX (`holes`), names the model does not know (the hand
// derivation's own) become symbols. Throws when it does not parse.
struct hand_holes {
  std::vector<std::pair<std::string, std::string>> filled;  // (a hole's LaTeX name, its LaTeX)
  int count = 0;
  // The LaTeX with every hole replaced by what it stands for.
  std::string fill(std::string latex) const {
    for (auto it = filled.rbegin(); it != filled.rend(); ++it)
      for (std::size_t at = latex.find(it->first); at != std::string::npos;
           at = latex.find(it->first, at + it->second.size()))
        latex.replace(at, it->first.size(), it->second);
    return latex;
  }
};

GiNaC::ex hand_side(const model& m, const std::string& text, const GiNaC::symtab& model_table, hand_holes& holes) {
  std::string s = text;
  GiNaC::symtab table = model_table;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const bool dt = s.compare(i, 3, "dt(") == 0 && (i == 0 || !identifier_char(s[i - 1]));
    if (!dt && s[i] != '[') continue;
    const std::size_t open = dt ? i + 2 : i;
    const std::size_t close = dt ? matching(s, open, '(', ')') : matching(s, open, '[', ']');
    if (close == std::string::npos) throw expression_error("unbalanced brackets");
    // A long d/dt(...) or [...] breaks inside its brackets.
    const std::string inner = holes.fill(
        display_block(m, hand_side(m, s.substr(open + 1, close - open - 1), model_table, holes), display_width / 2));
    const std::string hole = "elgenhole" + std::to_string(holes.count++);
    table[hole] = GiNaC::realsymbol(hole);
    holes.filled.emplace_back(expression_printer::latex_name(hole),
                              dt ? "\\frac{d}{dt}\\left(" + inner + "\\right)" : "\\left[" + inner + "\\right]");
    s = s.substr(0, i) + "(" + hole + ")" + s.substr(close + 1);
    i += hole.size() + 1;
  }
  // The hand derivation's own names (H, L of a `where`) become symbols.
  for (std::size_t i = 0; i < s.size();) {
    if (!std::isalpha(static_cast<unsigned char>(s[i])) && s[i] != '_') {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < s.size() && identifier_char(s[j])) ++j;
    const std::string name = s.substr(i, j - i);
    std::size_t k = j;
    while (k < s.size() && s[k] == ' ') ++k;
    const bool call = k < s.size() && s[k] == '(';
    if (!call && !table.count(name) && name != "Pi" && !(i > 0 && std::isdigit(static_cast<unsigned char>(s[i - 1]))))
      table[name] = GiNaC::realsymbol(name);
    i = j;
  }
  return parse_expression(s, table);
}

// What a value without '=' is the value of: L, E, p_q, q_ddot, M_ij, an output, a jumped variable.
std::string hand_lhs(const model& m, const std::string& what) {
  const std::vector<std::string> p = split_what(what);
  if (p.empty()) return "";
  const auto find_coordinate = [&](const std::string& name) -> const coordinate* {
    const long k = coordinate_index(m, name);
    return k < 0 ? nullptr : &m.coordinates[static_cast<std::size_t>(k)];
  };
  if (p[0] == "lagrangian") return "L";
  if (p[0] == "energy") return "E";
  if (p.size() == 2 && p[0] == "momentum" && find_coordinate(p[1])) return "p_{" + name_latex(p[1]) + "}";
  if (p.size() == 2 && p[0] == "acceleration" && find_coordinate(p[1])) return to_latex(find_coordinate(p[1])->q_ddot);
  if (p.size() == 3 && p[0] == "mass_matrix") return "M_{" + name_latex(p[1]) + "\\," + name_latex(p[2]) + "}";
  if (p.size() == 2 && p[0] == "output") return name_latex(p[1]);
  if (p.size() == 3 && p[0] == "jump") return name_latex(p[2]) + "^{+}";
  return "";
}

// A hand-typed value (an expression, or an equation with one '=') in LaTeX, in display form and
// broken over lines like the generated forms; empty when it does not parse (the worksheet then
// shows the text only).
// A hand list of frequencies, "[a, b]", as \omega = a,\; b (empty where an entry does not parse).
std::string frequencies_latex(const model& m, const std::string& value, const GiNaC::symtab& table) {
  std::string out;
  try {
    for (const std::string& e : list_entries(value))
      out += (out.empty() ? "" : ",\\; ") + display_quotient(m, parse_expression(e, table), dialect::latex);
  } catch (const std::exception&) {
    return "";
  }
  return "\\omega = " + out;
}

std::string hand_latex(const model& m, const std::string& what, const std::string& value) {
  const GiNaC::symtab table = check_table(m);
  if (what == "frequencies") return frequencies_latex(m, value, table);
  hand_holes holes;
  try {
    int depth = 0;
    for (std::size_t i = 0; i < value.size(); ++i) {
      if (value[i] == '(' || value[i] == '[') ++depth;
      if (value[i] == ')' || value[i] == ']') --depth;
      if (depth == 0 && value[i] == '=') {
        const GiNaC::ex lhs = hand_side(m, value.substr(0, i), table, holes);
        const GiNaC::ex rhs = hand_side(m, value.substr(i + 1), table, holes);
        if (rhs.is_zero()) return holes.fill(display_equation(m, "", lhs));
        // The left side filled first, so that its width counts where the lines break.
        return holes.fill(display_equation(m, holes.fill(display_latex(m, lhs)), rhs));
      }
    }
    const std::string lhs = hand_lhs(m, what);
    const GiNaC::ex e = hand_side(m, value, table, holes);
    return holes.fill(lhs.empty() ? display_latex(m, e) : display_equation(m, lhs, e));
  } catch (const std::exception&) {
    return "";
  }
}

// ---- the check section ----------------------------------------------------------------

// At most `limit` characters (UTF-8 aware), an ellipsis marking a cut.
std::string shortened(const std::string& s, std::size_t limit) {
  std::size_t chars = 0, i = 0;
  for (; i < s.size(); ++i) {
    if ((static_cast<unsigned char>(s[i]) & 0xC0) == 0x80) continue;
    if (chars == limit - 1) break;
    ++chars;
  }
  if (i >= s.size()) return s;
  return s.substr(0, i) + "…";
}

// The verdict in a few words, for the summary table.
std::string short_verdict(const check_result& r) {
  std::string v = status_name(r.outcome);
  std::replace(v.begin(), v.end(), '_', ' ');
  if (r.outcome == check_result::verdict::agrees_up_to_factor) v = "equation times a factor";
  if (r.expected_differs && !r.agreeing()) v += " (as expected)";
  return v;
}

// The widest line the summary table may have, in characters.
constexpr std::size_t check_table_width = 100;

void checks_summary(std::ostream& o, const std::vector<check_result>& checks) {
  std::size_t agree = 0, differ = 0, expected = 0, unchecked = 0, errors = 0, prescribed = 0;
  for (const auto& r : checks) {
    switch (r.outcome) {
      case check_result::verdict::agrees:
      case check_result::verdict::agrees_numerically:
      case check_result::verdict::agrees_up_to_constant:
        ++agree;
        break;
      case check_result::verdict::differs:
      case check_result::verdict::agrees_up_to_factor:
      case check_result::verdict::vacuous:
      case check_result::verdict::trivial:
        ++differ;
        expected += r.expected_differs ? 1 : 0;
        break;
      case check_result::verdict::as_prescribed:
        ++prescribed;
        break;
      case check_result::verdict::not_checked:
        ++unchecked;
        break;
      case check_result::verdict::error:
        ++errors;
        break;
    }
  }
  o << checks.size() << " entries: " << agree << " agree, " << differ << " differ";
  if (differ) o << " (" << expected << " marked as expected)";
  if (prescribed) o << ", " << prescribed << " as prescribed by the model file (not derived)";
  if (unchecked) o << ", " << unchecked << " not checked";
  if (errors) o << ", " << errors << " could not be checked";
  o << ".\n\n";
  o << "| # | source | quantity | verdict |\n|---|---|---|---|\n";
  for (std::size_t i = 0; i < checks.size(); ++i) {
    const auto& r = checks[i];
    const std::string verdict = short_verdict(r);
    const std::string what = shortened(r.what, 32);
    // What is left of the line's budget goes to the source, cut with an ellipsis if need be.
    const std::size_t fixed = 16 + std::to_string(i + 1).size() + what.size() + verdict.size() + 4;
    const std::string source = shortened(r.source, fixed + 12 < check_table_width ? check_table_width - fixed : 12);
    o << "| " << i + 1 << " | " << markdown_text(source) << " | " << markdown_table_code(what) << " | "
      << (r.unexpected() ? "**" + verdict + "**" : verdict) << " |\n";
  }
  o << "\n";
}

// A checker's expression text as LaTeX where it reads back as an expression of the model's
// names (and accelerations); nothing where it does not.
std::optional<std::string> checker_latex(const model& m, const std::string& text) {
  try {
    return to_latex(parse_expression(text, check_table(m)));
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

// The difference as math, else as code.
std::string difference_block(const model& m, const std::string& difference) {
  const auto latex = checker_latex(m, difference);
  return latex ? "$$" + *latex + "$$\n\n" : markdown_code_block(difference) + "\n";
}

// An asymptotic entry's leading term as math, its eps a name of the entry's own.
std::string difference_block_of(const model& m, const check_result& r) {
  model with_small = m;
  for (const expectation& x : m.expectations)
    if (!x.order_name.empty() && !with_small.table.count(x.order_name))
      with_small.table[x.order_name] = GiNaC::realsymbol(x.order_name);
  return difference_block(with_small, r.difference);
}

// Where a differing entry was found to differ, as math: the point (the names the comparison
// reads), both values there (an equation: its residual, which the derived equation's is 0) and
// the difference.
void witness_paragraph(std::ostream& o, const model& m, const check_result& r) {
  std::string point;
  for (const auto& [name, value] : r.witness) {
    std::ostringstream v;
    v.precision(6);
    v << value;
    point += (point.empty() ? "" : ",\\; ") + name_latex(name) + " = " + latex_number(v.str());
  }
  o << "At $" << point << "$ ";
  if (r.equation)
    o << "the hand-derived equation's left side minus its right side is $" << latex_number(r.hand_value)
      << "$ on the derived motion, where it must vanish. ";
  else
    o << "the hand-derived form is $" << latex_number(r.hand_value) << "$ and the generated one $"
      << latex_number(r.derived_value) << "$. ";
  const bool scaled = !r.factor.empty() && r.factor != "1";
  o << "The difference (hand − " << (scaled ? "c × generated" : "generated") << ") is\n\n"
    << difference_block(m, r.difference);
  if (scaled) {
    const auto c = checker_latex(m, r.factor);
    o << "with " << (c ? "$c = " + *c + "$" : "c = " + markdown_code(r.factor)) << ".\n\n";
  }
}

// What the checker says after "differs" (": it is the x equation, not the theta equation", " (against
// a quadrature ...)"), or nothing.
std::string differs_detail(const check_result& r) {
  const std::string word = "differs";
  return r.detail.rfind(word, 0) == 0 ? r.detail.substr(word.size()) : "";
}

// One entry: verdict first, then the hand form and the generated form as math, the text as typed
// folded under them.
void check_block(std::ostream& o, const model& m, const derivation& d, const events_derivation& e, std::size_t i,
                 const check_result& r, const expectation* x) {
  o << "**#" << i + 1 << " " << markdown_text(r.source) << "** (" << markdown_code(r.what) << "): ";
  if (r.outcome == check_result::verdict::differs)  // the verdict in bold, then what the checker says of it
    o << "**differs**" << markdown_text(differs_detail(r)) << (r.expected_differs ? " (as expected)" : "");
  else
    o << markdown_text(r.detail);
  if (!r.note.empty()) o << "; " << markdown_text(r.note);
  o << ".\n\n";
  const std::string hand = hand_latex(m, r.what, r.value);
  std::string typed = r.value;
  std::string conditions;
  if (x) {
    for (const auto& [name, text] : x->where) {
      typed += "\nwhere " + name + " = " + text;
      const std::string h = hand_latex(m, "", name + " = " + text);
      conditions += (conditions.empty() ? "" : ", ") + (h.empty() ? markdown_text(name + " = " + text) : "$" + h + "$");
    }
    for (const auto& [name, text] : x->given) {
      typed += "\ngiven " + name + " = " + text;
      const std::string h = hand_latex(m, "", name + " = " + text);
      conditions += std::string(conditions.empty() ? "" : ", ") + "given " +
                    (h.empty() ? markdown_text(name + " = " + text) : "$" + h + "$");
    }
  }
  if (!hand.empty()) {
    o << "Hand-derived" << (conditions.empty() ? "" : " (with " + conditions + ")") << ":\n\n$$" << hand << "$$\n\n";
  } else {
    o << "Hand-derived" << (conditions.empty() ? "" : " (with " + conditions + ")") << ": " << markdown_code(r.value)
      << "\n\n";
  }
  const std::string gen = generated_form(m, d, e, r.what);
  if (!gen.empty()) o << "Generated:\n\n$$" << gen << "$$\n\n";
  if (r.outcome == check_result::verdict::differs && !r.point.empty())  // (a witness only where there is one)
    witness_paragraph(o, m, r);
  else if (r.outcome == check_result::verdict::differs && !r.difference.empty())  // an asymptotic entry's
    o << "The leading term of the difference (hand − generated) is\n\n" << difference_block_of(m, r);
  o << "<details><summary>as typed</summary>\n\n" << markdown_code_block(typed) << "\n</details>\n\n";
}

void checks_section(std::ostream& o, const model& m, const derivation& d, const events_derivation& e,
                    const std::vector<check_result>& checks) {
  o << "## 3. Hand-derived against generated\n\n";
  if (checks.empty()) {
    o << "The model file has no `[[expect]]` entries.\n\n";
    return;
  }
  checks_summary(o, checks);
  for (std::size_t i = 0; i < checks.size(); ++i)
    check_block(o, m, d, e, i, checks[i], i < m.expectations.size() ? &m.expectations[i] : nullptr);
}

// ---- experiments ------------------------------------------------------------------------

// What a run of an experiment left: files, the simulator's report, figures and the event log.
struct experiment_output {
  std::string trajectory_csv, events_csv;                    // file names relative to the worksheet
  std::string run_summary;                                   // the simulator's report line
  std::vector<std::pair<std::string, std::string>> figures;  // (file name, caption)
  csv_table event_log;                                       // read once: the figures' markers and the table
  csv_table fine_trajectory;                                 // the same run sampled finely, for the figures
  std::string mechanism_svg;                                 // the strip of snapshots (empty: nothing to draw)
  std::string mechanism_data;                                // the HTML animation's frames (mechanism_json)
  std::string problem;                                       // non-empty: not run, and why
  csv_table point_rows;                                      // a sweep's or a section's rows (the data file)
  bool some_failed = false;                                  // a run stopped on a numerical failure (exit status 3)
  // A branch of periodic orbits: its rows (the data file), each point's returns, the
  // brute-force runs' file, and how the continuation ended.
  csv_table branch_rows, section_rows;
  std::string sections_csv, brute_csv, branch_message;
  bool branch_reached = false;
};

// The values in a table cell: 6 digits, and 0 for rounding residues, |x| <= 1e-12 of the largest
// |x| the variable takes in the log (a velocity of 1e-16 at a turning point is a zero).
std::string change_value(double x, double scale) { return number(std::abs(x) <= 1e-12 * scale ? 0.0 : x, 6); }

// An event's ΔE, 3 digits, and 0 for a rounding residue (|ΔE| <= 1e-12 of max(1, |E|)).
std::string energy_change(double change, double before) {
  return number(std::abs(change) <= 1e-12 * std::max(1.0, std::abs(before)) ? 0.0 : change, 3);
}

// The state variables an event changed, as "name before → after"; a change that does not show in
// the table's digits is none.
std::string event_changes(const csv_table& log, const std::vector<std::string>& row) {
  std::string out;
  for (std::size_t c = 5; c < log.header.size(); ++c) {
    const std::string& name = log.header[c];
    if (name.size() > 7 && name.compare(name.size() - 7, 7, "_before") == 0) continue;
    if (name == "zeno_impacts" || name == "zeno_remainder") continue;
    const long b = log.column(name + "_before");
    if (b < 0 || static_cast<std::size_t>(b) >= row.size() || c >= row.size()) continue;
    double scale = 0;
    for (const auto& r : log.rows)
      for (const std::size_t k : {c, static_cast<std::size_t>(b)})
        if (k < r.size()) scale = std::max(scale, std::abs(cell_number(r[k])));
    const std::string before = change_value(cell_number(row[static_cast<std::size_t>(b)]), scale);
    const std::string after = change_value(cell_number(row[c]), scale);
    if (after == before) continue;
    out += (out.empty() ? "" : ", ") + std::string("`") + name + "` " + before + " → " + after;
  }
  return out.empty() ? "—" : out;
}

// The samples of the run the figures are drawn from (thinned to what shows).
constexpr double figure_samples = 20000;

// The simulator's command line for a run of `x` (its outputs are added by the caller).
std::string run_command(const model& m, const experiment& x, const worksheet_options& options) {
  std::string cmd = shell_quote(options.simulator) + " " +
                    shell_quote(options.simulated_model.empty() ? m.name : options.simulated_model) +
                    (x.slack_follow ? " --slack follow" : "");
  for (const auto& [k, v] : x.parameters) cmd += " --param " + shell_quote(k + "=" + number(v, 17));
  for (const auto& [k, v] : x.initial) cmd += " --initial " + shell_quote(k + "=" + number(v, 17));
  return cmd + " --t-end " + number(x.t_end, 17) + " --rtol " + number(x.rtol, 17) + " --atol " + number(x.atol, 17) +
         " --method " + x.method;
}

// The simulator's report in `log` (removed), without its note of compiling a model file on its
// first run and without the lines starting with one of `leave_out`.
std::string simulator_report(const fs::path& log, const std::vector<std::string>& leave_out = {}) {
  std::string report;
  std::istringstream lines(read_file(log.string()));
  for (std::string line; std::getline(lines, line);) {
    bool left_out = line.rfind("elsim: compiling ", 0) == 0;
    for (const auto& prefix : leave_out) left_out = left_out || line.rfind(prefix, 0) == 0;
    if (!left_out) report += line + "\n";
  }
  fs::remove(log);
  while (!report.empty() && report.back() == '\n') report.pop_back();
  return report;
}

// The caption of plot `p` of experiment `x`: its title, or what it draws.
std::string plot_caption(const model& m, const experiment& x, const plot& p) {
  std::string caption = p.title;
  if (caption.empty()) {
    for (const auto& y : p.y) caption += (caption.empty() ? "" : ", ") + y;
    if (!x.sweep.empty()) {
      const bool swept_parameter = std::any_of(m.parameters.begin(), m.parameters.end(),
                                               [&](const elgen::parameter& q) { return q.name == p.x; });
      caption += (x.poincare.empty() ? " at t = " + number(x.t_end) : " at each " + x.poincare) + " against " +
                 (swept_parameter ? "" : "the initial ") + p.x;
    } else if (!x.poincare.empty())
      caption += " against " + p.x + " at each " + x.poincare + " (Poincaré section)";
    else
      caption += p.x == "time" ? " against time" : " against " + p.x + " (phase portrait)";
  }
  // The energy column is the Jacobi integral: say when it is not meant to stay constant.
  if (std::find(p.y.begin(), p.y.end(), "energy") != p.y.end()) {
    std::string reasons;
    for (const auto& why : energy_changes_because(m)) reasons += (reasons.empty() ? "" : ", ") + why;
    if (!reasons.empty()) caption += " (energy not conserved: " + reasons + ")";
  }
  return caption;
}

// Draws `data` as figure `k` of the experiment (file stem `stem`) with gnuplot: the SVG's name,
// or a problem.
std::string draw_figure(const model& m, const plot& p, const figure_data& data, const std::string& stem, std::size_t k,
                        const std::string& caption, const worksheet_options& options, experiment_output& out,
                        std::vector<std::string>& figures_written) {
  const fs::path dir(options.output_dir);
  const std::string svg = stem + "_" + std::to_string(k + 1) + ".svg";
  const fs::path data_path = dir / (stem + "_" + std::to_string(k + 1) + ".dat");
  write_file(data_path.string(), figure_data_text(data));
  // gnuplot runs in the output directory and the script names its files relative to it (the
  // model's names: identifiers), so no path of the user's reaches the script's text.
  const std::string script = figure_script(m, p, data, svg, data_path.filename().string(), caption);
  const fs::path script_path = dir / (stem + "_" + std::to_string(k + 1) + ".gp");
  write_file(script_path.string(), script);
  const std::string gnuplot =
      options.gnuplot.find('/') == std::string::npos ? options.gnuplot : fs::absolute(options.gnuplot).string();
  const int gp = run("cd -- " + shell_quote(dir.string()) + " && " + shell_quote(gnuplot) + " " +
                     shell_quote(script_path.filename().string()) + " 2> " + shell_quote(stem + ".gnuplot.log"));
  const std::string gp_log = read_file((dir / (stem + ".gnuplot.log")).string());
  fs::remove(dir / (stem + ".gnuplot.log"));
  fs::remove(script_path);
  fs::remove(data_path);
  if (gp != 0 || !fs::exists(dir / svg))
    return "gnuplot ('" + options.gnuplot + "') could not draw " + svg + (gp_log.empty() ? "" : ": " + gp_log) +
           " (install Debian's gnuplot-nox)";
  out.figures.emplace_back(svg, caption);
  figures_written.push_back((dir / svg).string());
  return "";
}

experiment_output run_experiment(const model& m, const experiment& x, const worksheet_options& options,
                                 std::vector<std::string>& figures_written) {
  experiment_output out;
  const fs::path dir(options.output_dir);
  const std::string stem = m.name + "_" + x.name;
  out.trajectory_csv = stem + ".csv";
  // A rope's slack (and a followed rope's jerks) are events too.
  const bool has_rope =
      std::any_of(m.constraints.begin(), m.constraints.end(), [](const constraint& k) { return k.unilateral; });
  out.events_csv = m.events.empty() && !has_rope ? "" : stem + "_events.csv";
  // The run as the experiment asks, for the data files; then the same run sampled finely for
  // the figures (thinned again when drawn).
  const auto command = [&](double sample_dt, const fs::path& trajectory, const fs::path& events, const fs::path& log) {
    std::string cmd = run_command(m, x, options) + " --sample-dt " + number(sample_dt, 17);
    cmd += " --output " + shell_quote(trajectory.string());
    if (!events.empty()) cmd += " --events " + shell_quote(events.string());
    return cmd + " 2> " + shell_quote(log.string());
  };
  const fs::path log = dir / (stem + ".log");
  const int status = run(
      command(x.sample_dt, dir / out.trajectory_csv, out.events_csv.empty() ? fs::path() : dir / out.events_csv, log));
  out.run_summary = simulator_report(log);
  if (status != 0 && status != 3) {
    out.problem = "the simulator '" + options.simulator + "' failed (exit status " + std::to_string(status) +
                  "): " + (out.run_summary.empty() ? "no message" : out.run_summary);
    return out;
  }
  const fs::path fine = dir / (stem + ".fine.csv");
  run(command(std::min(x.sample_dt, x.t_end / figure_samples), fine, fs::path(), log));
  fs::remove(log);
  out.fine_trajectory = read_csv(fine.string());
  fs::remove(fine);
  if (!out.events_csv.empty()) out.event_log = read_csv((dir / out.events_csv).string());
  for (std::size_t k = 0; k < x.plots.size(); ++k) {
    const plot& p = x.plots[k];
    const figure_data data = make_figure_data(p, out.fine_trajectory, out.event_log);
    out.problem = draw_figure(m, p, data, stem, k, plot_caption(m, x, p), options, out, figures_written);
    if (!out.problem.empty()) return out;
  }
  // The mechanism at the data file's samples: a strip of snapshots, and the animation's frames
  // (of the relaxed twin when a rope is followed: the bodies where the slack rope lets them be).
  const csv_table data = read_csv((dir / out.trajectory_csv).string());
  const model drawn = x.slack_follow ? relaxed_model(m) : m;
  const std::vector<mechanism_frame> frames = mechanism_frames(drawn, x.parameters, data);
  if (!frames.empty()) {
    out.mechanism_svg = stem + "_mechanism.svg";
    write_file((dir / out.mechanism_svg).string(), mechanism_strip_svg(drawn, frames, out.event_log));
    figures_written.push_back((dir / out.mechanism_svg).string());
    out.mechanism_data = mechanism_json(shape_of(drawn), frames, out.event_log);
  }
  return out;
}

// Each coordinate and velocity whose values (values_of(its plot against x)) vary, as that plot.
template <class Values>
std::vector<plot> varying_plots(const model& m, const std::string& x, const Values& values_of) {
  std::vector<plot> plots;
  for (const auto& q : m.coordinates)
    for (const std::string& name : {q.name, q.name + "_dot"}) {
      plot p;
      p.x = x;
      p.y = {name};
      double lo = INFINITY, hi = -INFINITY;
      for (const double v : values_of(p)) lo = std::min(lo, v), hi = std::max(hi, v);
      if (hi - lo > 1e-9 * std::max({1.0, std::abs(lo), std::abs(hi)})) plots.push_back(p);
    }
  return plots;
}

// A sweep's default figures: each coordinate and velocity whose points vary (a section on a
// guard fixes its coordinate), against the swept value.
std::vector<plot> varying_state_plots(const model& m, const experiment& x, const csv_table& rows) {
  return varying_plots(m, x.sweep.front().name, [&](const plot& p) {
    std::vector<double> values;
    const figure_data d =
        make_points_figure_data(p, rows, p.x, x.transient);  // (the loop does not extend a temporary's life)
    for (const auto& piece : d.curves.front().pieces)
      for (const auto& pt : piece) values.push_back(pt.y);
    return values;
  });
}

// The rows of elsim's sweep or section for `x` (its run with `points_options`) written to `file`
// in the output directory, read into out.point_rows; empty on success, else the problem:
// `runs` failed (its exit status and report), or `writer` wrote too many rows to draw (`advice`). The
// report (without the sweep's line naming its threads) goes to `report`.
std::string run_points(const model& m, const experiment& x, const worksheet_options& options,
                       const std::string& points_options, const std::string& file, const std::string& runs,
                       const std::string& writer, const std::string& advice, experiment_output& out,
                       std::string& report) {
  const fs::path dir(options.output_dir);
  const fs::path log = dir / (m.name + "_" + x.name + ".log");
  const int status = run(run_command(m, x, options) + points_options + " --output " +
                         shell_quote((dir / file).string()) + " 2> " + shell_quote(log.string()));
  report = simulator_report(log, {m.name + ": sweep of "});
  if (status != 0 && status != 3)
    return runs + " failed (exit status " + std::to_string(status) + "): " + (report.empty() ? "no message" : report);
  out.some_failed = status == 3;
  // Millions of points draw nothing a reader can see, and reading them would take gigabytes.
  std::error_code ec;
  const auto bytes = fs::file_size(dir / file, ec);
  if (!ec && bytes > options.max_points_file_bytes)
    return writer + " wrote " + std::to_string(bytes >> 20) + " MiB of " +
           (x.poincare.empty() && !x.is_branch() ? "rows" : "section points") + " to " + file +
           ", too many to draw (at most " + std::to_string(options.max_points_file_bytes >> 20) + " MiB): " + advice;
  out.point_rows = read_csv((dir / file).string());
  return "";
}

// A sweep or a Poincaré experiment: `elsim --sweep` and/or `--poincare`, its rows drawn as points.
experiment_output run_points_experiment(const model& m, const experiment& x, const worksheet_options& options,
                                        std::vector<std::string>& figures_written) {
  experiment_output out;
  const std::string stem = m.name + "_" + x.name;
  out.trajectory_csv = stem + ".csv";
  std::string points;
  for (const auto& s : x.sweep)
    points += " --sweep " +
              shell_quote(s.name + "=" + number(s.from, 17) + ":" + number(s.to, 17) + ":" + std::to_string(s.count));
  if (!x.poincare.empty()) points += " --poincare " + shell_quote(x.poincare);
  out.problem = run_points(m, x, options, points, out.trajectory_csv, "the simulator '" + options.simulator + "'",
                           "the simulator", "fewer runs, a shorter t_end or a rarer event", out, out.run_summary);
  if (!out.problem.empty()) return out;
  const csv_table& rows = out.point_rows;
  const std::vector<plot> plots = x.plots.empty() ? varying_state_plots(m, x, rows) : x.plots;
  for (std::size_t k = 0; k < plots.size(); ++k) {
    const plot& p = plots[k];
    const figure_data data = make_points_figure_data(p, rows, x.sweep.empty() ? "" : p.x, x.transient);
    out.problem = draw_figure(m, p, data, stem, k, plot_caption(m, x, p), options, out, figures_written);
    if (!out.problem.empty()) return out;
  }
  return out;
}

// The string value of `"key": "..."` in elsim's JSON summary (its escapes undone), or "".
std::string json_field(const std::string& json, const std::string& key) {
  const std::string open = "\"" + key + "\": \"";
  const auto at = json.find(open);
  if (at == std::string::npos) return "";
  std::string out;
  for (std::size_t i = at + open.size(); i < json.size() && json[i] != '"'; ++i) {
    if (json[i] != '\\' || i + 1 >= json.size()) {
      out += json[i];
      continue;
    }
    const char c = json[++i];
    if (c == 'u' && i + 4 < json.size()) {
      out += static_cast<char>(std::stoi(json.substr(i + 1, 4), nullptr, 16) & 0x7f);
      i += 4;
    } else {
      out += c == 'n' ? '\n' : c == 't' ? '\t' : c;
    }
  }
  return out;
}

// elsim's options for experiment `x`'s branch: --periodic-orbit EVENT --continue NAME=FROM:TO
// and the orbit's keys.
std::string branch_options(const experiment& x) {
  const auto& c = x.continued;
  std::string cmd = " --periodic-orbit " + shell_quote(x.periodic_orbit) + " --continue " +
                    shell_quote(c.name + "=" + number(c.from, 17) + ":" + number(c.to, 17));
  if (x.period > 0) cmd += " --period " + number(x.period, 17);
  if (!x.period_scales.empty()) cmd += " --period-scales " + x.period_scales;
  if (x.returns > 0) cmd += " --returns " + std::to_string(x.returns);
  if (x.step > 0) cmd += " --step " + number(x.step, 17);
  return cmd + (x.switch_at_doubling ? " --switch" : "");
}

// The brute-force diagram of a branch's range: elsim --sweep NAME=FROM:TO:N --poincare EVENT.
// Empty on success (the rows in out.point_rows), else the problem.
std::string run_brute_force(const model& m, const experiment& x, const worksheet_options& options,
                            experiment_output& out) {
  out.brute_csv = m.name + "_" + x.name + "_brute_force.csv";
  const auto& c = x.continued;
  const std::string points =
      " --sweep " +
      shell_quote(c.name + "=" + number(c.from, 17) + ":" + number(c.to, 17) + ":" + std::to_string(x.brute_force)) +
      " --poincare " + shell_quote(x.periodic_orbit);
  std::string report;
  return run_points(m, x, options, points, out.brute_csv, "the brute-force runs", "the brute-force runs",
                    "fewer runs (brute_force), a shorter t_end or a rarer event", out, report);
}

// A branch's default figures: each coordinate and velocity that varies over its section
// points (a section on a guard fixes its coordinate).
std::vector<plot> varying_branch_plots(const model& m, const experiment& x, const csv_table& sections) {
  return varying_plots(m, x.continued.name, [&](const plot& p) {
    std::vector<double> values;
    const long c = sections.column(p.y.front());
    for (const auto& row : sections.rows)
      if (c >= 0 && static_cast<std::size_t>(c) < row.size())
        values.push_back(cell_number(row[static_cast<std::size_t>(c)]));
    return values;
  });
}

// A branch of periodic orbits: elsim --periodic-orbit --continue (the branch, each point's
// returns), the brute-force diagram of the same range, the figures.
experiment_output run_branch_experiment(const model& m, const derivation& d, const experiment& x,
                                        const worksheet_options& options, std::vector<std::string>& figures_written) {
  experiment_output out;
  const bool timed = has_explicit_time(m, d);
  if (timed != (x.period > 0)) {
    out.problem = timed ? "the model depends on time explicitly: a branch needs the orbits' period, period = T (a "
                          "multiple of the forcing's period)"
                        : "the model does not depend on time: its orbits' periods are found (leave period out)";
    return out;
  }
  const fs::path dir(options.output_dir);
  const std::string stem = m.name + "_" + x.name;
  out.trajectory_csv = stem + ".csv";
  out.sections_csv = stem + "_sections.csv";
  const fs::path log = dir / (stem + ".log"), json = dir / (stem + ".json");
  const int status = run(run_command(m, x, options) + branch_options(x) + " --output " +
                         shell_quote((dir / out.trajectory_csv).string()) + " --section-points " +
                         shell_quote((dir / out.sections_csv).string()) + " > " + shell_quote(json.string()) + " 2> " +
                         shell_quote(log.string()));
  out.run_summary = simulator_report(log);
  const std::string summary = read_file(json.string());
  fs::remove(json);
  if ((status != 0 && status != 3) || !fs::exists(dir / out.trajectory_csv)) {
    out.problem = "no branch (the simulator '" + options.simulator + "' exited with status " + std::to_string(status) +
                  "): " + (out.run_summary.empty() ? "no message" : out.run_summary);
    return out;
  }
  out.branch_message = json_field(summary, "message");
  out.branch_reached = summary.find("\"reached\": true") != std::string::npos;
  out.branch_rows = read_csv((dir / out.trajectory_csv).string());
  out.section_rows = read_csv((dir / out.sections_csv).string());
  if (x.brute_force > 0) {
    out.problem = run_brute_force(m, x, options, out);
    if (!out.problem.empty()) return out;
  }
  const std::vector<plot> plots = x.plots.empty() ? varying_branch_plots(m, x, out.section_rows) : x.plots;
  for (std::size_t k = 0; k < plots.size(); ++k) {
    const plot& p = plots[k];
    const figure_data data = make_branch_figure_data(p, out.section_rows, out.branch_rows, out.point_rows, x.transient);
    std::string caption = p.title;
    if (caption.empty())
      caption = p.y.front() + " at each " + x.periodic_orbit + " of the periodic orbits against " + p.x;
    out.problem = draw_figure(m, p, data, stem, k, caption, options, out, figures_written);
    if (!out.problem.empty()) return out;
  }
  plot moduli;
  moduli.x = x.continued.name;
  moduli.y = {"multipliers"};
  out.problem =
      draw_figure(m, moduli, make_multiplier_figure_data(moduli.x, out.branch_rows), stem, plots.size(),
                  "moduli of the multipliers along the branch (stable: all below 1)", options, out, figures_written);
  return out;
}

// What a branch experiment continues, and its brute-force runs.
void branch_head(std::ostream& o, const experiment& x) {
  const auto& c = x.continued;
  o << "Branch: the periodic orbits through the section " << markdown_code(x.periodic_orbit)
    << " (the state just after "
    << "it), continued in $" << name_latex(c.name) << "$ from " << number(c.from) << " to " << number(c.to)
    << " by pseudo-arclength continuation";
  if (x.returns > 0) o << ", " << x.returns << " return" << (x.returns == 1 ? "" : "s") << " per period";
  if (x.period > 0)
    o << ", period " << number(x.period)
      << (x.period_scales == "inverse"        ? " at the start, in inverse proportion to $" + name_latex(c.name) + "$"
          : x.period_scales == "proportional" ? " at the start, in proportion to $" + name_latex(c.name) + "$"
                                              : "");
  o << "; the first orbit found from "
    << (x.initial.empty() ? "a plain run's settled section points" : "the initial state")
    << (x.switch_at_doubling ? "; at the first period doubling the branch goes on along the doubled orbits" : "")
    << ".\n\n";
  if (x.brute_force > 0)
    o << "Brute force: " << x.brute_force << " runs from the initial state, $" << name_latex(c.name)
      << "$ in equal steps "
      << "over the same range, each run's state just after each " << markdown_code(x.periodic_orbit)
      << " from $t = " << number(x.transient) << "$ on.\n\n";
}

// The experiment's title, parameters, initial state and integration, as the section's head.
void experiment_head(std::ostream& o, const model& m, const experiment& x) {
  o << "### " << (x.title.empty() ? "Experiment " + x.name : markdown_text(x.title)) << "\n\n";
  const std::string swept = x.is_branch() ? x.continued.name : x.sweep.empty() ? "" : x.sweep.front().name;
  // "$r = 0.3$", or "$r$ swept" for the swept value.
  const auto value = [&](const std::string& latex, const std::string& name, double v) {
    return "$" + latex + (name == swept ? (x.is_branch() ? "$ continued" : "$ swept") : " = " + number(v) + "$");
  };
  std::map<std::string, double> values;
  for (const auto& p : m.parameters) values[p.name] = p.value;
  for (const auto& [k, v] : x.parameters) values[k] = v;
  o << "Parameters: ";
  for (std::size_t i = 0; i < m.parameters.size(); ++i)
    o << (i ? ", " : "") << value(name_latex(m.parameters[i].name), m.parameters[i].name, values[m.parameters[i].name]);
  o << ".\n\nInitial state: ";
  std::map<std::string, double> initial;
  for (const auto& c : m.coordinates) initial[c.name] = c.initial, initial[c.name + "_dot"] = c.velocity;
  for (const auto& c : m.controls) initial[c.name] = c.initial;
  for (const auto& [k, v] : x.initial) initial[k] = v;
  for (std::size_t i = 0; i < m.n(); ++i) {
    const auto& c = m.coordinates[i];
    o << (i ? ", " : "") << value(name_latex(c.name), c.name, initial[c.name]) << ", "
      << value(to_latex(c.q_dot), c.name + "_dot", initial[c.name + "_dot"]);
  }
  for (const auto& c : m.controls) o << ", " << value(name_latex(c.name), c.name, initial[c.name]);
  o << ".\n\n$0 \\le t \\le " << number(x.t_end) << "$, " << x.method << ", rtol = atol = " << number(x.rtol)
    << (x.atol != x.rtol ? " / " + number(x.atol) : "");
  if (!x.draws_points()) o << ", samples every " << number(x.sample_dt);
  o << ".\n\n";
  if (x.slack_follow)
    for (const auto& k : m.constraints)
      if (k.unilateral)
        o << "The rope " << markdown_code(k.name)
          << " is followed through its slack phases: free flight within its reach, then the jerk that makes it taut "
             "(`elsim --slack follow`)"
          << (x.sweep.empty() ? "" : ", in every run") << ".\n\n";
  if (!x.sweep.empty()) {
    const auto& s = x.sweep.front();
    o << "Sweep: " << s.count << " runs, $" << name_latex(s.name) << "$ from " << number(s.from) << " to "
      << number(s.to) << " in equal steps.\n\n";
  }
  if (x.is_branch()) branch_head(o, x);
  if (!x.poincare.empty())
    o << "Section: the state just after each " << markdown_code(x.poincare)
      << (x.transient > 0 ? ", from $t = " + number(x.transient) + "$ on (the firings before it are the transient)"
                          : "")
      << ".\n\n";
  else if (!x.sweep.empty())
    o << "Each run's state at $t = " << number(x.t_end) << "$.\n\n";
}

// Where a sweep's outcome changes between consecutive runs (the swept value is the first column):
// "`slack` up to h = 1.02, `completed` from h = 1.05", one sentence per change.
void outcome_changes(std::ostream& o, const csv_table& rows) {
  const long outcome = rows.column("outcome");
  if (outcome < 0 || rows.header.empty()) return;
  const auto at = static_cast<std::size_t>(outcome);
  const std::string& swept = rows.header.front();
  std::size_t changes = 0;
  for (std::size_t i = 1; i < rows.rows.size(); ++i) {
    const auto& before = rows.rows[i - 1];
    const auto& after = rows.rows[i];
    if (at >= before.size() || at >= after.size() || before[at] == after[at]) continue;
    if (++changes > 10) {
      o << "(More changes of outcome follow: see the data file.)\n\n";
      return;
    }
    o << "The outcome changes from " << markdown_code(before[at]) << " at " << markdown_text(swept) << " = "
      << markdown_text(before.front()) << " to " << markdown_code(after[at]) << " at " << markdown_text(swept) << " = "
      << markdown_text(after.front()) << ".\n\n";
  }
}

// A sweep's or a section's results: what ran, the data file, how many points, the figures.
void points_experiment_section(std::ostream& o, const experiment& x, const experiment_output& r) {
  if (!r.run_summary.empty()) o << "Run: " << markdown_code(r.run_summary) << "\n\n";
  const csv_table& rows = r.point_rows;
  o << "Data: [" << r.trajectory_csv << "](" << r.trajectory_csv << ")";
  if (!x.poincare.empty()) {
    const long time = rows.column("time");
    std::size_t after = 0;
    for (const auto& row : rows.rows)
      if (time >= 0 && static_cast<std::size_t>(time) < row.size() &&
          cell_number(row[static_cast<std::size_t>(time)]) >= x.transient)
        ++after;
    o << ", " << rows.rows.size() << " section points";
    if (x.transient > 0) o << " (" << after << " after the transient)";
    o << ".\n\n";
    if (rows.rows.empty()) o << markdown_code(x.poincare) << " never fired: the figures are empty.\n\n";
  } else {
    // One row per run, with its outcome.
    std::map<std::string, std::size_t> outcomes;
    const long outcome = rows.column("outcome");
    for (const auto& row : rows.rows)
      if (outcome >= 0 && static_cast<std::size_t>(outcome) < row.size())
        ++outcomes[row[static_cast<std::size_t>(outcome)]];
    o << ", outcomes:";
    bool first = true;
    for (const auto& [name, n] : outcomes) {
      o << (first ? " " : ", ") << markdown_code(name) << " " << n;
      first = false;
    }
    o << ".\n\n";
    outcome_changes(o, rows);
  }
  if (r.some_failed)
    o << "**Some runs stopped on a numerical failure** (the run report above names the first): their points end where "
         "they stopped.\n\n";
  for (const auto& [file, caption] : r.figures) o << "![" << markdown_text(caption) << "](" << file << ")\n\n";
}

// A branch point's multipliers from its row: "−0.25, −1" (complex ones as a ± bi), 6 digits.
std::string branch_multipliers(const csv_table& rows, const std::vector<std::string>& row) {
  std::string out;
  for (std::size_t k = 1;; ++k) {
    const long re = rows.column("mu" + std::to_string(k) + "_re"), im = rows.column("mu" + std::to_string(k) + "_im");
    if (re < 0 || im < 0 || static_cast<std::size_t>(std::max(re, im)) >= row.size()) break;
    const double a = cell_number(row[static_cast<std::size_t>(re)]), b = cell_number(row[static_cast<std::size_t>(im)]);
    if (b < 0) continue;  // its conjugate is shown as a ± bi
    out += (out.empty() ? "" : ", ") + number(a, 6) + (b > 0 ? " ± " + number(b, 6) + "i" : "");
  }
  return out;
}

// How many of the branch's points are stable, unstable or neutral.
std::string stability_counts(const csv_table& rows) {
  std::map<std::string, std::size_t> counts;
  const long c = rows.column("stability");
  for (const auto& row : rows.rows)
    if (c >= 0 && static_cast<std::size_t>(c) < row.size()) ++counts[row[static_cast<std::size_t>(c)]];
  std::string out;
  for (const auto& [name, n] : counts) out += ", " + std::to_string(n) + " " + markdown_text(name);
  return out;
}

// A branch's results: how it ended, its data files, the bifurcations found, the figures.
void branch_experiment_section(std::ostream& o, const experiment& x, const experiment_output& r) {
  if (!r.run_summary.empty()) o << "Run: " << markdown_code(r.run_summary) << "\n\n";
  o << "Data: the branch [" << r.trajectory_csv << "](" << r.trajectory_csv
    << "), each orbit's returns to the section [" << r.sections_csv << "](" << r.sections_csv << ")";
  if (!r.brute_csv.empty())
    o << ", the brute-force runs' section points [" << r.brute_csv << "](" << r.brute_csv << ")";
  o << ".\n\n";
  const csv_table& rows = r.branch_rows;
  o << "The branch has " << rows.rows.size() << " points" << stability_counts(rows) << "; "
    << (r.branch_reached ? "it " : "**it stopped early:** ") << markdown_text(r.branch_message) << ".\n\n";
  const long label = rows.column("label"), period = rows.column("period"), returns = rows.column("returns");
  std::string table;
  for (const auto& row : rows.rows) {
    if (label < 0 || static_cast<std::size_t>(label) >= row.size()) continue;
    const std::string& l = row[static_cast<std::size_t>(label)];
    if (l.empty() || l == "end") continue;
    // Located to about Newton's tolerance (100 rtol): 8 digits.
    table += "| " + markdown_text(bifurcation_name(l)) + " | " + number(cell_number(row[0]), 8) + " | " +
             number(cell_number(row[static_cast<std::size_t>(period)]), 8) + " | " +
             row[static_cast<std::size_t>(returns)] + " | " + branch_multipliers(rows, row) + " |\n";
  }
  if (table.empty())
    o << "No bifurcation on the branch.\n\n";
  else
    o << "| bifurcation | $" << name_latex(x.continued.name)
      << "$ | period | returns | multipliers |\n|---|---|---|---|---|\n"
      << table << "\n";
  if (r.some_failed)
    o << "**Some brute-force runs stopped on a numerical failure**: their points end where they stopped.\n\n";
  for (const auto& [file, caption] : r.figures) o << "![" << markdown_text(caption) << "](" << file << ")\n\n";
}

void experiment_section(std::ostream& o, const model& m, const experiment& x, const experiment_output& r) {
  experiment_head(o, m, x);
  if (!r.problem.empty()) {
    o << "**Not run:** " << markdown_text(r.problem) << "\n\n";
    return;
  }
  if (x.is_branch()) {
    branch_experiment_section(o, x, r);
    return;
  }
  if (x.draws_points()) {
    points_experiment_section(o, x, r);
    return;
  }
  o << "Run: " << markdown_code(r.run_summary) << "\n\n";
  o << "Data: [" << r.trajectory_csv << "](" << r.trajectory_csv << ")";
  if (!r.events_csv.empty()) o << ", events: [" << r.events_csv << "](" << r.events_csv << ")";
  o << ".\n\n";
  for (const auto& [file, caption] : r.figures) o << "![" << markdown_text(caption) << "](" << file << ")\n\n";
  if (!r.mechanism_svg.empty())
    o << "![The mechanism at a few times and at the first events](" << r.mechanism_svg
      << ")\n\n<!-- mechanism: " << x.name << " -->\n\n";
  if (r.events_csv.empty()) return;
  const csv_table& log = r.event_log;
  if (log.rows.empty()) {
    o << "No event fired.\n\n";
    return;
  }
  std::map<std::string, std::size_t> counts;
  for (const auto& row : log.rows)
    if (row.size() > 2) ++counts[row[2]];
  o << log.rows.size() << " events:";
  bool first = true;
  for (const auto& [name, n] : counts) {
    o << (first ? " " : ", ") << markdown_code(name) << " " << n;
    first = false;
  }
  o << ".\n\n";
  const std::size_t shown = std::min<std::size_t>(log.rows.size(), 24);
  o << "| # | time | event | energy before | energy after | ΔE | changes |\n|---|---|---|---|---|---|---|\n";
  std::size_t raised = 0;
  for (std::size_t i = 0; i < log.rows.size(); ++i) {
    const auto& row = log.rows[i];
    if (row.size() < 5) continue;
    const double before = cell_number(row[3]), after = cell_number(row[4]), change = after - before;
    // A jump that adds energy beyond rounding: the model's reset or set does work on the system.
    if (change > 1e-9 * std::max(1.0, std::fabs(before))) ++raised;
    if (i >= shown) continue;
    o << "| " << row[0] << " | " << number(cell_number(row[1]), 12) << " | " << markdown_table_code(row[2]) << " | "
      << number(before, 8) << " | " << number(after, 8) << " | " << energy_change(change, before) << " | "
      << event_changes(log, row) << " |\n";
  }
  if (raised > 0)
    o << "\n"
      << raised << " of the " << log.rows.size()
      << " events raise the energy: their jump law does work on the system (a pumping move, or a reset or "
         "restitution that adds energy).\n";
  if (shown < log.rows.size())
    o << "\n(" << log.rows.size() - shown << " more in [" << r.events_csv << "](" << r.events_csv << ").)\n";
  o << "\n";
}

}  // namespace

worksheet_result write_worksheet(const model& m, const derivation& d, const events_derivation& e,
                                 const std::vector<check_result>& checks, const worksheet_options& options) {
  worksheet_result result;
  const fs::path dir(options.output_dir);
  fs::create_directories(dir);
  std::ostringstream o;
  o << "# " << markdown_text(m.title) << "\n\n";
  o << "<!-- Generated by elgen " << generator_version() << " (GiNaC " << ginac_version() << ") from "
    << html_comment_text(options.model_file.empty() ? m.file : options.model_file)
    << ": do not edit; rerun `elgen worksheet`. -->\n\n";
  if (!m.description.empty()) o << markdown_text(m.description) << "\n\n";
  o << "Model `" << m.name
    << "`. Every expression below is derived by elgen from the model file; each "
       "derivation step has its plain-text form (GiNaC syntax) folded under it.\n\n";
  model_section(o, m);
  derivation_section(o, m, d, e);
  checks_section(o, m, d, e, checks);
  o << "## 4. Experiments\n\n";
  if (m.experiments.empty()) o << "The model file lists no `[[experiment]]`.\n\n";
  std::map<std::string, std::string> mechanisms;  // experiment -> animation frames (HTML)
  for (const auto& x : m.experiments) {
    experiment_output r;
    if (!options.run_experiments) {
      r.problem = "experiments were not asked for (--no-experiments)";
    } else if (options.simulator.empty()) {
      r.problem = "no simulator program that knows model '" + m.name + "' (give --simulator)";
    } else {
      r = x.is_branch()      ? run_branch_experiment(m, d, x, options, result.figures)
          : x.draws_points() ? run_points_experiment(m, x, options, result.figures)
                             : run_experiment(m, x, options, result.figures);
    }
    if (!r.problem.empty() && options.run_experiments)
      result.problems.push_back("experiment '" + x.name + "': " + r.problem);
    if (!r.mechanism_data.empty()) mechanisms[x.name] = r.mechanism_data;
    experiment_section(o, m, x, r);
  }
  std::string text = o.str();
  while (text.size() > 1 && text[text.size() - 1] == '\n' && text[text.size() - 2] == '\n') text.pop_back();
  if (options.html) {
    const std::string problem = copy_katex(dir.string());
    if (!problem.empty()) result.problems.push_back(problem);
    text = worksheet_html(m.title, text, mechanisms);
  }
  result.markdown_path = (dir / (m.name + (options.html ? ".html" : ".md"))).string();
  try {
    write_file(result.markdown_path, text);
  } catch (const std::runtime_error& e) {
    result.problems.push_back(e.what());
  }
  return result;
}

std::string shell_words(const std::vector<std::string>& words) {
  std::string out;
  for (const auto& w : words) out += (out.empty() ? "" : " ") + shell_quote(w);
  return out;
}

std::vector<std::pair<std::string, std::string>> worksheet_plain_text(const std::string& markdown) {
  std::vector<std::pair<std::string, std::string>> out;
  std::istringstream in(markdown);
  std::string line;
  bool in_summary = false, in_block = false;
  while (std::getline(in, line)) {
    if (line.find("<summary>plain text</summary>") != std::string::npos)
      in_summary = true;
    else if (in_summary && line == "```text")
      in_block = true;
    else if (in_block && line == "```")
      in_block = in_summary = false;
    else if (in_block) {
      const auto eq = line.find(" = ");
      if (eq != std::string::npos) out.emplace_back(line.substr(0, eq), line.substr(eq + 3));
    }
  }
  return out;
}

}  // namespace elgen
