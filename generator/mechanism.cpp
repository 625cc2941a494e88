#include "mechanism.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "escape.hpp"
#include "expression.hpp"

namespace elgen {
namespace {

std::string fixed(double x, int digits = 2) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*f", digits, x);
  return buf;
}

std::string shortest(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

// The drawn points' positions, bodies first, as expressions.
std::vector<std::vector<GiNaC::ex>> drawn_positions(const model& m) {
  std::vector<std::vector<GiNaC::ex>> out;
  for (const auto& b : m.bodies) out.push_back(b.position);
  for (const auto& p : m.points) out.push_back(p.position);
  return out;
}

// A position in the picture's plane.
std::pair<double, double> projected(const std::vector<double>& r) {
  if (r.size() == 3) return {r[0] + 0.5 * r[1], r[2] + 0.3 * r[1]};
  return {r[0], r.back()};
}

}  // namespace

mechanism_shape shape_of(const model& m) {
  mechanism_shape s;
  for (const auto& b : m.bodies) s.names.push_back(b.name);
  for (const auto& p : m.points) s.names.push_back(p.name);
  const int bodies = static_cast<int>(m.bodies.size());
  for (int i = 0; i < bodies; ++i) s.discs.push_back(i);
  if (m.points.empty()) {
    for (int i = 0; i < bodies; ++i) s.segments.emplace_back(i - 1, i);
    return s;
  }
  for (std::size_t k = 0; k < m.points.size(); ++k) {
    const int index = bodies + static_cast<int>(k);
    int from = k == 0 ? -1 : index - 1;
    if (!m.points[k].from.empty()) {
      from = -1;
      for (int j = 0; j < index; ++j)
        if (s.names[static_cast<std::size_t>(j)] == m.points[k].from) from = j;
    }
    s.segments.emplace_back(from, index);
  }
  return s;
}

std::vector<mechanism_frame> mechanism_frames(const model& m,
                                              const std::vector<std::pair<std::string, double>>& parameters,
                                              const csv_table& trajectory) {
  std::vector<mechanism_frame> frames;
  const auto positions = drawn_positions(m);
  if (positions.empty()) return frames;
  symbol_values values;
  for (const auto& p : m.parameters) values[p.symbol] = p.value;
  for (const auto& [name, value] : parameters)
    for (const auto& p : m.parameters)
      if (p.name == name) values[p.symbol] = value;
  // Which column holds each state symbol.
  std::vector<std::pair<GiNaC::ex, long>> columns = {{m.t, trajectory.column("time")}};
  for (const auto& c : m.coordinates) columns.emplace_back(c.q, trajectory.column(c.name));
  for (const auto& c : m.controls) columns.emplace_back(c.u, trajectory.column(c.name));
  for (const auto& row : trajectory.rows) {
    bool complete = true;
    for (const auto& [symbol, column] : columns) {
      if (column < 0 || static_cast<std::size_t>(column) >= row.size()) {
        complete = false;
        break;
      }
      values[symbol] = cell_number(row[static_cast<std::size_t>(column)]);
    }
    if (!complete) continue;
    mechanism_frame f;
    f.t = values[m.t];
    for (const auto& r : positions) {
      std::vector<double> at;
      for (const auto& component : r) {
        const auto v = evaluate(component, values);
        if (!v) break;
        at.push_back(*v);
      }
      if (at.size() != r.size()) {
        complete = false;
        break;
      }
      const auto [x, z] = projected(at);
      f.x.push_back(x);
      f.z.push_back(z);
    }
    if (complete) frames.push_back(std::move(f));
  }
  return frames;
}

std::string mechanism_strip_svg(const model& m, const std::vector<mechanism_frame>& frames, const csv_table& events,
                                std::size_t count) {
  if (frames.empty()) return "";
  const mechanism_shape shape = shape_of(m);
  // The snapshots: the start, the first events, then evenly spaced times.
  std::vector<std::pair<std::size_t, std::string>> picks = {{0, ""}};
  for (const auto& row : events.rows) {
    if (picks.size() >= count / 2 + 1 || row.size() < 3) break;
    const double t = cell_number(row[1]);
    const auto it =
        std::lower_bound(frames.begin(), frames.end(), t, [](const mechanism_frame& f, double v) { return f.t < v; });
    picks.emplace_back(std::min<std::size_t>(static_cast<std::size_t>(it - frames.begin()), frames.size() - 1), row[2]);
  }
  for (std::size_t k = 1; picks.size() < count && k < count; ++k) {
    const std::size_t i = (frames.size() - 1) * k / (count - 1);
    if (std::none_of(picks.begin(), picks.end(), [&](const auto& p) { return p.first == i; }))
      picks.emplace_back(i, "");
  }
  std::sort(picks.begin(), picks.end());
  // One scale for all: the box of every drawn point over the whole run, and the pivot.
  double x_lo = 0, x_hi = 0, z_lo = 0, z_hi = 0;
  for (const auto& f : frames)
    for (std::size_t i = 0; i < f.x.size(); ++i) {
      x_lo = std::min(x_lo, f.x[i]), x_hi = std::max(x_hi, f.x[i]);
      z_lo = std::min(z_lo, f.z[i]), z_hi = std::max(z_hi, f.z[i]);
    }
  const double panel = 150, margin = 12;
  const double span = std::max({x_hi - x_lo, z_hi - z_lo, 1e-9});
  const double scale = (panel - 2 * margin) / span;
  const double height = panel + 24;
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << fixed(panel * picks.size(), 0) << "\" height=\""
    << fixed(height, 0) << "\" viewBox=\"0 0 " << fixed(panel * picks.size(), 0) << " " << fixed(height, 0)
    << "\" font-family=\"sans-serif\" font-size=\"11\">\n"
    << "<title>" << m.name << ": the mechanism at " << picks.size() << " times</title>\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n";
  for (std::size_t k = 0; k < picks.size(); ++k) {
    const mechanism_frame& f = frames[picks[k].first];
    const double ox = k * panel + margin + ((panel - 2 * margin) - (x_hi - x_lo) * scale) / 2;
    const double oz = margin + ((panel - 2 * margin) - (z_hi - z_lo) * scale) / 2;
    const auto X = [&](double x) { return fixed(ox + (x - x_lo) * scale); };
    const auto Z = [&](double z) { return fixed(oz + (z_hi - z) * scale); };
    const auto px = [&](int i) { return i < 0 ? 0.0 : f.x[static_cast<std::size_t>(i)]; };
    const auto pz = [&](int i) { return i < 0 ? 0.0 : f.z[static_cast<std::size_t>(i)]; };
    o << "<g>\n<rect x=\"" << fixed(k * panel + 2) << "\" y=\"2\" width=\"" << fixed(panel - 4) << "\" height=\""
      << fixed(height - 4) << "\" fill=\"none\" stroke=\"#dddddd\"/>\n";
    for (const auto& [a, b] : shape.segments)
      o << "<line x1=\"" << X(px(a)) << "\" y1=\"" << Z(pz(a)) << "\" x2=\"" << X(px(b)) << "\" y2=\"" << Z(pz(b))
        << "\" stroke=\"#1f77b4\" stroke-width=\"2\"/>\n";
    o << "<circle cx=\"" << X(0) << "\" cy=\"" << Z(0) << "\" r=\"3\" fill=\"#444444\"/>\n";
    for (std::size_t i = 0; i < f.x.size(); ++i) {
      const bool disc = std::find(shape.discs.begin(), shape.discs.end(), static_cast<int>(i)) != shape.discs.end();
      o << "<circle cx=\"" << X(f.x[i]) << "\" cy=\"" << Z(f.z[i]) << "\" r=\"" << (disc ? "6" : "2.5") << "\" fill=\""
        << (disc ? "#d62728" : "#1f77b4") << "\"/>\n";
    }
    o << "<text x=\"" << fixed(k * panel + panel / 2) << "\" y=\"" << fixed(height - 8)
      << "\" text-anchor=\"middle\">t = " << shortest(f.t)
      << (picks[k].second.empty() ? "" : " (" + picks[k].second + ")") << "</text>\n</g>\n";
  }
  o << "</svg>\n";
  return o.str();
}

std::string mechanism_json(const mechanism_shape& shape, const std::vector<mechanism_frame>& frames,
                           const csv_table& events) {
  std::ostringstream o;
  o << "{\"segments\": [";
  for (std::size_t i = 0; i < shape.segments.size(); ++i)
    o << (i ? ", " : "") << "[" << shape.segments[i].first << ", " << shape.segments[i].second << "]";
  o << "], \"discs\": [";
  for (std::size_t i = 0; i < shape.discs.size(); ++i) o << (i ? ", " : "") << shape.discs[i];
  o << "], \"t\": [";
  for (std::size_t i = 0; i < frames.size(); ++i) o << (i ? "," : "") << shortest(frames[i].t);
  const auto coordinates = [&](bool x) {
    o << "[";
    for (std::size_t i = 0; i < frames.size(); ++i) {
      o << (i ? "," : "") << "[";
      const auto& v = x ? frames[i].x : frames[i].z;
      for (std::size_t k = 0; k < v.size(); ++k) o << (k ? "," : "") << shortest(v[k]);
      o << "]";
    }
    o << "]";
  };
  o << "], \"x\": ";
  coordinates(true);
  o << ", \"z\": ";
  coordinates(false);
  o << ", \"events\": [";
  bool first = true;
  for (const auto& row : events.rows) {
    if (row.size() < 3) continue;
    o << (first ? "" : ",") << "[" << shortest(cell_number(row[1])) << "," << json_string(row[2]) << "]";
    first = false;
  }
  o << "]}";
  return o.str();
}

}  // namespace elgen
