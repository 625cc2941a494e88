#include "figures.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "escape.hpp"

namespace elgen {
namespace {

std::string number(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", x);
  return buf;
}

// Distance of p from the segment a-b, in axis units.
double distance_to_segment(const plot_point& p, const plot_point& a, const plot_point& b, double sx, double sy) {
  const double ax = a.x / sx, ay = a.y / sy, bx = b.x / sx, by = b.y / sy, px = p.x / sx, py = p.y / sy;
  const double dx = bx - ax, dy = by - ay, length2 = dx * dx + dy * dy;
  double t = length2 > 0 ? ((px - ax) * dx + (py - ay) * dy) / length2 : 0;
  t = std::clamp(t, 0.0, 1.0);
  return std::hypot(px - (ax + t * dx), py - (ay + t * dy));
}

// The first event-log column index of the state after the event (after index, time, event,
// energy_before, energy_after).
constexpr std::size_t first_state_column = 5;

// Whether an event row changed a state variable (beyond rounding): the trajectory jumps there.
bool changes_state(const csv_table& log, const std::vector<std::string>& row) {
  for (std::size_t c = first_state_column; c < log.header.size() && c < row.size(); ++c) {
    const long b = log.column(log.header[c] + "_before");
    if (b < 0 || static_cast<std::size_t>(b) >= row.size()) continue;
    const double after = cell_number(row[c]), before = cell_number(row[static_cast<std::size_t>(b)]);
    if (std::abs(after - before) > 1e-12 * std::max({1.0, std::abs(after), std::abs(before)})) return true;
  }
  return false;
}

// The value of a column of the event log just before (or after) an event, if the log has it;
// the energy relative to `energy_reference`.
bool event_value(const csv_table& log, const std::vector<std::string>& row, const std::string& column, bool before,
                 double energy_reference, double& value) {
  if (column == "time") {
    value = cell_number(row[1]);
    return true;
  }
  const std::string name =
      column == "energy" ? (before ? "energy_before" : "energy_after") : (before ? column + "_before" : column);
  const long c = log.column(name);
  if (c < 0 || static_cast<std::size_t>(c) >= row.size() || row[static_cast<std::size_t>(c)].empty()) return false;
  value = cell_number(row[static_cast<std::size_t>(c)]) - (column == "energy" ? energy_reference : 0.0);
  return true;
}

struct symbol_parts {
  std::string base, accent, subscript;
};

symbol_parts split_symbol(const std::string& name) {
  static const std::map<std::string, std::string> greek = {
      {"alpha", "α"}, {"beta", "β"},  {"gamma", "γ"}, {"delta", "δ"},  {"epsilon", "ε"}, {"zeta", "ζ"},   {"eta", "η"},
      {"theta", "θ"}, {"iota", "ι"},  {"kappa", "κ"}, {"lambda", "λ"}, {"mu", "μ"},      {"nu", "ν"},     {"xi", "ξ"},
      {"pi", "π"},    {"rho", "ρ"},   {"sigma", "σ"}, {"tau", "τ"},    {"upsilon", "υ"}, {"phi", "φ"},    {"chi", "χ"},
      {"psi", "ψ"},   {"omega", "ω"}, {"Gamma", "Γ"}, {"Delta", "Δ"},  {"Theta", "Θ"},   {"Lambda", "Λ"}, {"Xi", "Ξ"},
      {"Pi", "Π"},    {"Sigma", "Σ"}, {"Phi", "Φ"},   {"Psi", "Ψ"},    {"Omega", "Ω"}};
  symbol_parts p;
  std::string base = name;
  for (const std::string suffix : {"_ddot", "_dot"}) {
    if (base.size() > suffix.size() && base.compare(base.size() - suffix.size(), suffix.size(), suffix) == 0) {
      p.accent = suffix == "_dot" ? "\xCC\x87" : "\xCC\x88";  // combining dot / diaeresis above
      base = base.substr(0, base.size() - suffix.size());
      break;
    }
  }
  const auto underscore = base.find('_');
  if (underscore != std::string::npos) {
    p.subscript = base.substr(underscore + 1);
    base = base.substr(0, underscore);
  } else {
    std::size_t digits = base.size();
    while (digits > 0 && std::isdigit(static_cast<unsigned char>(base[digits - 1]))) --digits;
    if (digits > 0 && digits < base.size()) {
      p.subscript = base.substr(digits);
      base = base.substr(0, digits);
    }
  }
  const auto g = greek.find(base);
  p.base = g == greek.end() ? base : g->second;
  return p;
}

// The unit of a trajectory column, if the model gives one.
std::string unit_of(const model& m, const std::string& column) {
  for (const auto& c : m.coordinates) {
    if (c.unit.empty()) continue;
    if (column == c.name) return c.unit;
    if (column == c.name + "_dot") return c.unit + "/s";
  }
  for (const auto& c : m.controls)
    if (column == c.name) return c.unit;
  for (const auto& p : m.parameters)
    if (column == p.name) return p.unit;
  if (column == "time") {
    const bool any =
        std::any_of(m.coordinates.begin(), m.coordinates.end(), [](const coordinate& c) { return !c.unit.empty(); });
    return any ? "s" : "";
  }
  return "";
}

const std::vector<std::pair<int, std::string>>& marker_styles() {
  static const std::vector<std::pair<int, std::string>> styles = {
      {7, "#d62728"}, {5, "#2ca02c"}, {9, "#9467bd"}, {11, "#8c564b"}, {13, "#e377c2"}, {3, "#17becf"}, {1, "#7f7f7f"}};
  return styles;
}

// gnuplot's style for a curve of style `style` (figure_curve::style).
std::string curve_style(const std::string& style, bool points) {
  if (style == "stable") return "with lines lw 2 lc rgb '#1f77b4'";
  if (style == "unstable") return "with lines lw 1.5 dt 2 lc rgb '#ff7f0e'";
  if (style == "brute_force") return "with points pt 7 ps 0.35 lc rgb '#a0a0a0'";
  if (style == "reference") return "with lines lw 1 dt 3 lc rgb '#555555'";
  return points ? "with points pt 7 ps 0.3" : "with lines lw 1.5";
}

}  // namespace

long csv_table::column(const std::string& name) const {
  const auto it = std::find(header.begin(), header.end(), name);
  return it == header.end() ? -1 : static_cast<long>(it - header.begin());
}

csv_table read_csv(const std::string& path) {
  csv_table t;
  std::ifstream in(path);
  std::string line;
  bool first = true;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::string cell;
    std::istringstream s(line);
    while (std::getline(s, cell, ',')) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    if (first)
      t.header = cells;
    else
      t.rows.push_back(cells);
    first = false;
  }
  return t;
}

double cell_number(const std::string& cell) {
  try {
    return std::stod(cell);
  } catch (const std::exception&) {
    return 0;
  }
}

polyline simplify_polyline(const polyline& line, double x_range, double y_range, double tolerance) {
  if (line.size() <= 2) return line;
  const double sx = x_range > 0 ? x_range : 1, sy = y_range > 0 ? y_range : 1;
  std::vector<bool> keep(line.size(), false);
  keep.front() = keep.back() = true;
  std::vector<std::pair<std::size_t, std::size_t>> stack = {{0, line.size() - 1}};
  while (!stack.empty()) {
    const auto [a, b] = stack.back();
    stack.pop_back();
    double worst = 0;
    std::size_t at = a;
    for (std::size_t i = a + 1; i < b; ++i) {
      const double d = distance_to_segment(line[i], line[a], line[b], sx, sy);
      if (d > worst) worst = d, at = i;
    }
    if (worst <= tolerance) continue;
    keep[at] = true;
    stack.emplace_back(a, at);
    stack.emplace_back(at, b);
  }
  polyline out;
  for (std::size_t i = 0; i < line.size(); ++i)
    if (keep[i]) out.push_back(line[i]);
  return out;
}

figure_data make_figure_data(const plot& p, const csv_table& trajectory, const csv_table& events) {
  figure_data f;
  const long energy = trajectory.column("energy");
  if (energy >= 0 && !trajectory.rows.empty())
    f.energy_reference = cell_number(trajectory.rows.front()[static_cast<std::size_t>(energy)]);
  const long x = trajectory.column(p.x), time = trajectory.column("time");
  // The events that make the trajectory jump, in time order.
  std::vector<const std::vector<std::string>*> jumps;
  for (const auto& row : events.rows)
    if (row.size() > first_state_column && changes_state(events, row)) jumps.push_back(&row);
  for (const std::string& y_name : p.y) {
    figure_curve curve;
    curve.column = y_name;
    const long y = trajectory.column(y_name);
    if (x < 0 || y < 0 || time < 0) {
      f.curves.push_back(curve);
      continue;
    }
    const double shift = y_name == "energy" ? f.energy_reference : 0.0;
    polyline piece;
    std::size_t next_jump = 0;
    for (const auto& row : trajectory.rows) {
      if (row.size() <= static_cast<std::size_t>(std::max({x, y, time}))) continue;
      const double t = cell_number(row[static_cast<std::size_t>(time)]);
      // Every jump up to this sample ends a piece: the values before it close the piece, the
      // values after it open the next one.
      while (next_jump < jumps.size() && cell_number((*jumps[next_jump])[1]) <= t) {
        const auto& e = *jumps[next_jump++];
        plot_point before, after;
        if (event_value(events, e, p.x, true, f.energy_reference, before.x) &&
            event_value(events, e, y_name, true, f.energy_reference, before.y))
          piece.push_back(before);
        if (!piece.empty()) curve.pieces.push_back(piece);
        piece.clear();
        if (event_value(events, e, p.x, false, f.energy_reference, after.x) &&
            event_value(events, e, y_name, false, f.energy_reference, after.y))
          piece.push_back(after);
      }
      piece.push_back({cell_number(row[static_cast<std::size_t>(x)]) - (p.x == "energy" ? f.energy_reference : 0.0),
                       cell_number(row[static_cast<std::size_t>(y)]) - shift});
    }
    if (!piece.empty()) curve.pieces.push_back(piece);
    f.curves.push_back(curve);
  }
  // Thinned in units of the figure's ranges: a thousandth of the width or height is below a pixel.
  double x_lo = INFINITY, x_hi = -INFINITY, y_lo = INFINITY, y_hi = -INFINITY;
  for (const auto& c : f.curves)
    for (const auto& piece : c.pieces)
      for (const auto& pt : piece) {
        x_lo = std::min(x_lo, pt.x), x_hi = std::max(x_hi, pt.x);
        y_lo = std::min(y_lo, pt.y), y_hi = std::max(y_hi, pt.y);
      }
  for (auto& c : f.curves)
    for (auto& piece : c.pieces) piece = simplify_polyline(piece, x_hi - x_lo, y_hi - y_lo, 5e-4);
  // One marker set per event, on every curve that has the event's values.
  std::vector<std::string> names;
  for (const auto& row : events.rows)
    if (row.size() > 2 && std::find(names.begin(), names.end(), row[2]) == names.end()) names.push_back(row[2]);
  for (const auto& name : names) {
    figure_markers mk;
    mk.event = name;
    for (const auto& row : events.rows) {
      if (row.size() <= 2 || row[2] != name) continue;
      for (const std::string& y_name : p.y) {
        plot_point pt;
        if (event_value(events, row, p.x, true, f.energy_reference, pt.x) &&
            event_value(events, row, y_name, true, f.energy_reference, pt.y))
          mk.points.push_back(pt);
      }
    }
    if (!mk.points.empty()) f.markers.push_back(mk);
  }
  return f;
}

polyline distinct_points(const polyline& points, double resolution) {
  double x_lo = INFINITY, x_hi = -INFINITY, y_lo = INFINITY, y_hi = -INFINITY;
  for (const auto& pt : points) {
    x_lo = std::min(x_lo, pt.x), x_hi = std::max(x_hi, pt.x);
    y_lo = std::min(y_lo, pt.y), y_hi = std::max(y_hi, pt.y);
  }
  const double sx = x_hi > x_lo ? (x_hi - x_lo) * resolution : 1, sy = y_hi > y_lo ? (y_hi - y_lo) * resolution : 1;
  std::set<std::pair<long long, long long>> seen;
  polyline out;
  for (const auto& pt : points) {
    const auto cell = std::make_pair(std::llround((pt.x - x_lo) / sx), std::llround((pt.y - y_lo) / sy));
    if (seen.insert(cell).second) out.push_back(pt);
  }
  return out;
}

figure_data make_points_figure_data(const plot& p, const csv_table& rows, const std::string& swept, double transient) {
  figure_data f;
  f.points = true;
  // A sweep's first column is the swept value; the run's columns follow (the swept value may
  // be a state variable, whose own column comes later under the same name).
  const std::size_t first = swept.empty() ? 0 : 1;
  const auto column = [&](const std::string& name) -> long {
    for (std::size_t c = first; c < rows.header.size(); ++c)
      if (rows.header[c] == name) return static_cast<long>(c);
    return -1;
  };
  // The energy as it is (energy_reference 0): the points are of different runs or far apart in time.
  const long x = swept.empty() ? column(p.x) : 0, time = column("time");
  for (const std::string& y_name : p.y) {
    figure_curve curve;
    curve.column = y_name;
    const long y = column(y_name);
    polyline points;
    for (const auto& row : rows.rows) {
      if (x < 0 || y < 0 || row.size() <= static_cast<std::size_t>(std::max({x, y, time}))) continue;
      if (time >= 0 && cell_number(row[static_cast<std::size_t>(time)]) < transient) continue;
      const std::string& xc = row[static_cast<std::size_t>(x)];
      const std::string& yc = row[static_cast<std::size_t>(y)];
      const double xv = cell_number(xc), yv = cell_number(yc);
      if (xc.empty() || yc.empty() || !std::isfinite(xv) || !std::isfinite(yv)) continue;
      points.push_back({xv, yv});
    }
    points = distinct_points(points, 1e-3);
    if (!points.empty()) curve.pieces.push_back(points);
    f.curves.push_back(curve);
  }
  return f;
}

namespace {

// One point of a branch: its parameter, stability and label, and a column's value at each of
// its returns to the section.
struct branch_orbit {
  double parameter = 0;
  std::string stability, label;
  std::vector<double> values;
};

std::string branch_cell(const csv_table& branch, std::size_t row, const std::string& column) {
  const long c = branch.column(column);
  if (c < 0 || row >= branch.rows.size() || static_cast<std::size_t>(c) >= branch.rows[row].size()) return "";
  return branch.rows[row][static_cast<std::size_t>(c)];
}

// The branch's orbits with column `y` at each return (sections: NAME, point, return, ...).
std::vector<branch_orbit> branch_orbits(const csv_table& sections, const csv_table& branch, const std::string& y) {
  std::vector<branch_orbit> orbits(branch.rows.size());
  for (std::size_t i = 0; i < orbits.size(); ++i) {
    orbits[i].parameter = cell_number(branch.rows[i].empty() ? "" : branch.rows[i][0]);
    orbits[i].stability = branch_cell(branch, i, "stability");
    orbits[i].label = branch_cell(branch, i, "label");
  }
  const long c = sections.column(y);
  if (c < 0) return orbits;
  for (const auto& row : sections.rows) {
    if (row.size() <= static_cast<std::size_t>(c) || row.size() < 3) continue;
    const double point = cell_number(row[1]);
    if (!(point >= 1 && point <= static_cast<double>(orbits.size()))) continue;
    orbits[static_cast<std::size_t>(point) - 1].values.push_back(cell_number(row[static_cast<std::size_t>(c)]));
  }
  return orbits;
}

// Segments between consecutive orbits, joined into polylines per (style, return): a doubled
// branch's returns each start from the doubling point's value.
void branch_lines(const std::vector<branch_orbit>& orbits, figure_curve& stable, figure_curve& unstable) {
  std::map<std::pair<bool, std::size_t>, std::pair<std::size_t, std::size_t>> open;  // -> (piece, last orbit)
  for (std::size_t i = 1; i < orbits.size(); ++i) {
    const branch_orbit &a = orbits[i - 1], &b = orbits[i];
    if (a.values.empty()) continue;
    const bool solid =
        a.stability != "unstable" && b.stability != "unstable" && (a.stability == "stable" || b.stability == "stable");
    figure_curve& curve = solid ? stable : unstable;
    for (std::size_t k = 0; k < b.values.size(); ++k) {
      const plot_point from{a.parameter, a.values[k % a.values.size()]}, to{b.parameter, b.values[k]};
      if (!std::isfinite(from.y) || !std::isfinite(to.y)) continue;
      const auto key = std::make_pair(solid, k);
      const auto it = open.find(key);
      if (it != open.end() && it->second.second == i - 1 && a.values.size() == b.values.size()) {
        curve.pieces[it->second.first].push_back(to);
        it->second.second = i;
      } else {
        curve.pieces.push_back({from, to});
        open[key] = {curve.pieces.size() - 1, i};
      }
    }
  }
}

// One marker set per bifurcation label, at the points `value` gives (orbit index -> y values).
template <class Values>
std::vector<figure_markers> bifurcation_markers(const std::vector<branch_orbit>& orbits, const Values& value) {
  std::vector<figure_markers> out;
  for (std::size_t i = 0; i < orbits.size(); ++i) {
    const std::string& label = orbits[i].label;
    if (label.empty() || label == "end") continue;
    const std::string name = bifurcation_name(label);
    auto it = std::find_if(out.begin(), out.end(), [&](const figure_markers& m) { return m.event == name; });
    if (it == out.end()) it = out.insert(out.end(), figure_markers{name, {}});
    for (const double y : value(i))
      if (std::isfinite(y)) it->points.push_back({orbits[i].parameter, y});
  }
  return out;
}

}  // namespace

std::string bifurcation_name(const std::string& label) {
  std::string out = label;
  std::replace(out.begin(), out.end(), '_', ' ');
  if (label == "neimark_sacker") out = "Neimark–Sacker";
  return out;
}

figure_data make_branch_figure_data(const plot& p, const csv_table& sections, const csv_table& branch,
                                    const csv_table& brute, double transient) {
  figure_data f;
  f.marker_size = 1.0;
  const std::string y = p.y.empty() ? "" : p.y.front();
  if (!brute.rows.empty()) {
    plot q = p;
    q.y = {y};
    figure_curve dots = make_points_figure_data(q, brute, p.x, transient).curves.front();
    dots.style = "brute_force";
    dots.title = "brute force";
    f.curves.push_back(dots);
  }
  const std::vector<branch_orbit> orbits = branch_orbits(sections, branch, y);
  figure_curve stable{y, {}, "stable", "stable"}, unstable{y, {}, "unstable", "unstable"};
  branch_lines(orbits, stable, unstable);
  f.curves.push_back(stable);
  f.curves.push_back(unstable);
  f.markers = bifurcation_markers(orbits, [&](std::size_t i) { return orbits[i].values; });
  return f;
}

figure_data make_multiplier_figure_data(const std::string& parameter, const csv_table& branch) {
  figure_data f;
  f.marker_size = 1.0;
  f.y_label = "|μ|";
  std::vector<branch_orbit> orbits(branch.rows.size());
  double lo = INFINITY, hi = -INFINITY;
  for (std::size_t i = 0; i < orbits.size(); ++i) {
    orbits[i].parameter = cell_number(branch.rows[i].empty() ? "" : branch.rows[i][0]);
    orbits[i].label = branch_cell(branch, i, "label");
    lo = std::min(lo, orbits[i].parameter), hi = std::max(hi, orbits[i].parameter);
    for (std::size_t k = 1; branch.column("mu" + std::to_string(k) + "_re") >= 0; ++k)
      orbits[i].values.push_back(std::hypot(cell_number(branch_cell(branch, i, "mu" + std::to_string(k) + "_re")),
                                            cell_number(branch_cell(branch, i, "mu" + std::to_string(k) + "_im"))));
  }
  const std::size_t count = orbits.empty() ? 0 : orbits.front().values.size();
  for (std::size_t k = 0; k < count; ++k) {
    figure_curve c{parameter, {}, "", "|μ_" + std::to_string(k + 1) + "|"};
    polyline piece;
    for (std::size_t i = 0; i < orbits.size(); ++i) {
      // The returns change at a switch onto a doubled branch: its multipliers are another map's.
      if (i > 0 && branch_cell(branch, i, "returns") != branch_cell(branch, i - 1, "returns") && !piece.empty())
        c.pieces.push_back(piece), piece.clear();
      if (std::isfinite(orbits[i].values[k])) piece.push_back({orbits[i].parameter, orbits[i].values[k]});
    }
    if (!piece.empty()) c.pieces.push_back(piece);
    f.curves.push_back(c);
  }
  if (lo < hi) f.curves.push_back(figure_curve{parameter, {{{lo, 1.0}, {hi, 1.0}}}, "reference", "|μ| = 1"});
  // A bifurcation's marker at its critical multiplier (the modulus nearest 1).
  f.markers = bifurcation_markers(orbits, [&](std::size_t i) {
    double nearest = NAN;
    for (const double v : orbits[i].values)
      if (!(std::abs(v - 1) >= std::abs(nearest - 1))) nearest = v;
    return std::vector<double>{nearest};
  });
  return f;
}

std::string axis_label(const model& m, const std::string& column) {
  std::string label;
  if (column == "time") {
    label = "t";
  } else if (column == "energy") {
    label = "E − E_0";
  } else {
    bool state = false;
    for (const auto& c : m.coordinates) state = state || column == c.name || column == c.name + "_dot";
    for (const auto& c : m.controls) state = state || column == c.name;
    for (const auto& p : m.parameters) state = state || column == p.name;  // a swept parameter
    if (state) {
      const symbol_parts s = split_symbol(column);
      // A dot over a word would sit on its last letter: d(length)/dt instead.
      const bool word = s.base.size() > 1 && static_cast<unsigned char>(s.base[0]) < 0x80;
      label = word && !s.accent.empty()
                  ? (s.accent == "\xCC\x87" ? "d(" : "d^2(") + s.base + ")/dt" + (s.accent == "\xCC\x87" ? "" : "^2")
                  : s.base + s.accent;
      if (!s.subscript.empty()) label += "_{" + s.subscript + "}";
    } else {
      for (char c : column)
        label += std::string("_^{}@&~").find(c) != std::string::npos ? std::string("\\") + c : std::string(1, c);
    }
  }
  const std::string unit = unit_of(m, column);
  return unit.empty() ? label : label + " (" + unit + ")";
}

std::string figure_data_text(const figure_data& data) {
  // gnuplot data: one index (block) per curve, then one per event's markers; the pieces of a
  // curve separated by a blank line, so the line breaks there.
  std::ostringstream o;
  bool first = true;
  const auto block = [&] {
    if (!first) o << "\n\n";
    first = false;
  };
  for (const auto& c : data.curves) {
    block();
    o << "# " << c.column << "\n";
    for (std::size_t k = 0; k < c.pieces.size(); ++k) {
      if (k) o << "\n";
      for (const auto& pt : c.pieces[k]) o << number(pt.x) << " " << number(pt.y) << "\n";
    }
    if (c.pieces.empty()) o << "NaN NaN\n";
  }
  for (const auto& mk : data.markers) {
    block();
    o << "# " << mk.event << "\n";
    for (const auto& pt : mk.points) o << number(pt.x) << " " << number(pt.y) << "\n";
  }
  return o.str();
}

std::string figure_script(const model& m, const plot& p, const figure_data& data, const std::string& svg,
                          const std::string& data_file, const std::string& caption) {
  // Points figures draw the energy itself (no E0: the points are of different runs).
  const auto label = [&](const std::string& column) {
    return data.points && column == "energy" ? std::string("E") : axis_label(m, column);
  };
  std::ostringstream s;
  s << "set terminal svg size 760,420 dynamic enhanced font 'sans,12' background '#ffffff'\n"
    << "set output " << gnuplot_string(svg) << "\n"
    << "set grid\nset key outside right top\n"
    << "set offsets 0, 0, graph 0.05, graph 0.05\n"  // a curve along an extreme stays off the border
    << "set title " << gnuplot_enhanced_string(caption) << "\n"
    << "set xlabel " << gnuplot_string(label(p.x)) << "\n";
  std::string ylabel = data.y_label;
  if (ylabel.empty())
    for (const auto& y : p.y) ylabel += (ylabel.empty() ? "" : ", ") + label(y);
  s << "set ylabel " << gnuplot_string(ylabel) << "\n";
  // Energy differences are small: enough digits on the ticks to see them.
  if (!data.points && std::find(p.y.begin(), p.y.end(), "energy") != p.y.end()) s << "set format y '%.3g'\n";
  s << "plot ";
  std::size_t index = 0;
  bool first = true;
  for (const auto& c : data.curves) {
    s << (first ? "" : ", \\\n     ") << gnuplot_string(data_file) << " index " << index++ << " using 1:2 "
      << curve_style(c.style, data.points) << " title "
      << (c.title.empty() ? gnuplot_string(label(c.column)) : gnuplot_enhanced_string(c.title));
    first = false;
  }
  for (std::size_t k = 0; k < data.markers.size(); ++k) {
    const auto& [pt, colour] = marker_styles()[k % marker_styles().size()];
    s << ", \\\n     " << gnuplot_string(data_file) << " index " << index++ << " using 1:2 with points pt " << pt
      << " ps " << data.marker_size << " lc rgb '" << colour << "' title "
      << gnuplot_enhanced_string(data.markers[k].event);
  }
  s << "\n";
  return s.str();
}

}  // namespace elgen
