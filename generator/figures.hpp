#pragma once
// The worksheets' figures: the data a gnuplot figure draws, made from a finely sampled
// trajectory and the event log, and the script that draws it.
//   - a curve stops at an event that changes the state and starts again after it (no line drawn
//     across a jump), with the exact values just before and after the event as its end points;
//   - each curve is thinned to the points the eye can tell apart (a polyline simplification in
//     units of the axes' ranges), so a phase portrait is smooth and the SVG stays small;
//   - one marker style and legend entry per event (not per curve);
//   - the energy as E - E0, so that a drift shows on the ticks;
//   - axis labels from the symbols (θ_1, θ̇_1) and the model's units where it gives them.

#include <string>
#include <vector>

#include "model.hpp"

namespace elgen {

// A CSV file with a header row, its cells as text.
struct csv_table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  long column(const std::string& name) const;
};
csv_table read_csv(const std::string& path);
double cell_number(const std::string& cell);  // 0 for an empty or malformed cell

struct plot_point {
  double x = 0, y = 0;
};
inline bool operator==(const plot_point& a, const plot_point& b) { return a.x == b.x && a.y == b.y; }
using polyline = std::vector<plot_point>;

// The points of `line` that keep it within `tolerance` of itself, distances measured in units
// of x_range and y_range (Ramer-Douglas-Peucker; the end points are kept).
polyline simplify_polyline(const polyline& line, double x_range, double y_range, double tolerance);

// One curve of a figure: its pieces between jumps.
struct figure_curve {
  std::string column;  // the trajectory column plotted against x
  std::vector<polyline> pieces;
  // A branch's figure draws its curves in styles of their own: "stable" (solid), "unstable"
  // (dashed), "brute_force" (grey points), "reference" (a dotted guide line); empty: the
  // figure's lines or points. A title replaces the column's axis label in the legend.
  std::string style, title;
};

// One event's markers in a figure: the points just before each firing, on every curve.
struct figure_markers {
  std::string event;
  polyline points;
};

struct figure_data {
  std::vector<figure_curve> curves;
  std::vector<figure_markers> markers;
  double energy_reference = 0;  // E0, subtracted from the energy column
  bool points = false;          // drawn as points (a section or a sweep), not as lines
  std::string y_label;          // non-empty: the vertical axis's label (else from the plot's columns)
  double marker_size = 0.6;
};

// The figure of plot `p` from a trajectory (columns as elsim writes them) and its event log.
figure_data make_figure_data(const plot& p, const csv_table& trajectory, const csv_table& events);

// The figure of plot `p` of a sweep or a Poincaré experiment, drawn as points: one per row of
// `rows` (section points or end states, columns as elsim writes them). With `swept` non-empty the
// rows are a sweep's (`elsim --sweep`), whose first column is the swept value, the x of every
// plot; rows before `transient` (their time) are left out, rows with a NaN cell too, and points
// that fall within a thousandth of the figure's ranges of one drawn already are drawn once.
figure_data make_points_figure_data(const plot& p, const csv_table& rows, const std::string& swept, double transient);

// A branch of periodic orbits against its parameter (the figure of plot `p`, whose x is the
// parameter): from `sections` (elsim --section-points: NAME, point, return, time, state, stable)
// and `branch` (elsim --continue's rows, with stability and label), its stable parts solid and
// its unstable parts dashed, one line per return of the orbit (a doubled branch has two, drawn
// from the doubling point), the bifurcations marked by label; behind them the brute-force
// diagram's points (`brute`: elsim --sweep --poincare rows, those before `transient` left out;
// empty: none).
figure_data make_branch_figure_data(const plot& p, const csv_table& sections, const csv_table& branch,
                                    const csv_table& brute, double transient);

// The moduli of a branch's multipliers against its parameter (`branch`: elsim --continue's rows),
// the unit circle's |mu| = 1 as a guide and the bifurcations marked.
figure_data make_multiplier_figure_data(const std::string& parameter, const csv_table& branch);

// "period_doubling" -> "period doubling".
std::string bifurcation_name(const std::string& label);

// The points of `points` that are not within `resolution` (in units of the ranges) of an
// earlier one, in their order.
polyline distinct_points(const polyline& points, double resolution);

// An axis label for a trajectory column: theta1 -> θ_1, theta1_dot -> θ̇_1, energy -> E - E_0,
// with the unit the model gives (rad, rad/s) in parentheses; gnuplot's enhanced-text syntax.
std::string axis_label(const model& m, const std::string& column);

// The gnuplot script drawing `data` into the SVG file `svg`; `data_file` holds
// figure_data_text(data), written beside it by the caller.
std::string figure_script(const model& m, const plot& p, const figure_data& data, const std::string& svg,
                          const std::string& data_file, const std::string& caption);
std::string figure_data_text(const figure_data& data);

}  // namespace elgen
